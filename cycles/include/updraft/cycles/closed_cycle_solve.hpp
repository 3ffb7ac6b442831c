#pragma once
// Solving the closed-cycle soaring problems of MODELS.md section 4 (S1, S2 and variants) with the
// box-constrained solvers (PSO, DS, hybrid), with penalty continuation, wind smoothing and an exact
// final check.
//
// Pipeline (every stage is one Solver::solve on a ShootingBoxProblem; counts, history and time are
// accumulated over the stages):
//  0. Guess: the caller's default guess, or (guess = kRandom) a point drawn uniformly within the
//     shooting bounds by a xoshiro256** generator seeded with `seed` (deterministic). A draw whose
//     penalty cost is not finite (the glider stalls to V <= 0) is redrawn, at most 100 times.
//     guess = kManoeuvre draws a structured manoeuvre instead (draw_manoeuvre_guess).
//  1. Stage 1 ("s1"): the chosen solver on the penalty form of the OCP with the wind smoothed over
//     smoothing_m metres (MODELS.md "Kinks"), penalty scale penalty_scales[0].
//     The penalty (PenaltyOcp) is, with scale rho and the feasibility tolerances tol_i of
//     CycleTolerances (0.5 m, 0.5 m, 0.1 m/s, 0.01 rad, 0.01 rad):
//        J = -(h(tf) - h(0)) + rho sum_i (b_i / tol_i)^2
//            + rho airspeed_weight integral viol(V, [V_lo + margin, V_hi - margin])^2 dt
//     i.e. a closure residual at its tolerance costs rho metres of altitude. The airspeed box is
//     tightened by airspeed_margin_mps so that the (always slightly violating) exterior penalty
//     keeps the true bound. The control bounds at every instant (ControlBoundPenalty of
//     shooting_problem.hpp: Hermite segment extremes of bank, CL and their rates) add
//        rho sum_r (e_r / (control_bound_scale m_r))^2
//     with e_r the excess over the bound tightened by control_bound_margin m_r, m_r = max(1, |b_r|):
//     an excess of 1 % of a bound costs rho metres.
//  2. Stages 2..k: penalty continuation, rho = penalty_scales[1..]: DS from the previous solution
//     (pso: a PSO search in a small region around it, since PSO alone has no gradient).
//  2b. Multiplier updates ("al1", "al2", ...; multiplier_updates > 0): the method of multipliers on
//     the closure residuals at the last scale rho. The targets of b are shifted, b_i -> b_i + s_i,
//     i.e. the penalty rho ((b_i + s_i) / tol_i)^2 equals, up to a constant, the augmented
//     Lagrangian lambda' b + rho |b / tol|^2 with lambda_i = 2 rho s_i / tol_i^2; each update sets
//     s <- s + b(v) and re-solves. The exact stage then uses s + b(v) on the exact model.
//  3. Exact stage ("exact"): if smoothing_m > 0, the last penalty scale on the exact model, DS
//     (pso: PSO) from the previous solution for exact_polish_iterations.
//  4. Restoration (gradient methods only, restore_feasibility): Gauss-Newton projection onto the
//     closure constraints b(v) = 0 on the exact model, minimum-norm in bound-width-scaled
//     variables, variables at their bounds held fixed; accepted only if it lowers the largest
//     closure ratio without breaking a bound that held (airspeed, control values and rates at
//     every instant).
//  5. analyze_cycle on the exact model.
//  6. Rescue (rescue_attempts > 0): an infeasible result is re-solved by this pipeline from
//     stretch_to_tf_max(result) (stages and history prefixed "rescue:"), kept if better closed.
// Random guesses (kRandom) also widen the first swarm (random_guess_region_fraction,
// random_guess_initial_pso_iterations); with stretch_guess_to_tf_max the guess is first stretched.
// The solution is always a shooting decision vector of SingleShooting(ocp, controls, steps).

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/closed_cycle.hpp"
#include "updraft/solvers/direct_shooting.hpp"
#include "updraft/solvers/hybrid.hpp"
#include "updraft/solvers/pso.hpp"
#include "updraft/solvers/solver.hpp"

namespace updraft {

// The methods of the pipeline by name (ClosedCycleSolveOptions::solver), in this order:
//   "pso"           the seed's particle swarm (paper 2, eqs 81-84, Table 2-4) in every stage.
//   "ds"            the seed's direct shooting (Table 2-5, eqs 85-90): the projected, diagonally
//                   scaled Polak-Ribiere conjugate gradient (DsDirection::kConjugateGradient) in
//                   every stage; stage 1 runs to the eq 86 convergence test, at most 2000 steps.
//   "ds-lbfgs"      the project's variant of DS: the same projection, scaling and line search with
//                   the L-BFGS direction (memory 20), 400 stage-1 iterations.
//   "hybrid"        the seed's HS (Table 2-6, eq 91) with the parameters of Tables 2-10 and 2-13
//                   (HybridOptions' defaults: 25 particles, 8 neighbours, inertia 0.9 -> 0.4,
//                   c1 = c2 = 2, T% = 5 %, 40 initial PSO moves, DS blocks of 20, 30 subsequent
//                   PSO moves), its DS blocks and the later stages the seed's CG.
//   "hybrid-lbfgs"  the project's tuned HS: L-BFGS DS blocks of 60 iterations, no first PSO block
//                   from a default guess (the swarm runs for the eq 91 restarts and, over the whole
//                   box, for random guesses), a final polish of 100 iterations; the L-BFGS DS in
//                   the later stages. The global phase of the compositions (hybrid+sqp).
// The first three are the seed's methods as it describes them; the "-lbfgs" ones are measured
// faster and better on S1 and S2 (docs/closed_cycle_solvers.md).
const std::vector<std::string>& closed_cycle_method_names();
bool is_closed_cycle_method(const std::string& name);
// The method a composition "<global>+<local>" runs as its global phase: the L-BFGS variant of DS
// and HS ("ds" -> "ds-lbfgs", "hybrid" -> "hybrid-lbfgs"; the others as named), since a global
// phase only has to find the basin for the local solver (so "hybrid+sqp" = "hybrid-lbfgs+sqp").
// Throws std::invalid_argument for a name that is not a method.
std::string composition_global_method(const std::string& global);

// kDefault: the caller's guess; kRandom: draw_cycle_guess; kManoeuvre: draw_manoeuvre_guess.
enum class CycleGuessKind { kDefault, kRandom, kManoeuvre };
// "default" / "random" / "manoeuvre"; parse throws std::invalid_argument.
CycleGuessKind parse_cycle_guess_kind(const std::string& name);
std::string to_string(CycleGuessKind kind);

struct ClosedCycleSolveOptions {
  // One of closed_cycle_method_names(). The DS direction must match the name: kConjugateGradient
  // in ds (and hybrid.ds for "hybrid") for "ds" and "hybrid", kLbfgs for "ds-lbfgs" and
  // "hybrid-lbfgs" (validate() says so); construct with the name to get its settings.
  std::string solver = "hybrid";
  std::uint64_t seed = 1;         // PSO / hybrid seed and random-guess seed
  CycleGuessKind guess = CycleGuessKind::kDefault;
  int num_threads = 1;  // PSO evaluation threads (0 = hardware); results do not depend on it

  // Penalty continuation: scale rho per stage (m per tolerance^2), increasing, each > 0.
  std::vector<double> penalty_scales = {1.0, 10.0, 100.0};
  double airspeed_weight = 100.0;     // per (m/s)^2 per s, times rho; >= 0
  double airspeed_margin_mps = 0.05;  // tightening of the V box inside the penalty; >= 0
  double smoothing_m = 0.1;           // wind smoothing during stages 1..k (0 = exact); >= 0
  double control_bound_scale = 0.01;   // relative excess that costs rho metres; > 0
  double control_bound_margin = 1e-3;  // relative tightening of the control bounds; >= 0
  CycleTolerances tolerances;

  // Solver settings of stage 1 (their seeds and thread counts are overridden by seed and
  // num_threads). Budgets: pso.max_iterations, ds.max_iterations, the hybrid's block sizes.
  // `ds` (with continuation_iterations / exact_polish_iterations) is also the DS of the later
  // stages of every method but pso.
  PsoOptions pso;
  DsOptions ds;
  HybridOptions hybrid;
  int continuation_iterations = 150;  // DS iterations (PSO moves for "pso") per later stage, >= 0
  int exact_polish_iterations = 100;  // DS iterations (PSO moves) of the exact stage, >= 0
  double continuation_region = 0.02;  // PSO region fraction of the later stages ("pso"), (0, 1]
  // Augmented Lagrangian (method of multipliers) after the continuation stages: up to
  // multiplier_updates outer updates at the last penalty scale (each continuation_iterations DS
  // iterations / PSO moves); stops early when max_i |b_i| / tol_i <= multiplier_tolerance.
  // Guess handling. random_guess_region_fraction: with guess = kRandom the first swarm search
  // (hybrid T%, pso init_region_fraction) covers at least this fraction of the box, since a
  // uniform draw carries no information; in (0, 1]. stretch_guess_to_tf_max: replace the guess by
  // the same manoeuvre in normalized time stretched to tf = tf_upper (node rates divided by
  // tf_upper / tf_guess; see stretch_to_tf_max).
  double random_guess_region_fraction = 1.0;
  int random_guess_initial_pso_iterations = 40;  // hybrid's first PSO block for kRandom, >= 0
  bool stretch_guess_to_tf_max = false;  // opt-in: harmful for guesses built for their own tf
  // Rescue of infeasible results: re-solve from stretch_to_tf_max(result) as a default guess, at
  // most this many times (stages prefixed "rescue:"); kept if feasible (or closer to closure).
  int rescue_attempts = 1;  // >= 0
  int multiplier_updates = 0;         // >= 0 (0 = plain quadratic penalties)
  double multiplier_tolerance = 0.05;  // >= 0
  bool restore_feasibility = true;
  int restoration_iterations = 8;  // Gauss-Newton steps, >= 0
  double max_wall_time_s = std::numeric_limits<double>::infinity();  // whole pipeline, > 0
  // Progress: every stage's records as they happen, phases prefixed by the stage ("s1:hybrid/ds",
  // "exact:ds", ...), objective = the stage's penalized cost; returning false stops the pipeline
  // (status kUserStopped). Empty = none.
  ProgressCallback callback;

  // The settings of "hybrid", the seed's HS.
  ClosedCycleSolveOptions();
  // The settings of `method` (see closed_cycle_method_names); std::invalid_argument naming the
  // method for any other name.
  explicit ClosedCycleSolveOptions(const std::string& method);
  // Throws std::invalid_argument naming the field and value, e.g.
  // "ClosedCycleSolveOptions.solver must be pso, ds, ds-lbfgs, hybrid or hybrid-lbfgs, got 'x'"
  // or "ClosedCycleSolveOptions.ds.direction must be kLbfgs for solver ds-lbfgs, got
  // kConjugateGradient"; nested options are validated with their own messages
  // ("PsoOptions.c1 must be ...").
  void validate() const;
};

struct CycleSolveStage {
  std::string name;      // "s1", "s2", ..., "al1", ..., "exact", "restore"; "rescue:<name>"
  double penalty_scale;  // rho
  double smoothing_m;
  SolverStatus status;
  double objective;  // penalized cost at the end of the stage
  long cost_evals = 0;
  long grad_evals = 0;
  double wall_time_s = 0.0;
};

struct ClosedCycleSolveResult {
  // Aggregate over the stages: status of the last solver stage (kInvalidOptions / kInvalidProblem
  // / kEvaluationError if any stage failed: then solution is the best usable point so far or the
  // guess), solution (shooting vector), objective (penalized cost of the last stage), iterations,
  // cost_evals, grad_evals, wall_time_s (whole pipeline incl. analysis), history (all stages, with
  // running indices, counts and times; phases prefixed by the stage, e.g. "s1:hybrid/pso"),
  // solver_name.
  SolverResult solve;
  Vector guess;         // the starting shooting vector
  CycleAnalysis cycle;  // of solve.solution on the exact model
  std::vector<CycleSolveStage> stages;
};

// Uniform within `bounds` (all finite), from xoshiro256** seeded with `seed`.
Vector random_point_in_box(const Bounds& bounds, std::uint64_t seed);

// The random start of guess = kRandom for `seed` (shared by solve_closed_cycle and
// solve_closed_cycle_nlp): uniform within the shooting bounds of SingleShooting(ocp, controls,
// steps), redrawn (at most 100 times) while the simulated cost is not finite.
Vector draw_cycle_guess(const ClosedCycleOcp& ocp, const ControlParameterization& controls,
                        int steps, std::uint64_t seed);

// The start of guess = kManoeuvre for `seed`: a random manoeuvre of the family the best known S1
// and S2 cycles come from (docs/best_cycles.md), drawn by xoshiro256** seeded with `seed`:
//  - tf uniform in the upper half of [tf_lower, tf_upper];
//  - CL constant, uniform in [0.6, 1.0] x its upper bound; V0 = sqrt(2 m g / (rho S CL)) (lift =
//    weight) times a uniform factor in [0.95, 1.15], clipped to the V0 bounds;
//  - bank phi(tau) = mean + A sin(2 pi k tau + phase): the mean is the coordinated-turn bank
//    atan(heading_change V0 / (g tf)) that turns the cycle's heading change on average; A uniform
//    in [0.1, 0.4] x the bank bound (at most 0.9 of what the bank-rate bound allows at this k and
//    tf); k = 2 for one draw in four, else 1; phase 0 or pi (which way the first turn goes);
//  - y0 uniform in the lower half of its bounds, psi0 uniform in the middle half of its bounds,
//    gamma0 = 0 (clipped to its bounds); every value then clipped to the shooting bounds.
// A draw whose cost is not finite is redrawn, at most 100 times. Needs controls [phi, CL] as
// the closed-cycle OCP has them and a positive upper bound on CL (throws std::invalid_argument
// otherwise); the free initial states' and tf's bounds must be finite, as for draw_cycle_guess.
Vector draw_manoeuvre_guess(const ClosedCycleOcp& ocp, const ControlParameterization& controls,
                            int steps, std::uint64_t seed);

// The shooting vector v with tf set to its upper bound and every control node rate ("*.rate[j]",
// in 1/s) divided by tf_upper / tf (clamped to its bounds): the same control shape in normalized
// time, flown slower. Returns v unchanged if the layout has no finite tf bound.
Vector stretch_to_tf_max(const SingleShooting& shooting, const Vector& v);

// Solves the closed cycle `ocp` (its wind may be smoothed or not; the final analysis uses the exact
// model) with `controls` and `steps` RK4 steps. `default_guess` is a shooting vector (used when
// options.guess == kDefault). Never throws for bad options or evaluation errors: they become
// statuses (solve.message says why).
ClosedCycleSolveResult solve_closed_cycle(std::shared_ptr<const ClosedCycleOcp> ocp,
                                          const ControlParameterization& controls, int steps,
                                          const Vector& default_guess,
                                          const ClosedCycleSolveOptions& options);

}  // namespace updraft
