#pragma once
// "Direct shooting" (DS) of paper 2, Table 2-5: a diagonally scaled projected conjugate-gradient
// method for box constraints (Schwartz; Bertsekas' projection method), eqs 85-90.
//
// Iteration k (at most max_iterations line searches):
//  1. g = grad J(v). epsilon-active sets (eq 86 identification), with
//       eps_i = min(active_set_tolerance * s_i, ||v - [v - D g]_#||_inf),
//       s_i = ub_i - lb_i if finite, else 1:
//       A_l = {i : v_i <= lb_i + eps_i and g_i > 0},  A_u = {i : v_i >= ub_i - eps_i and g_i < 0},
//       I = the rest. Converged if the scaled projected-gradient norm
//       ||(v - [v - D g]_#) / sqrt(D)||_inf <= gradient_tolerance.
//  2. Direction. On I: Polak-Ribiere+ conjugate gradient (eqs 87-88)
//       mu = max(0, <g, D (g - g_prev)>_I / <g_prev, D g_prev>_I),  d~ = -D g + mu d_prev.
//     (The seed prints <g, D g> in the denominator of eq 87; we use the standard Polak-Ribiere
//     denominator at the previous iterate.) Safeguard (eq 89, intent; the seed's first
//     inequality is garbled): d~ is kept iff
//       <d~, g>_I <= -sigma1 <g, D g>_I   (a sufficiently descending direction) and
//       ||d~||_I <= sigma2 ||D g||_I       (not too long),
//     otherwise d_I = -D g (steepest descent restart). Restarts also happen at the first
//     iteration, whenever the active set changes, and every restart_interval iterations.
//     On A (Bertsekas' projection method): d_i = -D_i g_i, so that the projection arc moves
//     epsilon-active variables exactly onto their bounds; this is what makes the active set
//     identification exact (solution components at a bound equal the bound bit for bit).
//  3. Line search along the projection arc v(a) = [v + a d]_# (eq 85): a = a0 beta^m with the
//     smallest m satisfying the modified Armijo rule (eq 90, written with the true gradient so
//     that the right-hand side is the first-order predicted change and is <= 0):
//       J(v(a)) - J(v) <= eta { a <g, d>_I - <g, v - v(a)>_A }.
//     Then the cubic Hermite interpolant of J(a) on [0, a_a] (values and arc derivatives at 0 and
//     a_a) is minimized; its minimizer replaces a_a only if it lies in (0, a_a) and lowers J.
//     a0 = initial_step on the first iteration and after a restart, else min(max_step,
//     a_prev / beta). If no step is found with a CG direction, the iteration is retried with
//     steepest descent; if that fails too the status is kLineSearchFailed.
//  Also converged when |J_{k+1} - J_k| <= function_tolerance * max(|J_k|, |J_{k+1}|) on a
//  steepest-descent or CG step.
//
// Scaling D (diagonal, positive): kBoundWidth (default) D_i = (s_i / s_max)^2 with s_i the finite
// bound width (1 for infinite or zero width) and s_max the largest finite width, i.e. steepest
// descent in coordinates normalized by the box; kIdentity D = I; kCustom uses `custom_scaling`.
//
// Evaluations per iteration: one value_and_gradient at the accepted step, one value() per
// backtracking trial (with gradient_on_first_trial, the first trial of an L-BFGS step is a
// value_and_gradient that doubles as the accepted step's), plus one value_and_gradient at the
// cubic minimizer when it is tried.

#include <string>

#include "updraft/solvers/solver.hpp"

namespace updraft {

enum class DsScaling { kBoundWidth, kIdentity, kCustom };

// Direction on the inactive set: the paper's Polak-Ribiere+ conjugate gradient (default), or a
// limited-memory BFGS direction (two-loop recursion over the last `lbfgs_memory` pairs
// s = v_{k+1} - v_k, y = g_{k+1} - g_k restricted to the inactive set, initial matrix
// (s'y / y'Dy) D; pairs with s'y <= 1e-10 |s| |y| are skipped; the memory is kept across
// active-set changes (clearing it there was measured to stall on the closed-cycle problems) and
// cleared only when its direction fails, so the direction is a quasi-Newton step of the reduced
// problem in the spirit of Kelley's projected BFGS). The L-BFGS direction is kept iff -<d, g>_I >= sigma1 |d|_I |g|_I
// (else steepest descent), and its line search starts at a = 1. Opt-in: the closed-cycle solves
// (closed_cycle_solve.hpp) use it because CG needs thousands of iterations on their penalty
// functions.
enum class DsDirection { kConjugateGradient, kLbfgs };

struct DsOptions {
  int max_iterations = 1000;  // N_cg: maximum number of line searches, >= 0
  DsScaling scaling = DsScaling::kBoundWidth;
  DsDirection direction = DsDirection::kConjugateGradient;
  int lbfgs_memory = 8;                // pairs kept by kLbfgs, >= 1
  Vector custom_scaling;               // D for kCustom: size n, positive and finite
  double active_set_tolerance = 1e-8;  // epsilon of the active set, relative to s_i, >= 0
  double sigma1 = 1e-4;                // eq 89 descent safeguard, in (0, 1]
  double sigma2 = 1e4;                 // eq 89 length safeguard, >= 1
  int restart_interval = 0;            // steepest-descent restart period; 0 = number of inactive
  double armijo_eta = 1e-4;            // eta of eq 90, in (0, 1)
  double backtrack_beta = 0.5;         // beta of eq 90, in (0, 1)
  double initial_step = 1.0;           // first trial step, > 0
  double max_step = 1e10;              // cap of the trial step, >= initial_step
  int max_backtracks = 40;             // trials per line search, >= 1
  bool cubic_interpolation = true;     // refine the Armijo step by cubic interpolation
  // kLbfgs: evaluate value and gradient together at the first trial (a = 1) of a quasi-Newton
  // step, which is accepted most of the time, saving the separate value() simulation; a rejected
  // first trial then costs one gradient instead of one value. Same iterates either way.
  bool gradient_on_first_trial = true;
  // kLbfgs: also try the cubic refinement after an accepted quasi-Newton step (one more gradient
  // evaluation when the arc derivative at the step is positive). false skips it for those steps.
  bool lbfgs_cubic = true;
  double gradient_tolerance = 1e-8;    // on the scaled projected-gradient inf-norm, >= 0
  double function_tolerance = 1e-14;   // relative objective change, >= 0

  // Throws std::invalid_argument, e.g. "DsOptions.backtrack_beta must be in (0, 1), got 1.5".
  void validate() const;
};

// Outcome of one descent (used by composite solvers).
struct DsDescentResult {
  SolverStatus status = SolverStatus::kBudgetExhausted;
  std::string message;
  Vector solution;
  double objective = 0.0;
  double projected_gradient_norm = 0.0;  // at `solution`, scaled as in the convergence test
  int iterations = 0;                    // line searches performed
};

class DirectShootingSolver : public Solver {
 public:
  explicit DirectShootingSolver(DsOptions options = {}) : options_(std::move(options)) {}

  std::string name() const override { return "ds"; }
  const DsOptions& options() const { return options_; }
  DsOptions& mutable_options() { return options_; }

  // At most `max_iterations` DS iterations from `start` (inside the bounds). The result is never
  // worse than `start`. For composite solvers: options are assumed valid, `context` comes from
  // Solver::solve, records are reported with the given phase name.
  DsDescentResult descend(const BoxProblem& problem, const Vector& start, int max_iterations,
                          const std::string& phase, SolveContext& context) const;

  void validate_options() const override { options_.validate(); }
  std::string check_problem(const BoxProblem& problem) const override;

 protected:
  SolverResult do_solve(const BoxProblem& problem, const Vector& guess,
                        SolveContext& context) const override;

 private:
  DsOptions options_;
};

}  // namespace updraft
