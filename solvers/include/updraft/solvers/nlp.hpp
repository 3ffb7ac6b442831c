#pragma once
// Constrained nonlinear programs and the solver base for them (Ipopt, NLopt backends).
//
//   minimize    f(x)                       x in R^n
//   subject to  cl <= g(x) <= cu           g: R^n -> R^m  (cl_i == cu_i: an equality)
//               xl <= x <= xu              (-inf / +inf mark a free side)
//
// with the exact gradient of f, the sparse Jacobian of g (fixed triplet structure, no duplicate
// (row, col) pairs) and, optionally, the Hessian of the Lagrangian
//     sigma * Hess f(x) + sum_i lambda_i Hess g_i(x)
// as lower-triangle triplets (row >= col) with a fixed structure; entries sharing a (row, col)
// pair are summed (as Ipopt and Eigen's setFromTriplets do).
//
// Adapters from the OCP transcriptions live in updraft/solvers/nlp_adapters.hpp.
//
// Usage:
//   updraft::MultipleShootingNlp nlp(ms);
//   auto solver = updraft::backends::make_nlp_solver("ipopt");   // updraft::backends target
//   updraft::SolverResult r = solver->solve(nlp, z0);
//   if (updraft::is_usable(r.status)) use(r.solution);          // usable => feasible

#include <memory>
#include <string>
#include <vector>

#include "updraft/solvers/solver.hpp"

namespace updraft {

// Abstract constrained NLP.
//
// THREAD SAFETY: NLP solvers evaluate from the solving thread only, so implementations need not be
// re-entrant (the adapters keep one mutable workspace). Sizes, bounds and structures must not
// change during a solve. Evaluations may throw; solvers turn the exception into
// SolverStatus::kEvaluationError with the message.
class NlpProblem {
 public:
  virtual ~NlpProblem() = default;

  virtual int num_variables() const = 0;                // n >= 1
  virtual int num_constraints() const = 0;              // m >= 0
  virtual const Bounds& variable_bounds() const = 0;    // size n
  virtual const Bounds& constraint_bounds() const = 0;  // size m

  // f(x). Precondition for all evaluations: x.size() == n (x may lie slightly outside the
  // variable bounds for backends that relax them, e.g. Ipopt by 1e-8 relative).
  virtual double objective(const ConstVectorRef& x) const = 0;
  // f(x) and its gradient (size n).
  virtual double objective_gradient(const ConstVectorRef& x, VectorRef gradient) const = 0;
  // g(x) (size m).
  virtual void constraints(const ConstVectorRef& x, VectorRef g) const = 0;

  // Jacobian of g: structure (equal lengths, 0 <= row < m, 0 <= col < n, no duplicates) and the
  // values in the same order.
  virtual const std::vector<int>& jacobian_rows() const = 0;
  virtual const std::vector<int>& jacobian_cols() const = 0;
  virtual void jacobian_values(const ConstVectorRef& x, VectorRef values) const = 0;

  // True if the Hessian of the Lagrangian is provided (else: quasi-Newton or derivative-free).
  virtual bool has_hessian() const { return false; }
  // Lower-triangle structure (row >= col); duplicates are summed. Default: empty.
  virtual const std::vector<int>& hessian_rows() const;
  virtual const std::vector<int>& hessian_cols() const;
  // sigma Hess f + sum lambda_i Hess g_i at x (lambda of size m). Default: throws
  // std::logic_error; only called if has_hessian().
  virtual void hessian_values(const ConstVectorRef& x, double sigma, const ConstVectorRef& lambda,
                              VectorRef values) const;
  // jacobian_values and hessian_values at one x in one call, for backends that need both at every
  // iterate (the sparse SQP). Default: the two calls. A problem that shares work between them
  // overrides it (MultipleShootingNlp: one RK4 pass per step); the values must be the same.
  virtual void jacobian_and_hessian_values(const ConstVectorRef& x, double sigma,
                                           const ConstVectorRef& lambda, VectorRef jacobian,
                                           VectorRef hessian) const;

  // Names for messages. Defaults: "x[i]" and "g[i]".
  virtual std::string variable_name(int i) const;
  virtual std::string constraint_name(int i) const;
};

// Max over the constraints of the distance of g_i to [cl_i, cu_i] (0 if m == 0; +inf if some g_i
// is NaN).
double constraint_violation(const Bounds& constraint_bounds, const ConstVectorRef& g);
// The violation that CommonOptions::feasibility_tolerance bounds: max over the constraints of
// dist(g_i, [cl_i, cu_i]) / max(1, |b_i|), b_i the bound g_i violates (0 if m == 0; +inf if some
// g_i is NaN). Dimensionless.
double scaled_constraint_violation(const Bounds& constraint_bounds, const ConstVectorRef& g);

// Dense m x n Jacobian from the problem's triplets (for backends that need dense gradients).
Matrix dense_jacobian(const NlpProblem& problem, const ConstVectorRef& x);

class NlpSolver;

// Per-solve services handed to NlpSolver::do_solve_nlp: the evaluation-counting view of the
// problem, timing, history and the callback (same semantics as SolveContext).
class NlpSolveContext {
 public:
  NlpSolveContext(const NlpSolveContext&) = delete;
  NlpSolveContext& operator=(const NlpSolveContext&) = delete;
  ~NlpSolveContext();

  // The counting view of the problem; backends must evaluate through it.
  const NlpProblem& problem() const;
  const CommonOptions& options() const { return options_; }
  double elapsed_s() const;

  // Appends a record (objective, constraint violation and, where the backend knows them, the
  // dual infeasibility, step and regularization of IterationRecord; NaN = not known) and calls
  // the callback. Returns false when the backend must stop: the callback returned false or the
  // wall-time budget is exhausted.
  bool report(double objective, double constraint_violation, const std::string& phase,
              double dual_infeasibility = std::numeric_limits<double>::quiet_NaN(),
              double step_size = std::numeric_limits<double>::quiet_NaN(),
              double regularization = std::numeric_limits<double>::quiet_NaN());
  bool stopped() const { return stopped_; }
  SolverStatus stop_status() const { return stop_status_; }  // meaningful when stopped()
  std::string stop_message() const;
  void log(int level, const std::string& line) const;

 private:
  friend class NlpSolver;
  class CountingNlp;
  NlpSolveContext(const NlpProblem& problem, const CommonOptions& options, SolveContext* forward);

  std::unique_ptr<CountingNlp> counting_;
  const CommonOptions& options_;
  SolveContext* forward_;  // box solves: records go to the box context instead
  std::chrono::steady_clock::time_point start_;
  std::vector<IterationRecord> history_;
  bool stopped_ = false;
  SolverStatus stop_status_ = SolverStatus::kUserStopped;
};

// Base of the constrained solvers. A NlpSolver is also a Solver: a BoxProblem (with a gradient) is
// solved as an NLP with m = 0.
class NlpSolver : public Solver {
 public:
  using Solver::solve;

  // Validates and solves; never throws for problem, option or evaluation errors. Steps:
  //  1. options (CommonOptions and the solver's own) -> kInvalidOptions;
  //  2. problem: n >= 1, m >= 0, bound sizes, lower <= upper and no NaN, Jacobian (and Hessian if
  //     has_hessian(): lower triangle) structure in range, finite guess of size n ->
  //     kInvalidProblem; then check_nlp_problem(); a guess outside the variable bounds is
  //     projected onto them;
  //  3. f(guess) and g(guess) finite -> kInvalidProblem;
  //  4. Fixed variables (lower == upper, exactly) are eliminated: do_solve_nlp() gets the reduced
  //     problem of the free variables only (the fixed ones held at their value; Jacobian columns,
  //     Hessian rows and columns and names of the free ones, renumbered in order), and its point
  //     is expanded back. So no backend relaxes or moves a fixed variable: Ipopt, which relaxes
  //     every bound by bound_relax_factor (1e-8 relative), would otherwise return h(0) = 1000 m
  //     off by 1e-5, and the projection of step 5 would put that 1e-5 into the first defect. If
  //     every variable is fixed, no backend runs: the fixed point is the solution (kConverged,
  //     then the verdict of step 5). Exceptions -> kEvaluationError.
  //  5. The solution is projected onto the variable bounds; objective and constraint_violation
  //     are recomputed there. A usable backend status whose point fails the feasibility verdict
  //     (scaled_constraint_violation > CommonOptions::feasibility_tolerance) becomes kInfeasible,
  //     the same verdict for every backend. Hence usable => feasible.
  SolverResult solve(const NlpProblem& problem, const Vector& initial_guess) const;

  // CommonOptions::feasibility_tolerance: the tolerance of the verdict of step 5 above.
  double feasibility_tolerance() const { return common_options().feasibility_tolerance; }
  // Backend-specific requirements (e.g. no equality constraints for MMA); empty if acceptable.
  virtual std::string check_nlp_problem(const NlpProblem& problem) const { return {}; }

  std::string check_problem(const BoxProblem& problem) const override;

  // A copy (same options) that may solve at the same time as this solver on another thread, or
  // null if the backend cannot run two solves at once in one process (Ipopt: MUMPS is not
  // thread-safe). Callers that get null solve one problem after another.
  virtual std::unique_ptr<NlpSolver> concurrent_copy() const { return nullptr; }

 protected:
  // Runs the backend from `guess` (inside the variable bounds) on `problem`, the counting view of
  // the problem with its fixed variables eliminated (see solve(): n >= 1, no lower == upper).
  // Must fill status, message, solution (of the reduced problem), iterations,
  // backend_status(_name) and, if known, constraint_multipliers; the base fills objective,
  // violation, counts, time, history and name.
  virtual SolverResult do_solve_nlp(const NlpProblem& problem, const Vector& guess,
                                    NlpSolveContext& context) const = 0;

  SolverResult do_solve(const BoxProblem& problem, const Vector& guess,
                        SolveContext& context) const final;

 private:
  SolverResult run(const NlpProblem& problem, const Vector& guess, SolveContext* forward) const;
};

}  // namespace updraft
