#include "updraft/cycles/closed_cycle_solve.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "cycle_internal.hpp"
#include "updraft/solvers/internal.hpp"
#include "updraft/solvers/shooting_problem.hpp"

namespace updraft {

using internal::require;

CycleGuessKind parse_cycle_guess_kind(const std::string& name) {
  if (name == "default") return CycleGuessKind::kDefault;
  if (name == "random") return CycleGuessKind::kRandom;
  if (name == "manoeuvre") return CycleGuessKind::kManoeuvre;
  throw std::invalid_argument("unknown guess '" + name + "' (expected default, random, manoeuvre)");
}

std::string to_string(CycleGuessKind kind) {
  switch (kind) {
    case CycleGuessKind::kRandom:
      return "random";
    case CycleGuessKind::kManoeuvre:
      return "manoeuvre";
    case CycleGuessKind::kDefault:
      break;
  }
  return "default";
}

const std::vector<std::string>& closed_cycle_method_names() {
  static const std::vector<std::string> names = {"pso", "ds", "ds-lbfgs", "hybrid", "hybrid-lbfgs"};
  return names;
}

bool is_closed_cycle_method(const std::string& name) {
  const auto& names = closed_cycle_method_names();
  return std::find(names.begin(), names.end(), name) != names.end();
}

std::string composition_global_method(const std::string& global) {
  if (!is_closed_cycle_method(global)) {
    throw std::invalid_argument("composition_global_method: '" + global + "' is not a method");
  }
  if (global == "ds") return "ds-lbfgs";
  if (global == "hybrid") return "hybrid-lbfgs";
  return global;
}

namespace {

bool is_hybrid(const std::string& solver) { return solver.rfind("hybrid", 0) == 0; }
bool is_lbfgs(const std::string& solver) {
  return solver == "ds-lbfgs" || solver == "hybrid-lbfgs";
}

const char* direction_name(DsDirection d) {
  return d == DsDirection::kLbfgs ? "kLbfgs" : "kConjugateGradient";
}

}  // namespace

ClosedCycleSolveOptions::ClosedCycleSolveOptions() : ClosedCycleSolveOptions("hybrid") {}

ClosedCycleSolveOptions::ClosedCycleSolveOptions(const std::string& method) : solver(method) {
  if (!is_closed_cycle_method(method)) {
    throw std::invalid_argument("ClosedCycleSolveOptions: unknown method '" + method +
                                "' (expected pso, ds, ds-lbfgs, hybrid or hybrid-lbfgs)");
  }
  // pso: the paper's swarm parameters (PsoOptions' defaults) with 200 moves.
  pso.max_iterations = 200;
  if (method == "ds") {
    // The seed's DS runs "until Equations (86) are approximately satisfied": the gradient test
    // of DsOptions, with a cap on the line searches.
    ds.max_iterations = 2000;
  }
  // "hybrid": HybridOptions' defaults are Tables 2-10 and 2-13; its DS blocks and the later
  // stages use the seed's CG (DsOptions' default direction).
  if (is_lbfgs(method)) {
    // The project's tuned budgets (docs/best_cycles.md, "Tuning"): the paper's swarm parameters
    // with a shorter final polish, since the continuation stages polish anyway.
    ds.direction = DsDirection::kLbfgs;
    ds.lbfgs_memory = 20;
    ds.max_iterations = 400;
    hybrid.ds.direction = DsDirection::kLbfgs;
    hybrid.ds.lbfgs_memory = 20;
    hybrid.polish_max_iterations = 100;
  }
  if (method == "hybrid-lbfgs") {
    // From a default (structured) guess the swarm's first block was measured to lose gain (S1
    // median 17.8 -> 19.1 m, S2 26.1 -> 28.3 m without it, docs/closed_cycle_solvers.md): HS
    // starts with DS blocks of 60 iterations and uses PSO only for the eq 91 restarts. Random
    // guesses get the swarm first (random_guess_initial_pso_iterations, over
    // random_guess_region_fraction).
    hybrid.initial_pso_iterations = 0;
    hybrid.ds_steps = 60;
  }
}

void ClosedCycleSolveOptions::validate() const {
  require(is_closed_cycle_method(solver), "ClosedCycleSolveOptions.solver",
          "pso, ds, ds-lbfgs, hybrid or hybrid-lbfgs", "'" + solver + "'");
  if (solver != "pso") {
    const DsDirection want =
        is_lbfgs(solver) ? DsDirection::kLbfgs : DsDirection::kConjugateGradient;
    const std::string requirement = std::string(direction_name(want)) + " for solver " + solver;
    require(ds.direction == want, "ClosedCycleSolveOptions.ds.direction", requirement.c_str(),
            direction_name(ds.direction));
    if (is_hybrid(solver)) {
      require(hybrid.ds.direction == want, "ClosedCycleSolveOptions.hybrid.ds.direction",
              requirement.c_str(), direction_name(hybrid.ds.direction));
    }
  }
  require(guess == CycleGuessKind::kDefault || guess == CycleGuessKind::kRandom ||
              guess == CycleGuessKind::kManoeuvre,
          "ClosedCycleSolveOptions.guess", "default, random or manoeuvre", static_cast<int>(guess));
  require(num_threads >= 0, "ClosedCycleSolveOptions.num_threads", ">= 0", num_threads);
  require(!penalty_scales.empty(), "ClosedCycleSolveOptions.penalty_scales", "non-empty",
          "an empty list");
  for (std::size_t i = 0; i < penalty_scales.size(); ++i) {
    const std::string field = "ClosedCycleSolveOptions.penalty_scales[" + std::to_string(i) + "]";
    require(std::isfinite(penalty_scales[i]) && penalty_scales[i] > 0.0, field.c_str(),
            "finite and > 0", penalty_scales[i]);
    if (i > 0) {
      require(penalty_scales[i] >= penalty_scales[i - 1], field.c_str(), ">= the previous scale",
              penalty_scales[i]);
    }
  }
  require(std::isfinite(airspeed_weight) && airspeed_weight >= 0.0,
          "ClosedCycleSolveOptions.airspeed_weight", "finite and >= 0", airspeed_weight);
  require(std::isfinite(airspeed_margin_mps) && airspeed_margin_mps >= 0.0,
          "ClosedCycleSolveOptions.airspeed_margin_mps", "finite and >= 0", airspeed_margin_mps);
  require(std::isfinite(control_bound_scale) && control_bound_scale > 0.0,
          "ClosedCycleSolveOptions.control_bound_scale", "finite and > 0", control_bound_scale);
  require(std::isfinite(control_bound_margin) && control_bound_margin >= 0.0,
          "ClosedCycleSolveOptions.control_bound_margin", "finite and >= 0",
          control_bound_margin);
  require(std::isfinite(smoothing_m) && smoothing_m >= 0.0, "ClosedCycleSolveOptions.smoothing_m",
          "finite and >= 0", smoothing_m);
  require(continuation_iterations >= 0, "ClosedCycleSolveOptions.continuation_iterations", ">= 0",
          continuation_iterations);
  require(exact_polish_iterations >= 0, "ClosedCycleSolveOptions.exact_polish_iterations", ">= 0",
          exact_polish_iterations);
  require(continuation_region > 0.0 && continuation_region <= 1.0,
          "ClosedCycleSolveOptions.continuation_region", "in (0, 1]", continuation_region);
  require(random_guess_region_fraction > 0.0 && random_guess_region_fraction <= 1.0,
          "ClosedCycleSolveOptions.random_guess_region_fraction", "in (0, 1]",
          random_guess_region_fraction);
  require(random_guess_initial_pso_iterations >= 0,
          "ClosedCycleSolveOptions.random_guess_initial_pso_iterations", ">= 0",
          random_guess_initial_pso_iterations);
  require(rescue_attempts >= 0, "ClosedCycleSolveOptions.rescue_attempts", ">= 0", rescue_attempts);
  require(multiplier_updates >= 0, "ClosedCycleSolveOptions.multiplier_updates", ">= 0",
          multiplier_updates);
  require(multiplier_tolerance >= 0.0, "ClosedCycleSolveOptions.multiplier_tolerance", ">= 0",
          multiplier_tolerance);
  require(restoration_iterations >= 0, "ClosedCycleSolveOptions.restoration_iterations", ">= 0",
          restoration_iterations);
  require(max_wall_time_s > 0.0, "ClosedCycleSolveOptions.max_wall_time_s", "> 0", max_wall_time_s);
  tolerances.validate();
  pso.validate();
  ds.validate();
  hybrid.validate();
}

namespace {

// Calls draw(shooting, draw_seed) with the draw seeds of `seed`, up to 100 times, until the drawn
// shooting vector simulates to a finite cost on the exact model; returns the last draw.
template <class Draw>
Vector draw_simulable(const ClosedCycleOcp& ocp, const ControlParameterization& controls, int steps,
                      std::uint64_t seed, Draw draw) {
  const SingleShooting shooting(with_wind_smoothing(ocp, 0.0), controls, steps);
  SingleShooting::Workspace ws = shooting.make_workspace();
  std::uint64_t state = seed;
  std::uint64_t draw_state = internal::splitmix64(state);
  Vector v;
  for (int k = 0; k < 100; ++k) {
    v = draw(shooting, internal::splitmix64(draw_state));
    if (std::isfinite(shooting.objective(v, ws))) break;
  }
  return v;
}

}  // namespace

Vector draw_cycle_guess(const ClosedCycleOcp& ocp, const ControlParameterization& controls,
                        int steps, std::uint64_t seed) {
  return draw_simulable(ocp, controls, steps, seed,
                        [](const SingleShooting& shooting, std::uint64_t draw_seed) {
                          return random_point_in_box(shooting.variable_bounds(), draw_seed);
                        });
}

Vector draw_manoeuvre_guess(const ClosedCycleOcp& ocp, const ControlParameterization& controls,
                            int steps, std::uint64_t seed) {
  const OcpInfo& info = ocp.info();
  if (controls.num_controls() != 2 || info.control_bounds.size() != 2) {
    throw std::invalid_argument("draw_manoeuvre_guess: needs the controls [phi, CL]");
  }
  if (!(info.control_bounds.upper(kCL) > 0.0)) {
    throw std::invalid_argument("draw_manoeuvre_guess: needs a positive upper bound on CL");
  }
  const GliderParameters& glider = ocp.model().glider;
  const double g = glider.gravity_mps2;
  const Bounds& x0_bounds = info.initial_state_bounds;
  const double bank_max = std::min(std::abs(info.control_bounds.lower(kPhi)),
                                   std::abs(info.control_bounds.upper(kPhi)));
  const double bank_rate_max =
      info.control_rate_bounds.size() == 2
          ? std::min(std::abs(info.control_rate_bounds.lower(kPhi)),
                     std::abs(info.control_rate_bounds.upper(kPhi)))
          : std::numeric_limits<double>::infinity();
  const double cl_max = info.control_bounds.upper(kCL);
  const auto draw = [&](const SingleShooting& shooting, std::uint64_t draw_seed) {
    internal::Random rng(draw_seed);
    const auto uniform = [&rng](double lo, double hi) { return lo + rng.uniform() * (hi - lo); };
    const double tf = uniform(0.5 * (info.tf_lower + info.tf_upper), info.tf_upper);
    const double cl = uniform(0.6, 1.0) * cl_max;
    Vector x0 = 0.5 * (x0_bounds.lower + x0_bounds.upper);
    const double v_lift =
        std::sqrt(2.0 * glider.mass_kg * g / (glider.air_density_kgpm3 * glider.wing_area_m2 * cl));
    x0(kV) = std::clamp(v_lift * uniform(0.95, 1.15), x0_bounds.lower(kV), x0_bounds.upper(kV));
    x0(kY) = uniform(x0_bounds.lower(kY), 0.5 * (x0_bounds.lower(kY) + x0_bounds.upper(kY)));
    const double psi_mid = 0.5 * (x0_bounds.lower(kPsi) + x0_bounds.upper(kPsi));
    const double psi_half = 0.25 * (x0_bounds.upper(kPsi) - x0_bounds.lower(kPsi));
    x0(kPsi) = uniform(psi_mid - psi_half, psi_mid + psi_half);
    x0(kGamma) = 0.0;  // clipped to its bounds with the rest below
    const int cycles = rng.uniform() < 0.25 ? 2 : 1;
    const double phase = rng.uniform() < 0.5 ? 0.0 : std::numbers::pi;
    const double mean = std::atan(ocp.model().heading_change_rad * x0(kV) / (g * tf));
    double amplitude = uniform(0.1, 0.4) * bank_max;
    if (std::isfinite(bank_rate_max)) {
      amplitude = std::min(amplitude, 0.9 * bank_rate_max * tf / (2.0 * std::numbers::pi * cycles));
    }
    Vector theta = Vector::Zero(controls.num_parameters());
    controls.set_sine(kPhi, mean, amplitude, cycles, phase, tf, theta);
    controls.set_sine(kCL, cl, 0.0, 1, 0.0, tf, theta);
    const Bounds& box = shooting.layout().bounds();
    const Vector v =
        shooting.layout().pack(x0, theta, Vector::Zero(info.parameter_bounds.size()), tf);
    return Vector(v.cwiseMax(box.lower).cwiseMin(box.upper));
  };
  return draw_simulable(ocp, controls, steps, seed, draw);
}

namespace internal {

CommonOptions cycle_stage_options(const ClosedCycleSolveResult& out, const std::string& stage,
                                  const ProgressCallback& callback, double t0,
                                  double max_wall_time_s) {
  CommonOptions common;
  common.max_wall_time_s = std::max(1e-3, max_wall_time_s - t0);
  if (callback) {
    const SolverResult& agg = out.solve;
    const int first = static_cast<int>(agg.history.size());
    const long cost0 = agg.cost_evals, grad0 = agg.grad_evals;
    common.callback = [callback, stage, first, cost0, grad0, t0](const IterationRecord& r) {
      IterationRecord rec = r;
      rec.iteration += first;
      rec.cost_evals += cost0;
      rec.grad_evals += grad0;
      rec.elapsed_s += t0;
      rec.phase = stage + ":" + rec.phase;
      return callback(rec);
    };
  }
  return common;
}

void append_history(ClosedCycleSolveResult& out, const std::string& prefix,
                    const std::vector<IterationRecord>& history, double t0) {
  SolverResult& agg = out.solve;
  for (IterationRecord rec : history) {
    rec.iteration = static_cast<int>(agg.history.size());
    rec.cost_evals += agg.cost_evals;
    rec.grad_evals += agg.grad_evals;
    rec.elapsed_s += t0;
    rec.phase = prefix + rec.phase;
    agg.history.push_back(std::move(rec));
  }
}

void append_cycle_stage(ClosedCycleSolveResult& out, const std::string& stage, double rho,
                        double smoothing_m, const SolverResult& r, double t0) {
  SolverResult& agg = out.solve;
  out.stages.push_back(
      {stage, rho, smoothing_m, r.status, r.objective, r.cost_evals, r.grad_evals, r.wall_time_s});
  append_history(out, stage + ":", r.history, t0);
  agg.cost_evals += r.cost_evals;
  agg.grad_evals += r.grad_evals;
  agg.iterations += r.iterations;
  agg.status = r.status;
  agg.message = stage + ": " + r.message;
  if (is_usable(r.status)) agg.objective = r.objective;
}

}  // namespace internal

Vector random_point_in_box(const Bounds& bounds, std::uint64_t seed) {
  internal::Random rng(seed);
  Vector v(bounds.size());
  for (int i = 0; i < v.size(); ++i) {
    v[i] = bounds.lower[i] + rng.uniform() * (bounds.upper[i] - bounds.lower[i]);
  }
  return v;
}

namespace {

using Clock = std::chrono::steady_clock;

// The OCP used inside the penalty: V box tightened by the margin.
// With an augmented-Lagrangian shift s (size nb, or empty), the closure targets become
// bl = bu = -s, so the penalty rho (b + s)^2 / tol^2 equals the augmented Lagrangian
// lambda' b + rho |b / tol|^2 with lambda = 2 rho s / tol^2, up to a constant.
std::shared_ptr<const ClosedCycleOcp> penalty_base(const ClosedCycleOcp& ocp, double smoothing_m,
                                                   double margin, const Vector& shift = Vector()) {
  OcpInfo info = ocp.info();
  info.state_bounds.lower(kV) += margin;
  info.state_bounds.upper(kV) -= margin;
  if (shift.size() == info.boundary_bounds.size()) {
    info.boundary_bounds.lower -= shift;
    info.boundary_bounds.upper -= shift;
  }
  return std::make_shared<ClosedCycleOcp>(with_wind_smoothing(ocp.model(), smoothing_m), info);
}

PenaltyWeights penalty_weights(const ClosedCycleSolveOptions& o, double rho) {
  PenaltyWeights w;
  w.boundary.resize(5);
  for (int i = 0; i < 5; ++i) w.boundary[i] = rho / (o.tolerances.of(i) * o.tolerances.of(i));
  w.state = Vector::Zero(6);
  w.state[kV] = rho * o.airspeed_weight;
  w.path = Vector::Zero(0);
  return w;
}

std::unique_ptr<Solver> make_stage_solver(const ClosedCycleSolveOptions& o, bool first,
                                          int iterations, std::uint64_t seed) {
  if (is_hybrid(o.solver) && first) {
    HybridOptions h = o.hybrid;
    h.pso.seed = seed;
    h.pso.num_threads = o.num_threads;
    return std::make_unique<HybridSolver>(h);
  }
  if (o.solver == "pso") {
    PsoOptions p = o.pso;
    p.seed = seed;
    p.num_threads = o.num_threads;
    if (!first) {
      p.max_iterations = iterations;
      p.init_region_fraction = o.continuation_region;
    }
    return std::make_unique<PsoSolver>(p);
  }
  DsOptions d = o.ds;
  if (!first) d.max_iterations = iterations;
  return std::make_unique<DirectShootingSolver>(d);
}

// Gauss-Newton projection onto b(v) = 0 (see the header). Returns the restored point.
Vector restore_closure(const SingleShooting& exact, const ConstVectorRef& v0, int iterations) {
  const Bounds& b = exact.variable_bounds();
  const int n = exact.num_variables();
  SingleShooting::Workspace ws = exact.make_workspace();
  Vector v = v0, res(5);
  Matrix jac(5, n);
  Vector d2(n);
  for (int i = 0; i < n; ++i) {
    const double w = b.upper[i] - b.lower[i];
    d2[i] = (std::isfinite(w) && w > 0.0) ? w * w : 1.0;
  }
  for (int it = 0; it < iterations; ++it) {
    exact.boundary_jacobian(v, res, jac, ws);
    if (!res.allFinite() || !jac.allFinite()) break;
    Vector d = d2;
    for (int i = 0; i < n; ++i) {
      const double w = b.upper[i] - b.lower[i];
      if (v[i] <= b.lower[i] + 1e-12 * w || v[i] >= b.upper[i] - 1e-12 * w) d[i] = 0.0;
    }
    const Matrix jd = jac * d.asDiagonal();
    Matrix normal = jd * jac.transpose();
    normal.diagonal().array() += 1e-12 * std::max(1.0, normal.diagonal().maxCoeff());
    const Vector lambda = normal.ldlt().solve(res);
    const Vector step = -(jd.transpose() * lambda);
    v = (v + step).cwiseMax(b.lower).cwiseMin(b.upper);
  }
  return v;
}

}  // namespace

Vector stretch_to_tf_max(const SingleShooting& shooting, const Vector& v) {
  const Bounds& b = shooting.variable_bounds();
  const auto& names = shooting.layout().names();
  Vector out = v;
  int tf_index = -1;
  for (int i = 0; i < static_cast<int>(names.size()) && i < v.size(); ++i)
    if (names[i] == "tf") tf_index = i;
  if (tf_index < 0 || !std::isfinite(b.upper[tf_index]) || !(v[tf_index] > 0.0)) return out;
  const double k = b.upper[tf_index] / v[tf_index];
  out[tf_index] = b.upper[tf_index];
  for (int i = 0; i < static_cast<int>(names.size()) && i < v.size(); ++i) {
    if (names[i].find(".rate[") != std::string::npos) {
      out[i] = std::clamp(v[i] / k, b.lower[i], b.upper[i]);
    }
  }
  return out;
}

ClosedCycleSolveResult solve_closed_cycle(std::shared_ptr<const ClosedCycleOcp> ocp,
                                          const ControlParameterization& controls, int steps,
                                          const Vector& default_guess,
                                          const ClosedCycleSolveOptions& options) {
  const auto start = Clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  ClosedCycleSolveResult out;
  SolverResult& agg = out.solve;
  agg.solver_name = options.solver;
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    agg.status = SolverStatus::kInvalidOptions;
    agg.message = e.what();
    agg.solution = default_guess;
    out.guess = default_guess;
    return out;
  }
  if (!ocp) {
    agg.status = SolverStatus::kInvalidProblem;
    agg.message = "solve_closed_cycle: null OCP";
    return out;
  }

  try {
    ClosedCycleSolveOptions o = options;
    const double first_scale = o.penalty_scales.front();
    std::uint64_t seed_state = o.seed;
    internal::splitmix64(seed_state);  // the first draw seeds the random guess

    // Stage problems are built lazily per (smoothing, scale).
    Vector shift;  // augmented-Lagrangian shift of the closure targets (empty: none)
    auto make_problem = [&](double smoothing, double rho) {
      return std::make_unique<ShootingBoxProblem>(
          penalty_base(*ocp, smoothing, o.airspeed_margin_mps, shift), penalty_weights(o, rho),
          controls, steps, VariableScaling::kNone,
          ControlBoundPenalty{rho, o.control_bound_scale, o.control_bound_margin});
    };
    // Closure residuals b(v) (unshifted) on the model with the given smoothing.
    auto closure = [&](double smoothing, const Vector& v) {
      const SingleShooting base(penalty_base(*ocp, smoothing, 0.0), controls, steps);
      SingleShooting::Workspace ws = base.make_workspace();
      base.objective(v, ws);
      return Vector(ws.b);
    };
    auto max_ratio = [&](const Vector& b) {
      double r = 0.0;
      for (int i = 0; i < b.size(); ++i) r = std::max(r, std::abs(b[i]) / o.tolerances.of(i));
      return r;
    };

    // 0. Guess.
    std::unique_ptr<ShootingBoxProblem> problem = make_problem(o.smoothing_m, first_scale);
    if (o.guess == CycleGuessKind::kDefault) {
      out.guess = default_guess;
    } else if (o.guess == CycleGuessKind::kManoeuvre) {
      out.guess = draw_manoeuvre_guess(*ocp, controls, steps, o.seed);
    } else {
      out.guess = draw_cycle_guess(*ocp, controls, steps, o.seed);
    }

    if (o.stretch_guess_to_tf_max) out.guess = stretch_to_tf_max(problem->shooting(), out.guess);
    if (o.guess == CycleGuessKind::kRandom) {
      // A uniform draw carries no information about where to search: start the swarm over a
      // larger region (hybrid: T%, pso: the initial box).
      o.hybrid.init_region_fraction =
          std::max(o.hybrid.init_region_fraction, o.random_guess_region_fraction);
      o.pso.init_region_fraction =
          std::max(o.pso.init_region_fraction, o.random_guess_region_fraction);
      o.hybrid.initial_pso_iterations =
          std::max(o.hybrid.initial_pso_iterations, o.random_guess_initial_pso_iterations);
    }

    Vector current = out.guess;
    bool failed = false;
    auto run_stage = [&](const std::string& name, Solver& solver, const BoxProblem& p, double rho,
                         double smoothing) {
      const double t0 = elapsed();
      solver.set_common_options(
          internal::cycle_stage_options(out, name, o.callback, t0, o.max_wall_time_s));
      const SolverResult r = solver.solve(p, current);
      internal::append_cycle_stage(out, name, rho, smoothing, r, t0);
      if (!is_usable(r.status)) {
        failed = true;
        return;
      }
      current = r.solution;
      if (r.status == SolverStatus::kUserStopped) failed = true;  // the caller asked to stop
    };

    // 1..k: the chosen solver, then penalty continuation.
    for (std::size_t s = 0; s < o.penalty_scales.size() && !failed; ++s) {
      const double rho = o.penalty_scales[s];
      if (s > 0) problem = make_problem(o.smoothing_m, rho);
      auto solver =
          make_stage_solver(o, s == 0, o.continuation_iterations, internal::splitmix64(seed_state));
      if (s > 0 && o.continuation_iterations == 0) continue;
      run_stage("s" + std::to_string(s + 1), *solver, *problem, rho, o.smoothing_m);
      if (elapsed() >= o.max_wall_time_s) break;
    }
    // Augmented-Lagrangian (method of multipliers) updates at the last scale: s <- s + b(v),
    // then DS (pso: PSO) from the current point, until the closure ratio is below
    // multiplier_tolerance.
    for (int u = 0; u < o.multiplier_updates && !failed && elapsed() < o.max_wall_time_s; ++u) {
      const Vector b = closure(o.smoothing_m, current);
      if (!b.allFinite() || max_ratio(b) <= o.multiplier_tolerance) break;
      if (shift.size() == 0) shift = Vector::Zero(b.size());
      shift += b;
      const double rho = o.penalty_scales.back();
      problem = make_problem(o.smoothing_m, rho);
      auto solver =
          make_stage_solver(o, false, o.continuation_iterations, internal::splitmix64(seed_state));
      run_stage("al" + std::to_string(u + 1), *solver, *problem, rho, o.smoothing_m);
    }
    // Exact stage.
    if (!failed && o.smoothing_m > 0.0 && o.exact_polish_iterations > 0 &&
        elapsed() < o.max_wall_time_s) {
      const double rho = o.penalty_scales.back();
      if (shift.size() > 0) {  // one more multiplier update, on the exact model
        const Vector b = closure(0.0, current);
        if (b.allFinite()) shift += b;
      }
      problem = make_problem(0.0, rho);
      auto solver =
          make_stage_solver(o, false, o.exact_polish_iterations, internal::splitmix64(seed_state));
      run_stage("exact", *solver, *problem, rho, 0.0);
    }
    if (!failed) {
      // Restoration on the exact model.
      CycleAnalysis before = analyze_cycle(*ocp, controls, steps, current, o.tolerances);
      if (o.restore_feasibility && o.solver != "pso" && o.restoration_iterations > 0) {
        const auto exact = with_wind_smoothing(*ocp, 0.0);
        const SingleShooting shooting(exact, controls, steps);
        const Vector restored = restore_closure(shooting, current, o.restoration_iterations);
        const CycleAnalysis after = analyze_cycle(*ocp, controls, steps, restored, o.tolerances);
        const bool accept = after.max_closure_ratio < before.max_closure_ratio &&
                            (after.bounds_held || !before.bounds_held) &&
                            std::isfinite(after.altitude_gain_m);
        out.stages.push_back({"restore", 0.0, 0.0,
                              accept ? SolverStatus::kConverged : SolverStatus::kStalled,
                              -after.altitude_gain_m, 0, 0, 0.0});
        if (accept) {
          current = restored;
          before = after;
          agg.message += "; closure restored";
        }
      }
      out.cycle = before;
    } else {
      out.cycle = analyze_cycle(*ocp, controls, steps, current, o.tolerances);
    }
    agg.solution = current;
  } catch (const std::exception& e) {
    agg.status = SolverStatus::kEvaluationError;
    agg.message = e.what();
    if (agg.solution.size() == 0) agg.solution = out.guess;
  }
  // Rescue: an infeasible result (typically the short-cycle trap at tf = tf_lower of S2 from
  // random guesses) is re-solved once per attempt from its own stretch to tf_upper, as a default
  // guess (hybrid: T% region around it). The rescued result replaces it if it is feasible, or
  // closes better while the original is infeasible too.
  if (is_usable(agg.status) && agg.status != SolverStatus::kUserStopped && !out.cycle.feasible &&
      options.rescue_attempts > 0 && agg.solution.size() > 0 &&
      elapsed() < options.max_wall_time_s) {
    ClosedCycleSolveOptions r = options;
    r.rescue_attempts = options.rescue_attempts - 1;
    r.guess = CycleGuessKind::kDefault;
    r.stretch_guess_to_tf_max = true;
    std::uint64_t state = options.seed ^ 0x9e3779b97f4a7c15ULL;
    r.seed = internal::splitmix64(state);
    r.max_wall_time_s = std::max(1e-3, options.max_wall_time_s - elapsed());
    ClosedCycleSolveResult again = solve_closed_cycle(ocp, controls, steps, agg.solution, r);
    for (CycleSolveStage st : again.stages) {
      st.name = "rescue:" + st.name;
      out.stages.push_back(std::move(st));
    }
    const bool better =
        is_usable(again.solve.status) &&
        (again.cycle.feasible || again.cycle.max_closure_ratio < out.cycle.max_closure_ratio);
    for (IterationRecord rec : again.solve.history) {
      rec.iteration = static_cast<int>(agg.history.size());
      rec.cost_evals += agg.cost_evals;
      rec.grad_evals += agg.grad_evals;
      rec.elapsed_s += elapsed() - again.solve.wall_time_s;
      rec.phase = "rescue:" + rec.phase;
      agg.history.push_back(std::move(rec));
    }
    agg.cost_evals += again.solve.cost_evals;
    agg.grad_evals += again.solve.grad_evals;
    agg.iterations += again.solve.iterations;
    if (better) {
      agg.status = again.solve.status;
      agg.message = "rescued: " + again.solve.message;
      agg.objective = again.solve.objective;
      agg.solution = again.solve.solution;
      out.cycle = again.cycle;
    }
  }
  agg.wall_time_s = elapsed();
  return out;
}

}  // namespace updraft
