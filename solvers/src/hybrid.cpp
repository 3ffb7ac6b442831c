#include "updraft/solvers/hybrid.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "updraft/solvers/internal.hpp"

namespace updraft {

using internal::require;

void HybridOptions::validate() const {
  pso.validate();
  ds.validate();
  require(initial_pso_iterations >= 0, "HybridOptions.initial_pso_iterations", ">= 0",
          initial_pso_iterations);
  require(ds_steps >= 1, "HybridOptions.ds_steps", ">= 1", ds_steps);
  require(subsequent_pso_iterations >= 0, "HybridOptions.subsequent_pso_iterations", ">= 0",
          subsequent_pso_iterations);
  require(init_region_fraction > 0.0 && init_region_fraction <= 1.0,
          "HybridOptions.init_region_fraction", "in (0, 1]", init_region_fraction);
  require(max_cycles >= 1, "HybridOptions.max_cycles", ">= 1", max_cycles);
  require(ds_progress_tolerance >= 0.0, "HybridOptions.ds_progress_tolerance", ">= 0",
          ds_progress_tolerance);
  require(max_unproductive_restarts >= 1, "HybridOptions.max_unproductive_restarts", ">= 1",
          max_unproductive_restarts);
  require(min_region_fraction >= 0.0 && min_region_fraction <= 1.0,
          "HybridOptions.min_region_fraction", "in [0, 1]", min_region_fraction);
  require(min_region_ratio > 0.0 && min_region_ratio <= 1.0, "HybridOptions.min_region_ratio",
          "in (0, 1]", min_region_ratio);
  require(polish_max_iterations >= 0, "HybridOptions.polish_max_iterations", ">= 0",
          polish_max_iterations);
}

double hybrid_region_ratio(double current_cost, double first_ds_cost, double min_ratio) {
  double ratio;
  if (first_ds_cost > 0.0 && current_cost >= 0.0) {
    ratio = current_cost / first_ds_cost;
  } else if (first_ds_cost < 0.0 && current_cost < 0.0) {
    ratio = first_ds_cost / current_cost;
  } else {
    ratio = min_ratio;
  }
  if (!std::isfinite(ratio)) ratio = min_ratio;
  return std::clamp(ratio, min_ratio, 1.0);
}

HybridSolver::HybridSolver(HybridOptions options)
    : options_(std::move(options)), pso_(options_.pso), ds_(options_.ds) {}

std::string HybridSolver::check_problem(const BoxProblem& problem) const {
  std::string reason = pso_.check_problem(problem);
  if (reason.empty()) reason = ds_.check_problem(problem);
  return reason;
}

SolverResult HybridSolver::do_solve(const BoxProblem& problem, const Vector& guess,
                                    SolveContext& context) const {
  const HybridOptions& o = options_;
  std::uint64_t seed_state = o.pso.seed;
  auto next_seed = [&] { return internal::splitmix64(seed_state); };

  Vector best = guess;
  double best_value = context.initial_objective();
  int iterations = 0;
  int pso_blocks = 0, ds_blocks = 0;
  auto consider = [&](const Vector& v, double value) {
    if (value < best_value) {
      best = v;
      best_value = value;
    }
  };
  auto make_result = [&](SolverStatus status, std::string message) {
    SolverResult r;
    r.status = status;
    std::ostringstream os;
    os << message << "; " << pso_blocks << " PSO and " << ds_blocks << " DS blocks";
    r.message = os.str();
    r.solution = best;
    r.objective = best_value;
    r.iterations = iterations;
    return r;
  };
  auto stopped = [&] { return make_result(context.stop_status(), context.stop_message()); };

  // Step 1: PSO around the initial guess.
  double region = o.init_region_fraction;
  PsoSearchResult swarm = pso_.search(problem, guess, best_value, region, o.initial_pso_iterations,
                                      next_seed(), "hybrid/pso", context);
  ++pso_blocks;
  iterations += swarm.iterations;
  consider(swarm.best, swarm.best_value);
  if (context.stopped()) return stopped();

  Vector current = swarm.best;
  double current_value = swarm.best_value;
  const double first_ds_value = current_value;  // J_PG0
  int unproductive = 0;
  for (int cycle = 1; cycle <= o.max_cycles; ++cycle) {
    // Step 2: a block of DS iterations.
    const double block_start = current_value;
    DsDescentResult local = ds_.descend(problem, current, o.ds_steps, "hybrid/ds", context);
    ++ds_blocks;
    iterations += local.iterations;
    if (local.status != SolverStatus::kEvaluationError) {
      current = local.solution;
      current_value = local.objective;
      consider(current, current_value);
    }
    if (context.stopped()) return stopped();

    // Decision 1: keep descending while DS makes progress.
    const double decrease = block_start - current_value;
    const bool progress =
        local.status == SolverStatus::kBudgetExhausted &&
        decrease > o.ds_progress_tolerance * std::max(std::abs(block_start), 1e-300);
    if (progress || cycle == o.max_cycles) continue;

    // Eq 91, sign-aware, then re-seed PSO around the DS result.
    region = std::min(
        1.0, region * hybrid_region_ratio(current_value, first_ds_value, o.min_region_ratio));
    if (region < o.min_region_fraction) break;
    swarm = pso_.search(problem, current, current_value, region, o.subsequent_pso_iterations,
                        next_seed(), "hybrid/pso", context);
    ++pso_blocks;
    iterations += swarm.iterations;
    consider(swarm.best, swarm.best_value);
    if (context.stopped()) return stopped();
    if (swarm.best_value < current_value) {
      current = swarm.best;
      current_value = swarm.best_value;
      unproductive = 0;
    } else if (++unproductive >= o.max_unproductive_restarts) {
      break;
    }
  }

  // Final polish to convergence from the best point.
  DsDescentResult polish =
      ds_.descend(problem, best, o.polish_max_iterations, "hybrid/polish", context);
  ++ds_blocks;
  iterations += polish.iterations;
  if (context.stopped()) {
    consider(polish.solution, polish.objective);
    return stopped();
  }
  if (polish.status == SolverStatus::kEvaluationError) {
    return make_result(SolverStatus::kStalled, "final polish failed: " + polish.message);
  }
  consider(polish.solution, polish.objective);
  return make_result(polish.status, "polish: " + polish.message);
}

}  // namespace updraft
