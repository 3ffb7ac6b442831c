#pragma once
// The SQP of paper 3 for problems whose stages do not form a chain: a sparse-KKT SQP behind the
// NlpSolver API (name "sqp"). The periodic soaring cycles S1 and S2 couple the first and the last
// stage (x_N = x_0), so their Newton step has no Riccati recursion; here it is one sparse KKT
// system factorized by SuiteSparse. `updraft solve|bench --solver sqp` run it on the multiple-
// shooting transcription of the cycle, the conformance suite on the reference catalogue.
//
// Problem (nlp.hpp): min f(x) s.t. cl <= g(x) <= cu, xl <= x <= xu, with the exact Hessian of the
// Lagrangian (NlpProblem::has_hessian() is required). Rows with cl < cu get a slack s (g - s = 0,
// cl <= s <= cu); variables with xl == xu stay fixed.
//
// Each iteration is the paper's Newton step of the Lagrangian (Table 3-4) with every finite bound
// of x and s kept by the interior-point boundary function of eq 142, here the logarithmic barrier
// in primal-dual form (the algorithm of Waechter & Biegler 2006):
//     [ W + Sigma + dw I    J'    ] [ dx      ]     [ grad phi_mu + J' lambda ]
//     [ J                 -dc I   ] [ dlambda ] = - [ c                       ]
//   W: Hessian of f + lambda'c (exact); Sigma = Z_L / (x - xl) + Z_U / (xu - x).
// - Factorization: CHOLMOD's simplicial LDL' (AMD ordering once per solve). dc = 1e-8 is a static
//   regularization that iterative refinement against the unregularized matrix removes (1e-6 if the
//   matrix is singular; the regularized step is kept when J is rank-deficient). A solve that LDL'
//   (no pivoting) leaves inaccurate is repeated with UMFPACK's LU of the same matrix.
// - Positive-definite modification: D's signs give the inertia; the step is taken once the matrix
//   has exactly m negative eigenvalues. Otherwise dw grows (1e-4, x100 in a solve's first
//   correction, x8 later; later iterations start from dw_last / 3).
// - Line search: the fraction-to-the-boundary rule (tau = max(0.99, 1 - mu)), then a filter on
//   (|c|_1, phi_mu) with Armijo steps on phi_mu when the step is f-type, up to 4 second-order
//   corrections on the first trial. Two of Ipopt's safeguards: the watchdog (after
//   watchdog_trigger shortened steps in a row, up to watchdog_trial_iterations full steps
//   unchecked, then back to where it started if none is acceptable there) and the soft
//   restoration phase (when no step is acceptable, the step cut only by the fraction to the
//   boundary is taken if it reduces the primal-dual error; at most max_soft_restoration_steps
//   in a row, without line search, until the filter accepts a step or the restoration runs).
// - Restoration: if no step is acceptable, the point joins the filter and the same SQP solves the
//   l1 feasibility problem of Waechter & Biegler (2006, section 3.3) around it
//   (restoration_nlp.hpp),
//     min 1000 sum(p + q) + sqrt(mu) / 2 |D_R (x - x_R)|^2  s.t. cl <= g(x) - p + q <= cu,
//     xl <= x <= xu, p, q >= 0,  D_R = diag(min(1, 1 / |x_R|)),
//   with barrier max(mu, |c|_inf), until its x reduces |c|_1 to 0.9 of the failed point's and the
//   filter takes it (then: bound multipliers mu / s, least-squares constraint multipliers). At
//   most max_restoration_iterations iterations; it ends "RESTORATION_FAILED" when the restoration
//   problem converges elsewhere, e.g. at a local minimizer of the infeasibility. (Gauss-Newton
//   steps on c would not do: the fraction-to-the-boundary rule blocks them on Waechter and
//   Biegler's example, as it blocks the Newton step.)
// - Barrier: mu_0 = initial_barrier; mu <- max(tolerance / 10, min(barrier_decrease mu, mu^1.5))
//   once the barrier problem's error is below 10 mu; the filter is reset. Variables bounded on one
//   side get Ipopt's damping term 1e-5 mu (x - xl); a slack lost to rounding moves its bound by
//   eps^(3/4).
// Scaling: f and each row of g are scaled so that their gradients at the guess are at most 100
// (Ipopt's gradient-based scaling); tolerances apply to the scaled error, constraint_tolerance to
// the unscaled violation. Reported multipliers are unscaled, in the convention L = f + lambda'g.
//
// Termination (SolverResult::backend_status_name; see nlp.hpp for usable => feasible):
// - "SOLVED": scaled KKT error <= tolerance, violation <= constraint_tolerance -> kConverged;
// - "ACCEPTABLE": acceptable_tolerance met acceptable_iterations times in a row -> kConverged;
// - "MAX_ITERATIONS" -> kBudgetExhausted;
// - "STALLED": stall_iterations without the KKT error halving or the objective falling by 1 %
//   -> kStalled;
// - "LINE_SEARCH_FAILED": no acceptable step, max_restoration_iterations = 0 -> kLineSearchFailed;
// - "RESTORATION_FAILED": restoration found no point the filter takes -> kLineSearchFailed;
// - "REGULARIZATION_FAILED": dw beyond 1e40 -> kBackendError;
// - the callback or the wall time -> kUserStopped / kTimeLimitReached.
// Usable statuses return the last iterate.
// Goddard's rocket (singular thrust arc) needs the restoration phase at nh = 100 and 200, and
// the soft restoration phase with the watchdog at nh = 400 (tests/solvers/conformance_test.cpp).
// The solver allocates per solve (KKT structure, factor workspaces), and CHOLMOD/UMFPACK inside
// their factorizations.

#include <memory>
#include <string>

#include "updraft/solvers/nlp.hpp"

namespace updraft::sqp {

struct SparseSqpOptions {
  double tolerance = 1e-8;             // scaled KKT error for "SOLVED", > 0
  double constraint_tolerance = 1e-6;  // absolute violation of cl <= g <= cu for "SOLVED", > 0
                                       // (the verdict: CommonOptions::feasibility_tolerance)
  double acceptable_tolerance = 1e-6;  // scaled KKT error for "ACCEPTABLE", >= tolerance
  int acceptable_iterations = 15;      // consecutive acceptable iterates, >= 1
  int max_iterations = 3000;           // >= 0
  int stall_iterations = 100;          // "STALLED" after this many iterations in which neither
                                       // the scaled KKT error halved nor the objective fell by
                                       // 1 % of max(1, |f|) (e.g. on a non-smooth model), >= 1
  double initial_barrier = 0.1;        // mu_0, > 0
  double barrier_decrease = 0.2;       // kappa_mu, in (0, 1)
  double bound_push = 1e-2;            // the guess is moved this far (relative) into the interior,
                                       // in (0, 0.5)
  double bound_relax = 1e-8;           // every bound but a fixed variable's is relaxed by this
                                       // (relative) so that the interior is never empty, e.g. when
                                       // an equality holds a variable at its bound (Ipopt's
                                       // bound_relax_factor); in [0, 0.01)
  // With CommonOptions::warm_start: mu_0, > 0, and the push into the interior, in (0, 0.5),
  // instead of initial_barrier and bound_push (the guess sits on its active bounds already), and
  // an iteration budget, >= 0: a warm start from a point near a solution finishes in a few
  // iterations (the S1 cycle's exact-wind re-solve: 5); one that does not was started far from a
  // solution (S2's exact wind, whose kinks the cycle crosses: line-search failure after 40) and
  // stops, so that the caller keeps its own point.
  double warm_start_barrier = 1e-6;
  double warm_start_bound_push = 1e-6;
  int warm_start_max_iterations = 10;
  double armijo = 1e-4;     // sufficient-decrease constant, in (0, 0.5)
  int max_backtracks = 40;  // step halvings per line search, >= 1
  bool second_order_correction = true;
  // Feasibility restoration when the line search finds no acceptable step (see the header
  // comment): at most this many iterations of the restoration problem, counted in the solve's
  // iterations; 0 ends the solve with "LINE_SEARCH_FAILED" instead. A warm start (its own small
  // budget, a polish of the caller's point) takes no restoration, nor does a solve with
  // CommonOptions::screening (it ends "LINE_SEARCH_FAILED" there). >= 0.
  int max_restoration_iterations = 100;
  // Soft restoration (Ipopt's soft_resto_pderror_reduction_factor and max_soft_resto_iters): when
  // the line search finds no acceptable step, the step cut only by the fraction to the boundary
  // is taken if it multiplies the barrier problem's primal-dual error by at most this factor, in
  // [0, 1) (0: off); at most `max_soft_restoration_steps` (>= 0) such steps in a row, then the
  // restoration phase runs.
  double soft_restoration_reduction = 0.9999;
  int max_soft_restoration_steps = 10;
  // Watchdog (Ipopt's watchdog_shortened_iter_trigger and watchdog_trial_iter_max): after this
  // many accepted steps in a row that were shortened by backtracking (>= 0; 0: off), up to
  // `watchdog_trial_iterations` (>= 1) full steps are taken without the acceptance test; if none
  // of them is acceptable against the point where the watchdog started, the solve goes back
  // there and backtracks along that point's step.
  int watchdog_trigger = 10;
  int watchdog_trial_iterations = 3;
  // Degenerate Hessian (Ipopt's degen_iters_max): every iteration first factorizes the KKT matrix
  // with no inertia correction (dw = 0). After this many iterations in a row that needed dw > 0
  // (>= 0; 0: never), the Hessian counts as degenerate for the rest of the solve, and each later
  // iteration starts from the last dw / 3 instead, saving the factorization with dw = 0 that
  // fails on a non-convex problem. Different iterates, so a different (not worse) path; the
  // screened composition's solves use it (cycles/scenario_solve.hpp).
  int degenerate_hessian_iterations = 0;

  // Throws std::invalid_argument, e.g. "SparseSqpOptions.barrier_decrease must be in (0, 1),
  // got 1".
  void validate() const;
};

class SparseSqpSolver : public NlpSolver {
 public:
  explicit SparseSqpSolver(SparseSqpOptions options = {}) : options_(options) {}

  std::string name() const override { return "sqp"; }
  const SparseSqpOptions& options() const { return options_; }
  SparseSqpOptions& mutable_options() { return options_; }

  void validate_options() const override { options_.validate(); }
  // Requires the exact Hessian of the Lagrangian.
  std::string check_nlp_problem(const NlpProblem& problem) const override;
  // Each solve keeps its state (factorizations included) in its own run: copies solve at once.
  std::unique_ptr<NlpSolver> concurrent_copy() const override {
    return std::make_unique<SparseSqpSolver>(*this);
  }

 protected:
  SolverResult do_solve_nlp(const NlpProblem& problem, const Vector& guess,
                            NlpSolveContext& context) const override;

 private:
  SparseSqpOptions options_;
};

}  // namespace updraft::sqp
