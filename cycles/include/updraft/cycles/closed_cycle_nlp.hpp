#pragma once
// Solving the closed-cycle soaring problems of MODELS.md section 4 with a constrained NLP backend
// (Ipopt, NLopt: any NlpSolver), on the same OCP, controls and RK4 grid as solve_closed_cycle, and
// with the same result type, so that `updraft solve/bench` compare them run for run.
//
// Pipeline (each stage one NlpSolver::solve; counts, history and time accumulated):
//  0. Guess: as solve_closed_cycle (the default guess, draw_cycle_guess(seed) for kRandom or
//     draw_manoeuvre_guess(seed) for kManoeuvre), so the same seed starts every backend from the
//     same point.
//  1. "smooth": the NLP on the model with the wind smoothed over smoothing_m metres (after the
//     "smooth<W>m" stages of presmoothing_m, if any, on the first local solve).
//  2. "exact" (smoothing_m > 0 and exact_resolve): the NLP on the exact model, started from
//     stage 1's point, with CommonOptions::warm_start when stage 1 converged to a cycle that is
//     feasible on the exact model too (otherwise cold, as a repair; with warm_continuation, warm
//     from any converged stage 1). Its point is kept if
//     it is feasible (analyze_cycle) and gains at least as much, or if the stage-1 point is
//     infeasible and it closes better; otherwise stage 1's point stays.
//  3. analyze_cycle on the exact model.
//  4. Monotonic basin hopping (basin_hops > 0; pagmo's MBH): the incumbent (the best feasible cycle
//     so far) is perturbed, every control parameter by a uniform draw of up to hop_size times its
//     bound width (clipped to the bounds; the free initial states and tf stay). Stage 1 runs
//     again from there ("hopK:smooth"), and stage 2 ("hopK:exact") only on a hop whose cycle
//     improves on the incumbent (on S2 the exact stage took 42 % of a hop's time; skipping it on
//     the others changed none of five measured results). A hop whose cycle is feasible and gains
//     more than hop_min_gain_m over the incumbent replaces it; the search stops after basin_hops
//     hops in a row without that, or when the wall-time budget is used up. The draws come from
//     `seed`, so a run repeats exactly. If the start is itself a feasible cycle (on the exact
//     model) better than the first local solve's, or that solve ended without a usable feasible
//     cycle, the hops start from it (status kStalled unless a hop improves on it): with basin_hops
//     > 0 the result never ends below a feasible start. With hop_batch > 1 the hops come in
//     rounds of hop_batch candidates, solved concurrently where the backend allows (see
//     hop_batch).
// A stage the backend reports kInfeasible (its point fails the NLP verdict,
// CommonOptions::feasibility_tolerance) whose cycle is feasible by MODELS.md section 4 is usable
// and reported as kStalled.
// Transcriptions:
//  kMultipleShooting: MultipleShootingNlp (sparse Jacobian, exact Lagrangian Hessian): periodicity
//    as equality constraints, the airspeed box (tightened by node_airspeed_margin_mps) as bounds on
//    every node state. For Ipopt and the SQP.
//  kSingleShooting: SingleShootingNlp on PenaltyOcp(kKeepConstraints): the periodicity rows stay
//    constraints (dense 5 x n Jacobian by adjoints), the airspeed box (tightened by
//    airspeed_margin_mps) an integrated quadratic penalty of weight airspeed_weight. For dense
//    methods (NLopt SLSQP, COBYLA, ...). A backend that rejects constraints (check_nlp_problem:
//    LBFGS, BOBYQA, CRS2, ...) gets the fully penalized form of solve_closed_cycle instead
//    (periodicity residual at its tolerance costs penalty_scale metres).
// The solution is always a shooting decision vector of SingleShooting(ocp, controls, steps).

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "updraft/cycles/closed_cycle_solve.hpp"
#include "updraft/solvers/nlp.hpp"

namespace updraft {

enum class CycleTranscription { kMultipleShooting, kSingleShooting };
// "multiple-shooting" / "single-shooting"; parse throws std::invalid_argument.
CycleTranscription parse_cycle_transcription(const std::string& name);
std::string to_string(CycleTranscription transcription);

// How many screens earlier the screens are whose best converged objective a screen is pruned
// against (ClosedCycleNlpOptions::screening_prune_iteration).
inline constexpr int kScreeningPruneLag = 4;

struct ClosedCycleNlpOptions {
  CycleTranscription transcription = CycleTranscription::kMultipleShooting;
  std::uint64_t seed = 1;  // random-guess seed (as ClosedCycleSolveOptions::seed)
  CycleGuessKind guess = CycleGuessKind::kDefault;
  double smoothing_m = 0.1;   // wind smoothing of stage 1 (0 = exact model only), >= 0
  // Smoothing continuation before stage 1 of the first local solve (not of the basin hops): the
  // NLP on the wind smoothed over each of these widths (m) in turn, each started from the best
  // cycle so far ("smooth<W>m" stages), then stage 1 from the best. Strictly decreasing, finite,
  // each > smoothing_m; empty (the default) = off. The wide widths let a start far from a cycle
  // (e.g. a random manoeuvre on S2) cross the thermal's edge before the narrow ones resolve it;
  // the fast and screened budgets use it (scenario_solve.hpp).
  std::vector<double> presmoothing_m;
  // Screened start (needs presmoothing_m): before the first local solve, the start and this many
  // random manoeuvres (draw_manoeuvre_guess, their seeds drawn from `seed`) each run only the
  // first presmoothing stage, on screening_steps RK4 steps ("screen<k>:smooth<W>m" stages, k = 0
  // the start; concurrently on num_threads threads when the backend has a concurrent copy). The
  // best screened point by the backend's own objective (converged before merely usable; the
  // lowest k on a tie) goes on to the rest of the first local solve (all its stages, on the
  // problem's steps, unless screening_steps is the problem's, when its first presmoothing stage
  // is already done).
  // The result does not depend on num_threads. 0 = off, >= 0. The screened budget uses it
  // (kScreenedComposition; its measured quality and cost: docs/closed_cycle_solvers.md
  // "Measured" and "Where the screened composition's time goes").
  int screening_starts = 0;
  int screening_steps = 0;    // RK4 steps of the screening solves, >= 0 (0 = the problem's steps)
  // The iteration cap of each screening solve (CommonOptions::max_iterations), >= -1; -1: none.
  // A capped screen stays usable (BUDGET_EXHAUSTED) but ranks after the converged ones.
  int screening_max_iterations = -1;
  // Pruning (in the manner of successive halving): screen k stops at its
  // screening_prune_iteration-th iteration (>= 1; -1: off) if its objective there is worse than
  // the best objective f* of the converged screens 0..k-kScreeningPruneLag by more than
  // (1 - screening_prune_fraction) |f*| (for the cycles, whose objective is minus the altitude
  // gain: its gain is below screening_prune_fraction of the best converged screen's). A pruned
  // screen ranks like a capped one, after every converged one; since it is pruned only when a
  // converged screen exists, pruning never changes which screen wins unless the pruned one would
  // have converged to a better point later. Screen k waits (if need be) until screens
  // 0..k-kScreeningPruneLag have ended, so the result does not depend on num_threads.
  // screening_prune_fraction in (0, 1].
  int screening_prune_iteration = -1;
  double screening_prune_fraction = 0.8;
  // false: the screening solves carry CommonOptions::screening, so a start that would need the
  // SQP's restoration phase drops out instead of being restored (other backends: no effect): a
  // screened start that needs rescuing is not worth its cost. The screened budget sets it false;
  // elsewhere a restored start may still lead to the best cycle, so the default keeps it.
  bool screening_restoration = true;
  bool exact_resolve = true;  // stage 2 on the exact model when smoothing_m > 0
  // Warm continuation: within a local solve, each stage that starts from the point of a stage
  // that converged (the later presmoothing widths, stage 1, stage 2) starts warm
  // (CommonOptions::warm_start: the sparse SQP's small barrier and bound push), with
  // warm_continuation_iterations iterations at most (>= 1); one that does not converge is
  // repeated cold from the same start ("<stage>-cold"), and the better point stays (as between
  // any stages). The first stage starts cold. false: only stage 2 from a converged cycle feasible
  // on the exact model starts warm (with the backend's own budget). Measured
  // (docs/closed_cycle_solvers.md "Where the screened composition's time goes"): on S1 from a
  // screened start (seed 1, --screen 5) the 3 m, 1 m, 0.1 m and exact stages take 15, 6, 9 and 9
  // SQP iterations instead of 42, 32, 29 and 5.
  bool warm_continuation = false;
  int warm_continuation_iterations = 40;
  // Single shooting only: airspeed penalty weight (per (m/s)^2 per s), >= 0, and the tightening of
  // the V box inside the penalty (m/s), >= 0; penalty_scale (m per tolerance^2, > 0) for backends
  // without constraints.
  double airspeed_weight = 1e4;
  double airspeed_margin_mps = 0.05;
  double penalty_scale = 100.0;
  // Multiple shooting only: the V box on every node is tightened by this much (m/s), in [0, 0.1],
  // so that the returned cycle, re-simulated by single shooting from the first node (it differs
  // from the nodes by the defects, <= the backend's constraint tolerance) and computed by backends
  // that relax bounds slightly (Ipopt, the SQP: 1e-8 relative), keeps 3 <= V <= 30 at every step.
  double node_airspeed_margin_mps = 1e-4;
  CycleTolerances tolerances;
  // Basin hopping (step 4 above): consecutive non-improving hops before it stops, >= 0 (0 = off);
  // the perturbation as a fraction of each variable's bound width, in (0, 1]; the least gain (m)
  // that counts as an improvement, >= 0. On S2 a hop_size of 0.01-0.02 climbs through the
  // neighbouring optima; 0.05 mostly lands on infeasible cycles.
  int basin_hops = 0;
  double hop_size = 0.01;
  double hop_min_gain_m = 1e-4;
  // Candidates per basin-hopping round, >= 1. A round draws hop_batch perturbations of the
  // incumbent (one after another from the seed's stream), runs stage 1 from each, and the best
  // improving candidate (the first on a tie) goes on to stage 2 and replaces the incumbent; a
  // round without one counts hop_batch hops toward basin_hops. The candidates run concurrently on
  // up to num_threads threads when the backend has a concurrent copy (NlpSolver::concurrent_copy:
  // the SQP; Ipopt and NLopt run them one after another). 1 is the sequential search above; the
  // result depends on hop_batch, never on num_threads.
  int hop_batch = 1;
  double max_wall_time_s = std::numeric_limits<double>::infinity();  // whole pipeline, > 0
  // Multiple shooting only: threads for the Jacobian and Hessian values (MultipleShootingNlp),
  // >= 0 (0 = hardware); results do not depend on it.
  int num_threads = 1;
  ProgressCallback callback;  // receives every stage's records, phases prefixed by the stage

  // Throws std::invalid_argument naming the field and value.
  void validate() const;
};

// The first width of `presmoothing_m` that breaks ClosedCycleNlpOptions' rule for it (finite,
// strictly decreasing, each > smoothing_m), or nothing if all are valid.
std::optional<double> invalid_presmoothing_width(const std::vector<double>& presmoothing_m,
                                                 double smoothing_m);

// Solves the closed cycle `ocp` with `solver` (its own options are used as set; its CommonOptions
// are replaced per stage by the wall-time budget and callback above, keeping its
// feasibility_tolerance). Never throws for bad options or evaluation errors: they become statuses.
ClosedCycleSolveResult solve_closed_cycle_nlp(std::shared_ptr<const ClosedCycleOcp> ocp,
                                              const ControlParameterization& controls, int steps,
                                              const Vector& default_guess, NlpSolver& solver,
                                              const ClosedCycleNlpOptions& options);

// Global + local composition (as pagmo's basin hopping composes a global and a local algorithm):
// solve_closed_cycle with `global_options` (PSO, DS or HS on the penalized single-shooting problem,
// from `default_guess` or the random guess of global_options.seed), then solve_closed_cycle_nlp
// with `local` from the global result's solution (local_options.guess is ignored; its seed drives
// the basin hops). The local result replaces the global one if its cycle is better on the exact
// model (feasible first, then altitude gain); otherwise the global result stays and the message
// says so. If the local solver did not improve the global cycle, or the cycle is still infeasible
// after it (the global phase ended far from closure, e.g. S2 with HS seeds 6 and 8), the local
// solver runs once more from the global phase's own start (stages "local-from-guess:...", without
// local_options' screened start: the first local phase screened the same manoeuvres). Stages,
// history, counts and wall time cover both phases; the local stages are prefixed "local:" and the
// solver name is "<global>+<local>", e.g. "hybrid+sqp". Each phase keeps its own max_wall_time_s.
// The global phase is skipped (kept as result) if it is not usable or was stopped by the callback.
// With a screened start (local_options.screening_starts > 0) the first local phase begins at once:
// the global phase runs (on one thread) in the task of screen 0, whose start it provides, alongside
// the screens of the random manoeuvres, and the pruning rule judges against screens 1.. only; the
// two phases' progress callbacks are serialized. The result does not depend on the thread count.
// Never throws for bad options: they become statuses.
ClosedCycleSolveResult solve_closed_cycle_composed(std::shared_ptr<const ClosedCycleOcp> ocp,
                                                   const ControlParameterization& controls,
                                                   int steps, const Vector& default_guess,
                                                   const ClosedCycleSolveOptions& global_options,
                                                   NlpSolver& local,
                                                   const ClosedCycleNlpOptions& local_options);

}  // namespace updraft
