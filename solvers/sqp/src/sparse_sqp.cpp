#include "updraft/sqp/sparse_sqp.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "sparse_sqp_run.hpp"

namespace updraft::sqp {

namespace {

using internal::num;

void require(bool ok, const std::string& field, const std::string& rule, double value) {
  if (!ok) {
    throw std::invalid_argument("SparseSqpOptions." + field + " must be " + rule + ", got " +
                                num(value));
  }
}

}  // namespace

void SparseSqpOptions::validate() const {
  require(tolerance > 0.0, "tolerance", "> 0", tolerance);
  require(constraint_tolerance > 0.0, "constraint_tolerance", "> 0", constraint_tolerance);
  require(acceptable_tolerance >= tolerance, "acceptable_tolerance", ">= tolerance",
          acceptable_tolerance);
  require(acceptable_iterations >= 1, "acceptable_iterations", ">= 1", acceptable_iterations);
  require(max_iterations >= 0, "max_iterations", ">= 0", max_iterations);
  require(stall_iterations >= 1, "stall_iterations", ">= 1", stall_iterations);
  require(initial_barrier > 0.0 && std::isfinite(initial_barrier), "initial_barrier",
          "finite and > 0", initial_barrier);
  require(barrier_decrease > 0.0 && barrier_decrease < 1.0, "barrier_decrease", "in (0, 1)",
          barrier_decrease);
  require(bound_push > 0.0 && bound_push < 0.5, "bound_push", "in (0, 0.5)", bound_push);
  require(warm_start_barrier > 0.0 && std::isfinite(warm_start_barrier), "warm_start_barrier",
          "finite and > 0", warm_start_barrier);
  require(warm_start_bound_push > 0.0 && warm_start_bound_push < 0.5, "warm_start_bound_push",
          "in (0, 0.5)", warm_start_bound_push);
  require(warm_start_max_iterations >= 0, "warm_start_max_iterations", ">= 0",
          warm_start_max_iterations);
  require(max_restoration_iterations >= 0, "max_restoration_iterations", ">= 0",
          max_restoration_iterations);
  require(soft_restoration_reduction >= 0.0 && soft_restoration_reduction < 1.0,
          "soft_restoration_reduction", "in [0, 1)", soft_restoration_reduction);
  require(max_soft_restoration_steps >= 0, "max_soft_restoration_steps", ">= 0",
          max_soft_restoration_steps);
  require(watchdog_trigger >= 0, "watchdog_trigger", ">= 0", watchdog_trigger);
  require(watchdog_trial_iterations >= 1, "watchdog_trial_iterations", ">= 1",
          watchdog_trial_iterations);
  require(degenerate_hessian_iterations >= 0, "degenerate_hessian_iterations", ">= 0",
          degenerate_hessian_iterations);
  require(bound_relax >= 0.0 && bound_relax < 1e-2, "bound_relax", "in [0, 0.01)", bound_relax);
  require(armijo > 0.0 && armijo < 0.5, "armijo", "in (0, 0.5)", armijo);
  require(max_backtracks >= 1, "max_backtracks", ">= 1", max_backtracks);
}

std::string SparseSqpSolver::check_nlp_problem(const NlpProblem& problem) const {
  if (!problem.has_hessian()) {
    return "the sqp solver needs the exact Hessian of the Lagrangian (NlpProblem::has_hessian)";
  }
  return {};
}

SolverResult SparseSqpSolver::do_solve_nlp(const NlpProblem& problem, const Vector& guess,
                                           NlpSolveContext& context) const {
  (void)problem;  // evaluated through the context's counting view
  internal::SparseSqpRun run(options_, context, context.problem(), guess);
  return run.run();
}

}  // namespace updraft::sqp
