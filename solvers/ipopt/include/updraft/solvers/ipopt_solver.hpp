#pragma once
// Ipopt (interior-point filter line search, Waechter & Biegler 2006) as an NlpSolver.
// Target updraft::ipopt; this header includes no Ipopt header.
//
// Status mapping (Ipopt ApplicationReturnStatus -> SolverStatus; the raw code and its name are in
// SolverResult::backend_status / backend_status_name):
//   Solve_Succeeded, Solved_To_Acceptable_Level, Feasible_Point_Found -> kConverged
//   Maximum_Iterations_Exceeded -> kBudgetExhausted; Maximum_CpuTime_Exceeded -> kTimeLimitReached
//   Search_Direction_Becomes_Too_Small -> kStalled; Restoration_Failed,
//   Error_In_Step_Computation -> kLineSearchFailed                      (usable if feasible)
//   User_Requested_Stop -> kUserStopped / kTimeLimitReached (the callback or the wall-time budget)
//   Infeasible_Problem_Detected -> kInfeasible; Diverging_Iterates, Insufficient_Memory,
//   Internal_Error -> kBackendError; Invalid_Number_Detected and exceptions thrown by the problem
//   -> kEvaluationError; Not_Enough_Degrees_Of_Freedom, Invalid_Problem_Definition ->
//   kInvalidProblem; Invalid_Option -> kInvalidOptions.
// As for every NlpSolver, a usable status is downgraded to kInfeasible when the point fails the
// one feasibility verdict (CommonOptions::feasibility_tolerance, scaled; see nlp.hpp), and Ipopt
// never sees a fixed variable (NlpSolver eliminates them, so bound_relax_factor cannot move one).
//
// THREAD SAFETY: Ipopt with MUMPS is not thread-safe. All IpoptSolver solves in a process are
// serialized by one process-wide mutex (concurrent calls wait); run parallel Ipopt work in
// separate processes.

#include <map>
#include <string>

#include "updraft/solvers/nlp.hpp"

namespace updraft {

// kAuto: exact if the problem has a Hessian, else limited-memory (L-BFGS).
enum class IpoptHessian { kAuto, kExact, kLimitedMemory };

struct IpoptOptions {
  double tolerance = 1e-8;             // Ipopt "tol" (scaled NLP error), > 0
  double constraint_tolerance = 1e-6;  // "constr_viol_tol" and "acceptable_constr_viol_tol"
                                       // (absolute, unscaled), > 0: Ipopt's own stopping test;
                                       // the verdict is CommonOptions::feasibility_tolerance
  int max_iterations = 3000;           // "max_iter", >= 0
  IpoptHessian hessian = IpoptHessian::kAuto;  // kExact needs NlpProblem::has_hessian()
  std::string linear_solver = "mumps";  // "linear_solver": mumps (Debian); ma27/ma57/... if built
  int print_level = 0;                  // "print_level", 0..12; 0 also sets "sb yes" (no banner)
  // Fixed variables (lower == upper) never reach Ipopt: NlpSolver::solve eliminates them (see
  // nlp.hpp), so "fixed_variable_treatment" has nothing to act on. (It was forced to
  // "relax_bounds" before: Ipopt 3.11's make_parameter had returned Solve_Succeeded at a point of
  // the S1 cycle whose first defect was 1e-4, but relax_bounds let Ipopt move a fixed h(0) =
  // 1000 m by its bound_relax_factor, 1e-5 m, into the first defect.)
  // Pass-through options by Ipopt name, applied last (they override the fields above). Names must
  // be non-empty; Ipopt rejects unknown names or bad values at solve time -> kInvalidOptions
  // naming the option.
  std::map<std::string, std::string> string_options;
  std::map<std::string, double> numeric_options;
  std::map<std::string, int> integer_options;

  // Throws std::invalid_argument, e.g. "IpoptOptions.tolerance must be > 0, got -1".
  void validate() const;
};

IpoptHessian parse_ipopt_hessian(const std::string& name);  // "auto" | "exact" | "limited-memory"

// Sets one Ipopt option by Ipopt's own name from its text (what `--option ipopt.NAME=VALUE`
// does). The value is checked against the option Ipopt registers under that name: its type
// (number, integer or string), its range and, for strings, its valid settings. tol, max_iter,
// constr_viol_tol, linear_solver, print_level and hessian_approximation ("exact" or
// "limited-memory") set the fields above; every other registered option goes to string_options,
// numeric_options or integer_options by its registered type. Throws std::invalid_argument naming
// the backend, the option and the value: "unknown ipopt option 'foo'", "ipopt option max_iter:
// bad value 'x' (expected an integer >= 0)", "ipopt option linear_solver: bad value 'y'
// (expected one of ma27, ma57, ..., mumps, ...)". (A linear solver that Ipopt registers but this
// build lacks, e.g. ma27 on Debian, is refused at solve time: kInvalidOptions.)
void set_ipopt_option(IpoptOptions& options, const std::string& name, const std::string& value);

class IpoptSolver : public NlpSolver {
 public:
  explicit IpoptSolver(IpoptOptions options = {}) : options_(std::move(options)) {}

  std::string name() const override { return "ipopt"; }
  const IpoptOptions& options() const { return options_; }
  IpoptOptions& mutable_options() { return options_; }

  void validate_options() const override { options_.validate(); }
  std::string check_nlp_problem(const NlpProblem& problem) const override;

 protected:
  SolverResult do_solve_nlp(const NlpProblem& problem, const Vector& guess,
                            NlpSolveContext& context) const override;

 private:
  IpoptOptions options_;
};

// Name of an Ipopt ApplicationReturnStatus code, e.g. 0 -> "Solve_Succeeded".
const char* ipopt_status_name(int code);

}  // namespace updraft
