#pragma once
// The common start of Solver::solve and NlpSolver::solve (private to updraft_solvers).

#include <chrono>
#include <functional>
#include <optional>
#include <string>

#include "updraft/solvers/nlp.hpp"
#include "updraft/solvers/solver.hpp"

namespace updraft::internal {

using SolveClock = std::chrono::steady_clock;

// `r` named `name`, with the wall time since `start`.
inline SolverResult finished_result(SolverResult r, const std::string& name,
                                    SolveClock::time_point start) {
  r.solver_name = name;
  r.wall_time_s = std::chrono::duration<double>(SolveClock::now() - start).count();
  return r;
}

// The finished result at `guess` for invalid options (`options_error` non-empty:
// kInvalidOptions) or, the options being valid, an invalid problem (`problem_error()` non-empty:
// kInvalidProblem); std::nullopt if both are fine.
inline std::optional<SolverResult> refused_result(const std::string& name,
                                                  const std::string& options_error,
                                                  const std::function<std::string()>& problem_error,
                                                  const Vector& guess, SolveClock::time_point start) {
  SolverResult r;
  r.solution = guess;
  if (!options_error.empty()) {
    r.status = SolverStatus::kInvalidOptions;
    r.message = options_error;
    return finished_result(std::move(r), name, start);
  }
  if (std::string why = problem_error(); !why.empty()) {
    r.status = SolverStatus::kInvalidProblem;
    r.message = std::move(why);
    return finished_result(std::move(r), name, start);
  }
  return std::nullopt;
}

// The objective and the constraint violation at result.solution, evaluated on `problem`, then the
// one feasibility verdict (NlpSolver::solve, step 5): a usable status whose point has a non-finite
// objective or a scaled violation above `feasibility_tolerance` becomes kInfeasible. An evaluation
// error makes a usable status kEvaluationError. `point` names the point in that error ("the
// solution"), `verdict` opens the infeasibility message ("not feasible").
void evaluate_and_judge(const NlpProblem& problem, double feasibility_tolerance, const char* point,
                        const char* verdict, SolverResult& result);

}  // namespace updraft::internal
