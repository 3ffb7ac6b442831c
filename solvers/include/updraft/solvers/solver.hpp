#pragma once
// The solver interface shared by every box-constrained NLP solver in updraft (PSO, DS, hybrid, and
// the backends that plug in later: Ipopt, NLopt, SQP).
//
// Usage:
//   updraft::PsoSolver solver(options);
//   updraft::SolverResult result = solver.solve(problem, initial_guess);
//   if (updraft::is_usable(result.status)) use(result.solution);
//
// Solvers never print to stdout. With CommonOptions::verbosity > 0 they send log lines to
// CommonOptions::log_sink (stderr when the sink is empty).

#include <atomic>
#include <chrono>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "updraft/solvers/problem.hpp"

namespace updraft {

// Outcome of a solve. "Usable" statuses return a feasible solution (inside the bounds) that is the
// best point the solver found; the others return the (projected) initial guess and should not be
// used as an optimum.
enum class SolverStatus {
  // Usable.
  kConverged,         // convergence criterion met (projected gradient, objective change, collapse)
  kBudgetExhausted,   // iteration budget used up; solution is the best so far
  kTimeLimitReached,  // CommonOptions::max_wall_time_s exceeded; best so far
  kStalled,           // no further progress possible (e.g. no improvement for many iterations)
  kLineSearchFailed,  // no step satisfied the sufficient-decrease rule; best found so far
  kUserStopped,       // the progress callback returned false; best so far
  // Not usable.
  kInvalidOptions,   // an options field is out of range; message names field and value
  kInvalidProblem,   // bad sizes, lower > upper, NaN bounds, non-finite guess or initial value,
                     // missing gradient for a gradient-based solver, ...
  kEvaluationError,  // the problem threw during evaluation; message holds what()
  kInfeasible,       // constrained solvers (NlpSolver): the backend stopped at a point whose
                     // constraint violation exceeds the solver's feasibility tolerance (local
                     // infeasibility, or a budget or stall while still infeasible)
  kBackendError,     // constrained solvers: the backend failed internally (linear-solver failure,
                     // diverging iterates, out of memory); backend_status says which
};

// True for the statuses whose SolverResult::solution is meaningful.
bool is_usable(SolverStatus status);
// Stable upper-case name, e.g. "CONVERGED", "INVALID_PROBLEM".
const char* to_string(SolverStatus status);

// One progress record; solvers emit one per iteration (record 0 describes the starting point).
// When a solver spent evaluations after its last record (a failed line search), solve() appends
// one more at the returned point, so the last record's counts are always the result's.
struct IterationRecord {
  int iteration = 0;       // running record index over the whole solve (all phases)
  double objective = 0.0;  // best objective known to the solver at this point
  double projected_gradient_norm = std::numeric_limits<double>::quiet_NaN();  // NaN when n/a
  long cost_evals = 0;     // value() calls so far (including the initial-guess check)
  long grad_evals = 0;     // value_and_gradient() calls so far
  double elapsed_s = 0.0;  // wall time since solve() started (s)
  std::string phase;       // "pso", "ds", "hybrid/pso", "hybrid/ds", "hybrid/polish", ...
  // Constrained solvers: max violation of the constraint bounds at the iterate (the primal
  // infeasibility); NaN otherwise (and for NLopt, which reports objective evaluations only).
  double constraint_violation = std::numeric_limits<double>::quiet_NaN();
  // Constrained solvers that expose their iterations (Ipopt, the sparse SQP), NaN otherwise:
  // the dual infeasibility (Ipopt's inf_du; the sparse SQP's max-norm of the gradient of the
  // Lagrangian, unscaled), the step taken to reach this iterate (Ipopt's alpha_pr, the SQP's
  // primal step fraction; 0 at the first record) and the Hessian regularization used for it
  // (Ipopt's regularization_size, printed as lg(rg) in its own log, 0 when none; the SQP's dw).
  double dual_infeasibility = std::numeric_limits<double>::quiet_NaN();
  double step_size = std::numeric_limits<double>::quiet_NaN();
  double regularization = std::numeric_limits<double>::quiet_NaN();
};

// One line for a record, the same for every backend (NaN fields print as "-"):
//   "[ipopt] iter    12  f = 1.23456789e+00  inf_pr = 1.2e-09  inf_du = 3.4e-07  step = 1.0e+00
//    reg = 0.0e+00"
// What `--verbose` prints per iteration and CommonOptions::verbosity >= 2 logs.
std::string format_iteration(const IterationRecord& record);

// The most records a stored history (result.json's "iterations") keeps.
inline constexpr int kMaxHistoryRecords = 2000;
// `history` with at most max_records (>= 2) records: all of them when there are that few, else
// the first and every k-th after it, k = ceil((size - 1) / (max_records - 1)), and always the last.
std::vector<IterationRecord> thin_history(const std::vector<IterationRecord>& history,
                                          int max_records = kMaxHistoryRecords);

// Called after every record; return false to stop early (status kUserStopped). Runs on the
// solving thread.
using ProgressCallback = std::function<bool(const IterationRecord&)>;
// Receives one log line (without trailing newline) when verbosity > 0.
using LogSink = std::function<void(const std::string&)>;

// Options shared by all solvers.
struct CommonOptions {
  // 0: silent; 1: one summary line per solve and phase changes; 2: one line per iteration.
  int verbosity = 0;
  // Wall-clock budget (s); checked once per iteration, so it can be exceeded by one iteration.
  double max_wall_time_s = std::numeric_limits<double>::infinity();
  // Optional progress callback.
  ProgressCallback callback;
  // Optional log sink; empty means stderr.
  LogSink log_sink;
  // A hint for constrained solvers: the guess is a converged solution of a nearby problem (the
  // same cycle on a slightly different wind model, say). The sparse SQP then starts its barrier
  // small and keeps the guess close to its active bounds (SparseSqpOptions::warm_start_*).
  // Ipopt, NLopt and the box solvers ignore it: Ipopt's own warm start needs the multipliers.
  bool warm_start = false;
  // With warm_start: the iteration budget of a backend that caps its warm starts (the sparse
  // SQP: SparseSqpOptions::warm_start_max_iterations otherwise), >= -1; -1: the backend's own.
  int warm_start_max_iterations = -1;
  // A cap on this solve's iterations below the backend's own limit, >= -1; -1: none. The sparse
  // SQP's and Ipopt's iterations (restoration included), NLopt's evaluations. The screened
  // composition caps its screening solves so (ClosedCycleNlpOptions::screening_max_iterations).
  int max_iterations = -1;
  // A hint for constrained solvers: this solve only ranks a start among others (a screened
  // start), so a start that needs rescuing is not worth its cost. The sparse SQP then ends with
  // LINE_SEARCH_FAILED where it would enter its restoration phase. Others ignore it.
  bool screening = false;
  // The feasibility verdict of every constrained solver (NlpSolver, all backends alike; box
  // solvers have no constraints and ignore it), dimensionless, finite and > 0. At the returned
  // point (inside the variable bounds) a usable result needs, on every constraint row i,
  //     dist(g_i, [cl_i, cu_i]) <= feasibility_tolerance * max(1, |b_i|),
  // b_i the bound that g_i violates (cl_i below, cu_i above): absolute for bounds of magnitude up
  // to 1, relative to the bound beyond (a row g_i = 1000 cannot be met closer than its own
  // rounding and the backends' relative bound relaxations allow). Otherwise the status becomes
  // kInfeasible. The default 1e-6 is Ipopt's and the sparse SQP's constraint_tolerance: a backend's
  // own stopping tolerance (IpoptOptions::constraint_tolerance, NloptOptions::constraint_tolerance,
  // ...) only steers that backend, and should be at most this for its results to pass.
  double feasibility_tolerance = 1e-6;

  // Throws std::invalid_argument naming the field and value.
  void validate() const;
};

struct SolverResult {
  SolverStatus status = SolverStatus::kInvalidProblem;
  std::string message;  // human-readable reason for the status, plus notes
  Vector solution;      // best point found (inside the bounds); the projected guess if unusable
  double objective = std::numeric_limits<double>::quiet_NaN();  // J(solution)
  int iterations = 0;   // solver iterations (PSO moves, DS steps; summed over hybrid phases)
  long cost_evals = 0;  // value() calls
  long grad_evals = 0;  // value_and_gradient() calls
  double wall_time_s = 0.0;
  std::vector<IterationRecord> history;
  std::string solver_name;
  // Constrained solvers (NlpSolver) only; box solvers leave the defaults.
  int backend_status = 0;            // raw return code of the backend (Ipopt, NLopt)
  std::string backend_status_name;   // its name, e.g. "Solve_Succeeded", "NLOPT_XTOL_REACHED"
  double constraint_violation = std::numeric_limits<double>::quiet_NaN();  // at `solution`:
                                     // max over rows of the distance of g_i to [cl_i, cu_i]
  Vector constraint_multipliers;     // lambda of g if reported (Ipopt, sparse SQP): f + lambda'g

  // One line: "pso: CONVERGED (swarm collapsed), objective = ..., iterations = ..., ...".
  std::string brief_report() const;
};

class Solver;

// Per-solve services handed to Solver::do_solve: the evaluation-counting view of the problem,
// timing, history and the callback. Only Solver::solve creates one; composite solvers pass theirs
// on to their components (see HybridSolver).
class SolveContext {
 public:
  SolveContext(const SolveContext&) = delete;
  SolveContext& operator=(const SolveContext&) = delete;
  ~SolveContext();

  // The problem as seen through the counting wrapper; solvers must evaluate through it.
  const BoxProblem& problem() const;
  // J at the (projected) initial guess, already evaluated by solve().
  double initial_objective() const { return initial_objective_; }
  const CommonOptions& options() const { return options_; }

  // Appends a history record (iteration number, evaluation counts and time are filled in) and
  // calls the callback. Returns false when the solver must stop now: the callback returned false
  // or the wall-time budget is exhausted; stop_status() then tells which.
  bool report(double objective, double projected_gradient_norm, const std::string& phase);
  // True once report() has returned false.
  bool stopped() const { return stopped_; }
  // kUserStopped or kTimeLimitReached; meaningful only when stopped().
  SolverStatus stop_status() const { return stop_status_; }
  // Message matching stop_status().
  std::string stop_message() const;

  double elapsed_s() const;
  long cost_evals() const;
  long grad_evals() const;
  // Sends a line to the log sink if verbosity >= level.
  void log(int level, const std::string& line) const;

 private:
  friend class Solver;
  class CountingProblem;
  SolveContext(const BoxProblem& problem, const CommonOptions& options);

  std::unique_ptr<CountingProblem> counting_;
  const CommonOptions& options_;
  std::chrono::steady_clock::time_point start_;
  double initial_objective_ = 0.0;
  std::vector<IterationRecord> history_;
  bool stopped_ = false;
  SolverStatus stop_status_ = SolverStatus::kUserStopped;
};

// Base class of all solvers. Options live in the derived classes and are fixed at construction
// (or changed through the derived class between solves); a Solver is const during solve() and
// may be used from several threads for different problems.
class Solver {
 public:
  virtual ~Solver() = default;

  // Validates and solves. Never throws for problem, option or evaluation errors: they become
  // statuses. Steps:
  //  1. options (CommonOptions and the solver's own) -> kInvalidOptions;
  //  2. problem: n >= 1, bounds of size n, lower <= upper, no NaN bounds, guess of size n and
  //     finite -> kInvalidProblem; a guess outside the bounds is projected onto them (noted in
  //     the message);
  //  3. J(guess) must be finite -> kInvalidProblem (this evaluation is counted);
  //  4. do_solve() with counted evaluations; exceptions -> kEvaluationError.
  SolverResult solve(const BoxProblem& problem, const Vector& initial_guess) const;

  virtual std::string name() const = 0;

  const CommonOptions& common_options() const { return common_; }
  CommonOptions& mutable_common_options() { return common_; }
  void set_common_options(CommonOptions options) { common_ = std::move(options); }

  // Throws std::invalid_argument naming the field and value of the first invalid option of the
  // solver's own options (solve() also validates CommonOptions).
  virtual void validate_options() const {}
  // Solver-specific problem requirements (e.g. finite bounds, a gradient), checked by solve()
  // after the generic checks. Returns an empty string if acceptable, else the reason.
  virtual std::string check_problem(const BoxProblem& problem) const { return {}; }

 protected:
  // "" if CommonOptions and the solver's own options (validate_options) are valid, else the
  // reason (the validators' message).
  std::string options_error() const;

  // Runs the algorithm. `problem` is the counting view (same as context.problem()); `guess` is
  // inside the bounds and J(guess) = context.initial_objective() is finite. Must fill status,
  // message, solution, objective and iterations; the base fills the counts, time, history, name.
  virtual SolverResult do_solve(const BoxProblem& problem, const Vector& guess,
                                SolveContext& context) const = 0;

 private:
  CommonOptions common_;
};

}  // namespace updraft
