#include "updraft/problems/closed_cycle.hpp"

#include <algorithm>
#include <limits>
#include <vector>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "updraft/core/adaptive_integration.hpp"
#include "updraft/core/control_bounds.hpp"
#include "updraft/core/single_shooting.hpp"

namespace updraft {

void CycleTolerances::validate() const {
  auto check = [](double v, const char* field) {
    if (!(std::isfinite(v) && v > 0.0)) {
      std::ostringstream os;
      os << "CycleTolerances." << field << " must be finite and > 0, got " << v;
      throw std::invalid_argument(os.str());
    }
  };
  check(position_m, "position_m");
  check(airspeed_mps, "airspeed_mps");
  check(angle_rad, "angle_rad");
  check(bound_relative, "bound_relative");
}

std::string CycleAnalysis::summary() const {
  std::ostringstream os;
  os.precision(4);
  os << "gain " << altitude_gain_m << " m in " << tf_s << " s, closure [x " << closure[0]
     << " m, y " << closure[1] << " m, V " << closure[2] << " m/s, gamma " << closure[3]
     << " rad, psi " << closure[4] << " rad], V " << min_airspeed_mps << ".." << max_airspeed_mps
     << " m/s, " << (feasible ? "feasible" : "INFEASIBLE (" + violation + ")");
  return os.str();
}

ClosedCycleModel with_wind_smoothing(ClosedCycleModel model, double smoothing_m) {
  std::vector<WindComponent> components = model.wind.components();
  for (WindComponent& c : components) {
    std::visit(
        [&](auto& m) {
          if constexpr (requires { m.smoothing_m; }) m.smoothing_m = smoothing_m;
        },
        c);
  }
  model.wind = WindField(std::move(components));
  return model;
}

std::shared_ptr<const ClosedCycleOcp> with_wind_smoothing(const ClosedCycleOcp& ocp,
                                                          double smoothing_m) {
  return std::make_shared<ClosedCycleOcp>(with_wind_smoothing(ocp.model(), smoothing_m),
                                          ocp.info());
}

double wind_smoothing(const ClosedCycleModel& model) {
  double w = 0.0;
  for (const WindComponent& c : model.wind.components()) {
    std::visit(
        [&](const auto& m) {
          if constexpr (requires { m.smoothing_m; }) w = std::max(w, m.smoothing_m);
        },
        c);
  }
  return w;
}

namespace {

// Whether `excess` over bound b is within the tolerance of CycleTolerances::bound_relative.
bool within(double excess, double bound, const CycleTolerances& tol) {
  return excess <= tol.bound_relative * std::max(1.0, std::abs(bound));
}

// Whether bound i (0 phi, 1 phi rate, 2 CL, 3 CL rate, 4 V) of `a` is exceeded beyond tolerance.
bool bound_exceeded(const CycleAnalysis& a, const Bounds& cb, const Bounds& rb,
                    const OcpInfo& info, const CycleTolerances& tol, int i) {
  auto magnitude = [](const Bounds& b, int c) {
    return std::max(std::abs(b.lower(c)), std::abs(b.upper(c)));
  };
  const BoundViolations& bv = a.bound_violations;
  switch (i) {
    case 0:
      return !within(bv.phi_rad, magnitude(cb, kPhi), tol);
    case 1:
      return !within(bv.phi_rate_rad_s, magnitude(rb, kPhi), tol);
    case 2:
      return !within(bv.cl, magnitude(cb, kCL), tol);
    case 3:
      return !within(bv.cl_rate_per_s, magnitude(rb, kCL), tol);
    default:
      return !within(bv.airspeed_mps, magnitude(info.state_bounds, kV), tol);
  }
}

// The bound extremes of MODELS.md section 4 along the cycle (see CycleTolerances): fills the
// airspeed range, the control extremes, bound_violations and bounds_held of `a`.
void check_bounds_along_cycle(const ClosedCycleOcp& ocp, const ControlParameterization& controls,
                              const SingleShooting& shooting, const ConstVectorRef& v,
                              const Trajectory& tr, const CycleTolerances& tol,
                              CycleAnalysis& a) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const OcpInfo& info = ocp.info();
  const int n = shooting.steps();
  const int nu = controls.num_controls();
  Vector x0(6), theta(controls.num_parameters()), p(0);
  double tf = 0.0;
  shooting.layout().unpack(v, x0, theta, p, tf);

  // Per channel: value range and rate range over [0, tf].
  std::vector<double> u_max(nu, -kInf), u_min(nu, kInf), r_max(nu, -kInf), r_min(nu, kInf);
  const ControlBoundConstraints rows(controls, n, ControlBoundConstraints::Form::kExactExtremes);
  ControlBoundConstraints::RowDerivatives d;
  for (int r = 0; r < rows.size(); ++r) {
    rows.derivatives(r, theta, tf, false, d);
    const auto& row = rows.rows()[r];
    const int c = row.channel;
    switch (row.kind) {
      case ControlBoundConstraints::Kind::kValueMax:
        u_max[c] = std::max(u_max[c], d.value);
        break;
      case ControlBoundConstraints::Kind::kValueMin:
        u_min[c] = std::min(u_min[c], d.value);
        break;
      case ControlBoundConstraints::Kind::kRateMax:
        r_max[c] = std::max(r_max[c], d.value);
        break;
      case ControlBoundConstraints::Kind::kRateMin:
        r_min[c] = std::min(r_min[c], d.value);
        break;
      case ControlBoundConstraints::Kind::kJump:
        r_max[c] = std::max(r_max[c], d.value);
        r_min[c] = std::min(r_min[c], d.value);
        break;
    }
  }
  // The controls at every RK4 stage time and the airspeed at every stage point.
  double v_min = kInf, v_max = -kInf;
  Vector u(nu), udot(nu), ua(nu), ub(nu), uc(nu);
  Vector xk(6), xs(6), k1(6), k2(6), k3(6);
  auto sample = [&](double tau, double tau_mid, Vector& out) {
    controls.evaluate(theta, tf, tau, tau_mid, out);
    controls.evaluate_rate(theta, tf, tau, udot);
    for (int c = 0; c < nu; ++c) {
      u_max[c] = std::max(u_max[c], out(c));
      u_min[c] = std::min(u_min[c], out(c));
      r_max[c] = std::max(r_max[c], udot(c));
      r_min[c] = std::min(r_min[c], udot(c));
    }
  };
  auto airspeed = [&](double value) {
    v_min = std::min(v_min, value);
    v_max = std::max(v_max, value);
  };
  const double h = tf / n;
  for (int k = 0; k <= n; ++k) airspeed(tr.x(k, kV));
  for (int k = 0; k < n; ++k) {
    const double mid = (k + 0.5) / n;
    sample(static_cast<double>(k) / n, mid, ua);
    sample(mid, mid, ub);
    sample(static_cast<double>(k + 1) / n, mid, uc);
    const double t = k * h;
    xk = tr.x.row(k).transpose();
    ocp.dynamics(t, xk, ua, p, k1);
    xs = xk + 0.5 * h * k1;
    airspeed(xs(kV));
    ocp.dynamics(t + 0.5 * h, xs, ub, p, k2);
    xs = xk + 0.5 * h * k2;
    airspeed(xs(kV));
    ocp.dynamics(t + 0.5 * h, xs, ub, p, k3);
    xs = xk + h * k3;
    airspeed(xs(kV));
  }
  a.min_airspeed_mps = v_min;
  a.max_airspeed_mps = v_max;

  auto excess = [](double hi_value, double lo_value, double lo, double hi) {
    return std::max({0.0, hi_value - hi, lo - lo_value});
  };
  const Bounds& cb = controls.control_bounds();
  const Bounds& rb = controls.rate_bounds();
  BoundViolations& bv = a.bound_violations;
  bv.phi_rad = excess(u_max[kPhi], u_min[kPhi], cb.lower(kPhi), cb.upper(kPhi));
  bv.phi_rate_rad_s = excess(r_max[kPhi], r_min[kPhi], rb.lower(kPhi), rb.upper(kPhi));
  bv.cl = excess(u_max[kCL], u_min[kCL], cb.lower(kCL), cb.upper(kCL));
  bv.cl_rate_per_s = excess(r_max[kCL], r_min[kCL], rb.lower(kCL), rb.upper(kCL));
  bv.airspeed_mps =
      excess(v_max, v_min, info.state_bounds.lower(kV), info.state_bounds.upper(kV));
  if (!std::isfinite(v_min) || !std::isfinite(v_max)) bv.airspeed_mps = kInf;
  a.max_abs_phi_rad = std::max(std::abs(u_max[kPhi]), std::abs(u_min[kPhi]));
  a.max_abs_phi_rate_rad_s = std::max(std::abs(r_max[kPhi]), std::abs(r_min[kPhi]));
  a.min_cl = u_min[kCL];
  a.max_cl = u_max[kCL];
  a.max_abs_cl_rate_per_s = std::max(std::abs(r_max[kCL]), std::abs(r_min[kCL]));
  a.bounds_held = true;
  for (int i = 0; i < 5; ++i)
    a.bounds_held = a.bounds_held && !bound_exceeded(a, controls.control_bounds(),
                                                     controls.rate_bounds(), info, tol, i);
}

// One phrase naming the first bound that is not held, e.g. "max |phidot| = 0.9 rad/s > 0.785".
std::string bound_violation_text(const CycleAnalysis& a, const CycleTolerances& tol,
                                 const ClosedCycleOcp& ocp, const Bounds& cb, const Bounds& rb,
                                 const std::string& where) {
  std::ostringstream os;
  os.precision(4);
  const OcpInfo& info = ocp.info();
  const BoundViolations& bv = a.bound_violations;
  if (bound_exceeded(a, cb, rb, info, tol, 0)) {
    os << "bank exceeds its bound by " << bv.phi_rad << " rad (max |phi| = " << a.max_abs_phi_rad
       << " rad, bound " << cb.lower(kPhi) << ".." << cb.upper(kPhi) << ")";
  } else if (bound_exceeded(a, cb, rb, info, tol, 1)) {
    os << "bank rate exceeds its bound by " << bv.phi_rate_rad_s
       << " rad/s (max |phidot| = " << a.max_abs_phi_rate_rad_s << " rad/s, bound "
       << rb.upper(kPhi) << ")";
  } else if (bound_exceeded(a, cb, rb, info, tol, 2)) {
    os << "CL exceeds its bound by " << bv.cl << " (CL " << a.min_cl << ".." << a.max_cl
       << ", bound " << cb.lower(kCL) << ".." << cb.upper(kCL) << ")";
  } else if (bound_exceeded(a, cb, rb, info, tol, 3)) {
    os << "CL rate exceeds its bound by " << bv.cl_rate_per_s
       << " 1/s (max |CLdot| = " << a.max_abs_cl_rate_per_s << " 1/s, bound " << rb.upper(kCL)
       << ")";
  } else {
    os << "V = " << a.min_airspeed_mps << ".." << a.max_airspeed_mps << " m/s " << where
       << ", outside " << info.state_bounds.lower(kV) << ".."
       << info.state_bounds.upper(kV) << " m/s";
  }
  return os.str();
}

}  // namespace

void apply_cycle_verdict(const ClosedCycleOcp& ocp, const Bounds& control_bounds,
                         const Bounds& rate_bounds, const CycleTolerances& tolerances,
                         const std::string& airspeed_where, CycleAnalysis& a) {
  a.bounds_held = true;
  for (int i = 0; i < 5; ++i)
    a.bounds_held = a.bounds_held && !bound_exceeded(a, control_bounds, rate_bounds, ocp.info(),
                                                     tolerances, i);
  bool finite = std::isfinite(a.altitude_gain_m);
  for (double c : a.closure) finite = finite && std::isfinite(c);
  if (!finite) {  // no closure to compare: the simulation left the finite numbers
    a.max_closure_ratio = std::numeric_limits<double>::infinity();
    a.violation = "non-finite trajectory, the simulation diverged";
    a.feasible = false;
    return;
  }
  a.max_closure_ratio = 0.0;
  static const char* kNames[5] = {"dx", "dy", "dV", "dgamma", "dpsi"};
  static const char* kUnits[5] = {"m", "m", "m/s", "rad", "rad"};
  std::ostringstream why;
  why.precision(4);
  for (int i = 0; i < 5; ++i) {
    const double ratio = std::abs(a.closure[i]) / tolerances.of(i);
    a.max_closure_ratio = std::max(a.max_closure_ratio, ratio);
    if (!(ratio <= 1.0) && why.tellp() == 0) {
      why << "|" << kNames[i] << "| = " << std::abs(a.closure[i]) << " " << kUnits[i] << " > "
          << tolerances.of(i) << " " << kUnits[i];
    }
  }
  if (why.tellp() == 0 && !a.bounds_held) {
    why << bound_violation_text(a, tolerances, ocp, control_bounds, rate_bounds, airspeed_where);
  }
  a.violation = why.str();
  a.feasible = a.violation.empty();
}

CycleAnalysis analyze_cycle(const ClosedCycleOcp& ocp, const ControlParameterization& controls,
                            int steps, const ConstVectorRef& v, const CycleTolerances& tolerances) {
  tolerances.validate();
  std::shared_ptr<const ClosedCycleOcp> exact;
  if (wind_smoothing(ocp.model()) > 0.0) {
    exact = with_wind_smoothing(ocp, 0.0);
  } else {
    exact = std::shared_ptr<const ClosedCycleOcp>(&ocp, [](const ClosedCycleOcp*) {});
  }
  const SingleShooting shooting(exact, controls, steps);
  if (v.size() != shooting.num_variables()) {
    throw std::invalid_argument("analyze_cycle: decision vector has size " +
                                std::to_string(v.size()) + ", expected " +
                                std::to_string(shooting.num_variables()));
  }
  const Trajectory tr = shooting.simulate(v);
  const ClosedCycleModel& m = exact->model();
  const int n = steps;
  CycleAnalysis a;
  a.tf_s = tr.tf;
  a.altitude_gain_m = tr.x(n, kH) - tr.x(0, kH);
  a.climb_rate_mps = a.altitude_gain_m / a.tf_s;
  a.closure[0] = tr.x(n, kX) - tr.x(0, kX);
  a.closure[1] = tr.x(n, kY) - tr.x(0, kY);
  a.closure[2] = tr.x(n, kV) - tr.x(0, kV);
  a.closure[3] = tr.x(n, kGamma) - tr.x(0, kGamma);
  a.closure[4] = tr.x(n, kPsi) - tr.x(0, kPsi) - m.heading_change_rad;
  a.airspeed_lower_mps = ocp.info().state_bounds.lower(kV);
  a.airspeed_upper_mps = ocp.info().state_bounds.upper(kV);
  check_bounds_along_cycle(*exact, controls, shooting, v, tr, tolerances, a);

  apply_cycle_verdict(ocp, controls.control_bounds(), controls.rate_bounds(), tolerances,
                      "at the RK4 stage points", a);
  return a;
}

CycleReintegration reintegrate_cycle(const ClosedCycleOcp& ocp,
                                     const ControlParameterization& controls, int steps,
                                     const ConstVectorRef& v, const CycleTolerances& tolerances) {
  const std::shared_ptr<const ClosedCycleOcp> exact = with_wind_smoothing(ocp, 0.0);
  const SingleShooting shooting(exact, controls, steps);
  if (v.size() != shooting.num_variables())
    throw std::invalid_argument("reintegrate_cycle: decision vector has size " +
                                std::to_string(v.size()) + ", expected " +
                                std::to_string(shooting.num_variables()));
  Vector x0(6), theta(controls.num_parameters()), p(0);
  double tf = 0.0;
  shooting.layout().unpack(v, x0, theta, p, tf);
  const AdaptiveIntegrationResult r = integrate_adaptive(*exact, controls, theta, p, tf, x0);
  CycleReintegration out;
  out.ok = r.ok;
  out.message = r.message;
  out.steps = r.accepted_steps;
  const Vector& xf = r.x_final;
  out.altitude_gain_m = xf(kH) - x0(kH);
  out.closure = {xf(kX) - x0(kX), xf(kY) - x0(kY), xf(kV) - x0(kV), xf(kGamma) - x0(kGamma),
                 xf(kPsi) - x0(kPsi) - exact->model().heading_change_rad};
  for (int i = 0; i < 5; ++i)
    out.max_closure_ratio =
        std::max(out.max_closure_ratio, std::abs(out.closure[i]) / tolerances.of(i));
  if (!std::isfinite(out.max_closure_ratio)) out.ok = false;
  return out;
}

double cycle_objective(const ClosedCycleOcp& ocp, const CycleAnalysis& cycle) {
  return ocp.model().objective == CycleObjective::kClimbRate ? -cycle.climb_rate_mps
                                                             : -cycle.altitude_gain_m;
}

}  // namespace updraft
