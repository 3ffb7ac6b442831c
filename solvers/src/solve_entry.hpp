#pragma once
// The common parts of Solver::solve and NlpSolver::solve (private to updraft_solvers).

#include <chrono>
#include <exception>
#include <functional>
#include <optional>
#include <string>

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

// run(), or, if it throws, `failed` with kEvaluationError and the message "evaluation failed: "
// followed by what it threw.
inline SolverResult result_or_evaluation_error(const std::function<SolverResult()>& run,
                                               SolverResult failed) {
  std::string failure;
  try {
    return run();
  } catch (const std::exception& e) {
    failure = e.what();
  } catch (...) {
    failure = "unknown exception";
  }
  failed.status = SolverStatus::kEvaluationError;
  failed.message = "evaluation failed: " + failure;
  return failed;
}

// Appends `note` to `message`, separated by "; " unless `message` is empty.
inline void append_note(std::string& message, const std::string& note) {
  message = message.empty() ? note : message + "; " + note;
}

}  // namespace updraft::internal
