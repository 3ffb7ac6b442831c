#include "updraft/solvers/closed_cycle_nlp.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "cycle_internal.hpp"
#include "internal.hpp"
#include "updraft/core/multiple_shooting.hpp"
#include "updraft/core/penalty.hpp"
#include "updraft/solvers/nlp_adapters.hpp"

namespace updraft {

using internal::require;

CycleTranscription parse_cycle_transcription(const std::string& name) {
  if (name == "multiple-shooting") return CycleTranscription::kMultipleShooting;
  if (name == "single-shooting") return CycleTranscription::kSingleShooting;
  throw std::invalid_argument("unknown transcription '" + name +
                              "' (expected multiple-shooting, single-shooting)");
}

std::string to_string(CycleTranscription transcription) {
  return transcription == CycleTranscription::kSingleShooting ? "single-shooting"
                                                              : "multiple-shooting";
}

void ClosedCycleNlpOptions::validate() const {
  require(transcription == CycleTranscription::kMultipleShooting ||
              transcription == CycleTranscription::kSingleShooting,
          "ClosedCycleNlpOptions.transcription", "multiple- or single-shooting",
          static_cast<int>(transcription));
  require(guess == CycleGuessKind::kDefault || guess == CycleGuessKind::kRandom,
          "ClosedCycleNlpOptions.guess", "default or random", static_cast<int>(guess));
  require(std::isfinite(smoothing_m) && smoothing_m >= 0.0, "ClosedCycleNlpOptions.smoothing_m",
          "finite and >= 0", smoothing_m);
  require(std::isfinite(airspeed_weight) && airspeed_weight >= 0.0,
          "ClosedCycleNlpOptions.airspeed_weight", "finite and >= 0", airspeed_weight);
  require(std::isfinite(airspeed_margin_mps) && airspeed_margin_mps >= 0.0,
          "ClosedCycleNlpOptions.airspeed_margin_mps", "finite and >= 0", airspeed_margin_mps);
  require(std::isfinite(node_airspeed_margin_mps) && node_airspeed_margin_mps >= 0.0 &&
              node_airspeed_margin_mps <= 0.1,
          "ClosedCycleNlpOptions.node_airspeed_margin_mps", "in [0, 0.1]",
          node_airspeed_margin_mps);
  require(std::isfinite(penalty_scale) && penalty_scale > 0.0,
          "ClosedCycleNlpOptions.penalty_scale", "finite and > 0", penalty_scale);
  require(!std::isnan(max_wall_time_s) && max_wall_time_s > 0.0,
          "ClosedCycleNlpOptions.max_wall_time_s", "> 0", max_wall_time_s);
  tolerances.validate();
}

namespace {

using Clock = std::chrono::steady_clock;

// One NLP stage on the model smoothed over `smoothing_m`, from the shooting vector `start`.
// Returns the backend result with its solution mapped back to a shooting vector.
SolverResult solve_stage(const ClosedCycleOcp& ocp, const ControlParameterization& controls,
                         int steps, double smoothing_m, const Vector& start, NlpSolver& solver,
                         const ClosedCycleNlpOptions& o) {
  const auto model_ocp = with_wind_smoothing(ocp, smoothing_m);
  const SingleShooting shooting(model_ocp, controls, steps);
  if (o.transcription == CycleTranscription::kMultipleShooting) {
    // The V box on every node, tightened by the node margin.
    OcpInfo node_info = model_ocp->info();
    node_info.state_bounds.lower(kV) += o.node_airspeed_margin_mps;
    node_info.state_bounds.upper(kV) -= o.node_airspeed_margin_mps;
    auto node_ocp = std::make_shared<ClosedCycleOcp>(model_ocp->model(), node_info);
    const MultipleShooting ms(node_ocp, controls, steps);
    const MultipleShootingNlp nlp(ms);
    SolverResult r = solver.solve(nlp, ms.from_single_shooting(shooting, start));
    if (r.solution.size() == ms.num_variables()) {
      r.solution = ms.to_single_shooting(shooting, r.solution);
    }
    return r;
  }
  // Single shooting: the V box as an integrated penalty (tightened by the margin).
  OcpInfo info = model_ocp->info();
  info.state_bounds.lower(kV) += o.airspeed_margin_mps;
  info.state_bounds.upper(kV) -= o.airspeed_margin_mps;
  auto tightened = std::make_shared<ClosedCycleOcp>(model_ocp->model(), info);
  const int nb = info.boundary_bounds.size();
  PenaltyWeights weights;
  weights.boundary = Vector::Zero(nb);
  weights.state = Vector::Zero(tightened->dimensions().nx);
  weights.state[kV] = o.airspeed_weight;
  weights.path = Vector::Zero(0);
  auto constrained =
      std::make_shared<PenaltyOcp>(tightened, weights, PenaltyBoundary::kKeepConstraints);
  const SingleShooting constrained_ss(constrained, controls, steps);
  const SingleShootingNlp constrained_nlp(constrained_ss);
  if (solver.check_nlp_problem(constrained_nlp).empty()) {
    return solver.solve(constrained_nlp, start);
  }
  // The backend takes no constraints: the fully penalized form of solve_closed_cycle.
  for (int i = 0; i < nb; ++i) {
    const double tol = o.tolerances.of(i);
    weights.boundary[i] = o.penalty_scale / (tol * tol);
  }
  weights.state[kV] = o.penalty_scale * o.airspeed_weight;
  auto penalized = std::make_shared<PenaltyOcp>(tightened, weights);
  const SingleShooting penalized_ss(penalized, controls, steps);
  const SingleShootingNlp penalized_nlp(penalized_ss);
  return solver.solve(penalized_nlp, start);
}

// Is analysis b a better outcome than a? Feasible first, then altitude gain; among infeasible
// points, the smaller closure ratio.
bool better_cycle(const CycleAnalysis& b, const CycleAnalysis& a) {
  if (!std::isfinite(b.altitude_gain_m)) return false;
  if (b.feasible != a.feasible) return b.feasible;
  if (b.feasible) return b.altitude_gain_m > a.altitude_gain_m;
  return b.max_closure_ratio < a.max_closure_ratio;
}

}  // namespace

ClosedCycleSolveResult solve_closed_cycle_nlp(std::shared_ptr<const ClosedCycleOcp> ocp,
                                              const ControlParameterization& controls, int steps,
                                              const Vector& default_guess, NlpSolver& solver,
                                              const ClosedCycleNlpOptions& options) {
  const auto start = Clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  ClosedCycleSolveResult out;
  SolverResult& agg = out.solve;
  agg.solver_name = solver.name();
  out.guess = default_guess;
  agg.solution = default_guess;
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    agg.status = SolverStatus::kInvalidOptions;
    agg.message = e.what();
    return out;
  }
  if (!ocp) {
    agg.status = SolverStatus::kInvalidProblem;
    agg.message = "solve_closed_cycle_nlp: null OCP";
    return out;
  }
  try {
    if (options.guess == CycleGuessKind::kRandom) {
      out.guess = draw_cycle_guess(*ocp, controls, steps, options.seed);
      agg.solution = out.guess;
    }
    struct Stage {
      const char* name;
      double smoothing_m;
    };
    std::vector<Stage> stages = {{"smooth", options.smoothing_m}};
    if (options.smoothing_m == 0.0) {
      stages.front().name = "exact";
    } else if (options.exact_resolve) {
      stages.push_back({"exact", 0.0});
    }
    Vector current = out.guess;
    bool have_cycle = false;
    for (const Stage& stage : stages) {
      if (have_cycle && elapsed() >= options.max_wall_time_s) break;
      const double t0 = elapsed();
      solver.set_common_options(internal::cycle_stage_options(out, stage.name, options.callback, t0,
                                                              options.max_wall_time_s));
      const SolverResult r =
          solve_stage(*ocp, controls, steps, stage.smoothing_m, current, solver, options);
      const SolverStatus previous_status = agg.status;
      const std::string previous_message = agg.message;
      const double previous_objective = agg.objective;
      internal::append_cycle_stage(out, stage.name, 0.0, stage.smoothing_m, r, t0);
      if (r.solution.size() != current.size() || !r.solution.allFinite()) {
        if (have_cycle) {  // keep the previous stage's point and status
          agg.status = previous_status;
          agg.message = previous_message + "; " + stage.name + " failed: " + r.message;
          agg.objective = previous_objective;
        }
        break;
      }
      const CycleAnalysis cycle =
          analyze_cycle(*ocp, controls, steps, r.solution, options.tolerances);
      if (r.status == SolverStatus::kInfeasible && cycle.feasible) {
        // The backend stopped short of its own (much tighter) constraint tolerance, but the cycle
        // closes within MODELS.md section 4: usable, reported as stalled.
        agg.status = SolverStatus::kStalled;
        agg.message = std::string(stage.name) + ": " + r.message +
                      "; the cycle meets the MODELS.md section 4 tolerances";
      }
      if (!have_cycle || better_cycle(cycle, out.cycle)) {
        out.cycle = cycle;
        current = r.solution;
        agg.objective = r.objective;
        have_cycle = true;
      } else {
        agg.status = previous_status;
        agg.objective = previous_objective;
        agg.message = previous_message + "; " + stage.name + " kept the " + stages.front().name +
                      " point (" + r.message + ")";
      }
      if (r.status == SolverStatus::kUserStopped) break;
    }
    agg.solution = current;
    if (!have_cycle) {
      out.cycle = analyze_cycle(*ocp, controls, steps, current, options.tolerances);
    }
  } catch (const std::exception& e) {
    agg.status = SolverStatus::kEvaluationError;
    agg.message = e.what();
  }
  agg.wall_time_s = elapsed();
  return out;
}

}  // namespace updraft
