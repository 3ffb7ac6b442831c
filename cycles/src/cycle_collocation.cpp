// Closed cycles by collocation with mesh refinement, and the verdict on a collocated cycle
// (cycle_collocation.hpp).

#include "updraft/cycles/cycle_collocation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "updraft/core/adaptive_integration.hpp"

namespace updraft {

namespace {

[[noreturn]] void fail(const std::string& field, const std::string& rule, double value) {
  std::ostringstream os;
  os << "CycleCollocationOptions." << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(os.str());
}

double binomial(int n, int k) {
  double b = 1.0;
  for (int i = 1; i <= k; ++i) b = b * (n - k + i) / i;
  return b;
}

// Sum_i c_i binom(d, i) tau^i (1 - tau)^(d - i): the polynomial of Bernstein coefficients c.
double bernstein_value(const std::vector<double>& c, double tau) {
  const int d = static_cast<int>(c.size()) - 1;
  double v = 0.0;
  for (int i = 0; i <= d; ++i)
    v += c[i] * binomial(d, i) * std::pow(tau, i) * std::pow(1.0 - tau, d - i);
  return v;
}

}  // namespace

void CycleCollocationOptions::validate() const {
  if (!(intervals >= 1)) fail("intervals", ">= 1", intervals);
  if (method == CollocationMethod::kRadau &&
      !(radau_points >= 1 && radau_points <= kMaxRadauPoints))
    fail("radau_points", "in 1.." + std::to_string(kMaxRadauPoints), radau_points);
  if (!(std::isfinite(smoothing_m) && smoothing_m >= 0.0))
    fail("smoothing_m", "finite and >= 0", smoothing_m);
  if (!(airspeed_margin_mps >= 0.0 && airspeed_margin_mps <= 1.0))
    fail("airspeed_margin_mps", "in [0, 1]", airspeed_margin_mps);
  if (!(samples_per_interval >= 1)) fail("samples_per_interval", ">= 1", samples_per_interval);
  refinement.validate();
  tolerances.validate();
  scaling.validate();
}

namespace {

// The control history of a collocated cycle: sample(k, tau, u, rate) its value and rate at
// local time tau of interval k, at(t, u) its value at time t.
struct ControlHistory {
  std::function<void(int k, double tau, double* u, double* rate)> sample;
  std::function<void(double t, VectorRef u)> at;
};

void check_cycle_arguments(const Ocp& ocp, int z_size, int expected, int samples_per_interval,
                           const CycleTolerances& tolerances) {
  tolerances.validate();
  if (dynamic_cast<const ClosedCycleOcp*>(&ocp) == nullptr)
    throw std::invalid_argument("analyze_collocated_cycle: the OCP is not a ClosedCycleOcp");
  if (z_size != expected)
    throw std::invalid_argument("analyze_collocated_cycle: z has size " + std::to_string(z_size) +
                                ", expected " + std::to_string(expected));
  if (samples_per_interval < 1)
    throw std::invalid_argument("analyze_collocated_cycle: samples_per_interval must be >= 1");
}

// The verdict of collocation.hpp's cycle z of the free-control collocation c (for a
// parameterized cycle: its base and z_b) under the control history `control`.
CycleAnalysis analyze_cycle_under(const Collocation& c, const ConstVectorRef& z,
                                  const ControlHistory& control, const CycleTolerances& tolerances,
                                  int samples_per_interval, Trajectory* trajectory,
                                  CycleReintegration* reintegrated) {
  const auto* cycle_ocp = dynamic_cast<const ClosedCycleOcp*>(&c.ocp());
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::shared_ptr<const ClosedCycleOcp> exact = with_wind_smoothing(*cycle_ocp, 0.0);
  const OcpInfo& info = exact->info();
  const double tf = z(c.tf_index());
  const int nu = 2, last = c.num_points() - 1;
  const Vector p(0);

  // Control values and rates of the polynomial: at every point and sample instant.
  double u_max[2] = {-kInf, -kInf}, u_min[2] = {kInf, kInf};
  double r_max[2] = {-kInf, -kInf}, r_min[2] = {kInf, kInf};
  double v_min = kInf, v_max = -kInf;
  for (int j = 0; j <= last; ++j) {
    const double v = z(c.state_index(j) + kV);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
  }
  // Instants per interval: the points' taus and samples_per_interval equal steps.
  for (int k = 0; k < c.intervals(); ++k) {
    std::vector<double> taus = c.scheme(k).tau;
    for (int q = 0; q <= samples_per_interval; ++q)
      taus.push_back(static_cast<double>(q) / samples_per_interval);
    for (double tau : taus) {
      double u[2], r[2];
      control.sample(k, tau, u, r);
      for (int ch = 0; ch < nu; ++ch) {
        u_max[ch] = std::max(u_max[ch], u[ch]);
        u_min[ch] = std::min(u_min[ch], u[ch]);
        r_max[ch] = std::max(r_max[ch], r[ch]);
        r_min[ch] = std::min(r_min[ch], r[ch]);
      }
    }
  }

  // Open-loop re-integration on the exact model from the first point under the polynomial.
  const PieceControl piece_control = [&](double t, int, VectorRef u) { control.at(t, u); };
  std::vector<double> times = {0.0};
  for (int k = 0; k < c.intervals(); ++k) {
    const double s0 = c.mesh().breaks[k], ds = c.mesh().breaks[k + 1] - s0;
    for (int q = 1; q <= samples_per_interval; ++q)
      times.push_back((s0 + ds * q / samples_per_interval) * tf);
  }
  times.back() = tf;
  Matrix xs(times.size(), 6), us(times.size(), nu);
  Vector x = z.segment(c.state_index(0), 6);
  CycleReintegration re;
  re.ok = true;
  Vector u(nu);
  for (std::size_t i = 0; i < times.size(); ++i) {
    if (i > 0 && re.ok) {
      const AdaptiveIntegrationResult r =
          integrate_adaptive_pieces(*exact, {times[i - 1], times[i]}, piece_control, p, x);
      re.steps += r.accepted_steps;
      if (!r.ok) {
        re.ok = false;
        re.message = r.message;
      } else {
        x = r.x_final;
      }
    }
    if (!re.ok) x.setConstant(std::numeric_limits<double>::quiet_NaN());
    control.at(times[i], u);
    xs.row(i) = x.transpose();
    us.row(i) = u.transpose();
    v_min = std::min(v_min, x(kV));
    v_max = std::max(v_max, x(kV));
    if (!std::isfinite(x(kV))) v_min = v_max = std::numeric_limits<double>::quiet_NaN();
  }
  const Vector x0 = z.segment(c.state_index(0), 6);
  const Vector& xf = x;
  re.altitude_gain_m = xf(kH) - x0(kH);
  re.closure = {xf(kX) - x0(kX), xf(kY) - x0(kY), xf(kV) - x0(kV), xf(kGamma) - x0(kGamma),
                xf(kPsi) - x0(kPsi) - exact->model().heading_change_rad};
  for (int i = 0; i < 5; ++i) {
    const double ratio = std::abs(re.closure[i]) / tolerances.of(i);
    if (!(ratio <= re.max_closure_ratio)) re.max_closure_ratio = ratio;  // NaN too: no closure
  }
  if (!std::isfinite(re.max_closure_ratio)) re.ok = false;

  CycleAnalysis a;
  a.tf_s = tf;
  a.altitude_gain_m = re.altitude_gain_m;
  a.climb_rate_mps = a.altitude_gain_m / tf;
  a.closure = re.closure;
  a.airspeed_lower_mps = info.state_bounds.lower(kV);
  a.airspeed_upper_mps = info.state_bounds.upper(kV);
  a.min_airspeed_mps = v_min;
  a.max_airspeed_mps = v_max;
  auto excess = [](double hi_value, double lo_value, double lo, double hi) {
    return std::max({0.0, hi_value - hi, lo - lo_value});
  };
  const Bounds& cb = info.control_bounds;
  const Bounds& rb = info.control_rate_bounds;
  BoundViolations& bv = a.bound_violations;
  bv.phi_rad = excess(u_max[kPhi], u_min[kPhi], cb.lower(kPhi), cb.upper(kPhi));
  bv.phi_rate_rad_s = excess(r_max[kPhi], r_min[kPhi], rb.lower(kPhi), rb.upper(kPhi));
  bv.cl = excess(u_max[kCL], u_min[kCL], cb.lower(kCL), cb.upper(kCL));
  bv.cl_rate_per_s = excess(r_max[kCL], r_min[kCL], rb.lower(kCL), rb.upper(kCL));
  bv.airspeed_mps = excess(v_max, v_min, a.airspeed_lower_mps, a.airspeed_upper_mps);
  if (!std::isfinite(v_min) || !std::isfinite(v_max)) bv.airspeed_mps = kInf;
  a.max_abs_phi_rad = std::max(std::abs(u_max[kPhi]), std::abs(u_min[kPhi]));
  a.max_abs_phi_rate_rad_s = std::max(std::abs(r_max[kPhi]), std::abs(r_min[kPhi]));
  a.min_cl = u_min[kCL];
  a.max_cl = u_max[kCL];
  a.max_abs_cl_rate_per_s = std::max(std::abs(r_max[kCL]), std::abs(r_min[kCL]));
  apply_cycle_verdict(*exact, cb, rb, tolerances,
                      "at the collocation points and the re-integrated samples", a);

  if (trajectory != nullptr) {
    trajectory->t = Eigen::Map<const Vector>(times.data(), static_cast<Eigen::Index>(times.size()));
    trajectory->x = xs;
    trajectory->u = us;
    trajectory->p = p;
    trajectory->tf = tf;
    trajectory->running_cost = 0.0;
  }
  if (reintegrated != nullptr) *reintegrated = re;
  return a;
}

}  // namespace

CycleAnalysis analyze_collocated_cycle(const Collocation& c, const ConstVectorRef& z,
                                       const CycleTolerances& tolerances, int samples_per_interval,
                                       Trajectory* trajectory, CycleReintegration* reintegrated) {
  check_cycle_arguments(c.ocp(), static_cast<int>(z.size()), c.num_variables(),
                        samples_per_interval, tolerances);
  const double tf = z(c.tf_index());
  // Interval k's Bernstein coefficients of each channel's value and rate, computed once per
  // interval (the samples of an interval come in a row).
  std::vector<double> b[2], db[2];
  int coefficients_of = -1;
  ControlHistory control;
  control.sample = [&](int k, double tau, double* u, double* rate) {
    const Collocation::Scheme& s = c.scheme(k);
    const int d = static_cast<int>(s.tau.size()) - 1;
    if (k != coefficients_of) {
      const double h = (c.mesh().breaks[k + 1] - c.mesh().breaks[k]) * tf;
      for (int ch = 0; ch < 2; ++ch) {
        b[ch].assign(d + 1, 0.0);
        db[ch].assign(std::max(d, 1), 0.0);
        for (int i = 0; i <= d; ++i)
          for (int q = 0; q <= d; ++q)
            b[ch][i] += s.bernstein(i, q) * z(c.control_index(c.first_point(k) + q) + ch);
        for (int i = 0; i < d; ++i) db[ch][i] = d * (b[ch][i + 1] - b[ch][i]) / h;
      }
      coefficients_of = k;
    }
    for (int ch = 0; ch < 2; ++ch) {
      u[ch] = bernstein_value(b[ch], tau);
      rate[ch] = d > 0 ? bernstein_value(db[ch], tau) : 0.0;
    }
  };
  Vector xs(6);
  control.at = [&](double t, VectorRef u) { c.evaluate(z, std::clamp(t / tf, 0.0, 1.0), xs, u); };
  return analyze_cycle_under(c, z, control, tolerances, samples_per_interval, trajectory,
                             reintegrated);
}

CycleAnalysis analyze_collocated_cycle(const ParameterizedCollocation& c, const ConstVectorRef& z,
                                       const CycleTolerances& tolerances, int samples_per_interval,
                                       Trajectory* trajectory, CycleReintegration* reintegrated) {
  check_cycle_arguments(c.ocp(), static_cast<int>(z.size()), c.num_variables(),
                        samples_per_interval, tolerances);
  const double tf = z(c.tf_index());
  const Vector theta = z.segment(c.theta_offset(), c.controls().num_parameters());
  const CollocationMesh& mesh = c.mesh();
  Vector value(2), rate(2);
  ControlHistory control;
  control.sample = [&](int k, double tau, double* u, double* r) {
    const double s =
        std::clamp(mesh.breaks[k] + tau * (mesh.breaks[k + 1] - mesh.breaks[k]), 0.0, 1.0);
    c.controls().evaluate(theta, tf, s, -1.0, value);
    c.controls().evaluate_rate(theta, tf, s, rate);
    for (int ch = 0; ch < 2; ++ch) {
      u[ch] = value(ch);
      r[ch] = rate(ch);
    }
  };
  control.at = [&](double t, VectorRef u) {
    c.controls().evaluate(theta, tf, std::clamp(t / tf, 0.0, 1.0), -1.0, u);
  };
  return analyze_cycle_under(c.base(), c.to_base(z), control, tolerances, samples_per_interval,
                             trajectory, reintegrated);
}

namespace {

// The collocated model: the wind smoothed, the airspeed box tightened by the margin.
std::shared_ptr<const ClosedCycleOcp> collocated_model(
    const std::shared_ptr<const ClosedCycleOcp>& ocp, const CycleCollocationOptions& options) {
  options.validate();
  if (!ocp) throw std::invalid_argument("solve_cycle_collocation: null OCP");
  std::shared_ptr<const ClosedCycleOcp> smoothed =
      options.smoothing_m > 0.0 ? with_wind_smoothing(*ocp, options.smoothing_m) : ocp;
  OcpInfo info = smoothed->info();
  info.state_bounds.lower(kV) += options.airspeed_margin_mps;
  info.state_bounds.upper(kV) -= options.airspeed_margin_mps;
  return std::make_shared<const ClosedCycleOcp>(smoothed->model(), info);
}

// Solves from z0 (clipped to the bounds) with refinement, then the verdict on the scenario's own
// OCP (its airspeed box), same layout of z.
template <class Transcription, class MakeVerdict>
CycleCollocationResult solve_and_judge(const Transcription& initial, Vector z0,
                                       const NlpSolver& solver,
                                       const CycleCollocationOptions& options,
                                       const MakeVerdict& make_verdict,
                                       std::chrono::steady_clock::time_point start) {
  const Bounds& vb = initial.variable_bounds();
  z0 = z0.cwiseMax(vb.lower).cwiseMin(vb.upper);
  CycleCollocationResult out;
  out.refinement = solve_with_mesh_refinement(initial, z0, solver, options.refinement);
  out.solution = out.refinement.result.solution;
  const Collocation& last = *out.refinement.collocation;
  const int expected = out.refinement.parameterized ? out.refinement.parameterized->num_variables()
                                                    : last.num_variables();
  if (out.solution.size() != expected) {
    out.cycle.violation = "the solve returned no point (" + out.refinement.message + ")";
  } else {
    const Vector zb = out.refinement.parameterized
                          ? out.refinement.parameterized->to_base(out.solution)
                          : out.solution;
    out.collocated_gain_m = zb(last.state_index(last.num_points() - 1) + kH) - zb(kH);
    const Transcription verdict = make_verdict(last.mesh());
    out.cycle =
        analyze_collocated_cycle(verdict, out.solution, options.tolerances,
                                 options.samples_per_interval, &out.trajectory, &out.reintegrated);
  }
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace

CycleCollocationResult solve_cycle_collocation(std::shared_ptr<const ClosedCycleOcp> ocp,
                                               const Trajectory& guess, const NlpSolver& solver,
                                               const CycleCollocationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const auto model = collocated_model(ocp, options);
  const CollocationOptions transcription{true, options.scaling};
  const Collocation initial(
      model, options.method,
      CollocationMesh::uniform(options.intervals, options.method, options.radau_points),
      transcription);
  return solve_and_judge(
      initial, initial.guess_from_trajectory(guess), solver, options,
      [&](const CollocationMesh& mesh) {
        return Collocation(ocp, options.method, mesh, transcription);
      },
      start);
}

CycleCollocationResult solve_cycle_collocation(std::shared_ptr<const ClosedCycleOcp> ocp,
                                               const ControlParameterization& controls,
                                               const Trajectory& guess, const Vector& theta0,
                                               const NlpSolver& solver,
                                               const CycleCollocationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const auto model = collocated_model(ocp, options);
  if (options.scaling.mode != ScalingMode::kNone)
    throw std::invalid_argument(
        "CycleCollocationOptions.scaling must be none with a control parameterization");
  const ParameterizedCollocation initial(
      model, controls, options.method,
      CollocationMesh::uniform(options.intervals, options.method, options.radau_points));
  const Vector theta =
      theta0.size() > 0 ? theta0 : fit_control_parameters(controls, guess.t, guess.u);
  return solve_and_judge(
      initial, initial.guess(guess, theta), solver, options,
      [&](const CollocationMesh& mesh) {
        return ParameterizedCollocation(ocp, controls, options.method, mesh);
      },
      start);
}

}  // namespace updraft
