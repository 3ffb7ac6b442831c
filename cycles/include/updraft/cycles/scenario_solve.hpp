#pragma once
// The closed-cycle solve of a scenario (S1, S2 or a user's closed-cycle scenario file): a solver
// or composition name, a budget, multi-start with warm starts, the exact-model re-simulation of
// the kept cycle. This is what `updraft solve` and `updraft bench` run; the command line only
// parses flags into a CycleSolveSettings and prints the CycleSolveRun.
//
// Solver names: the closed-cycle methods (closed_cycle_method_names: pso, ds, ds-lbfgs, hybrid,
// hybrid-lbfgs; solve_closed_cycle), the NLP backends (backends::is_nlp_solver: ipopt, sqp,
// nlopt:<algorithm>; solve_closed_cycle_nlp) and the compositions "<method>+<NLP backend>"
// (composition.hpp; solve_closed_cycle_composed), e.g. "hybrid+sqp".

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "updraft/core/transcription.hpp"
#include "updraft/cycles/closed_cycle_solve.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/solvers/backend_options.hpp"

namespace updraft {

// Budgets: "default" (ClosedCycleSolveOptions(method): the seed's settings for pso, ds and
// hybrid, the project's tuned ones for ds-lbfgs and hybrid-lbfgs), "thorough" (the box solvers'
// DS stages run close to convergence: continuation 4000, exact polish 2000, hybrid polish 6000
// iterations, L-BFGS memory 40; the NLP backends are unchanged) or "small" (a few dozen iterations
// per stage, for smoke tests; the result is a poor, usually infeasible cycle). "fast" and
// "screened" are for compositions (global+local): see kFastCompositionPresmoothing and
// kScreenedComposition below. Measured figures: docs/closed_cycle_solvers.md.
enum class SolveBudget { kDefault, kThorough, kSmall, kFast, kScreened };

// Is `budget` one of the compositions' budgets (fast, screened): a short global phase whose
// cycle only starts the local solver?
bool is_composition_budget(SolveBudget budget);
// "default", "thorough", "small", "fast" or "screened".
std::string to_string(SolveBudget budget);

struct CycleSolveSettings {
  std::string solver = "hybrid";
  std::uint64_t seed = 1;
  CycleGuessKind guess = CycleGuessKind::kDefault;
  // A warm start: the first start's guess instead of the scenario's (guess is then kDefault; the
  // problem's decision vector, within its bounds). That start keeps the guess itself if it is a
  // feasible cycle better than the solve's result (or the solve ended unusable or infeasible), so
  // a warm start never ends below its guess; it is then reported STALLED and
  // CycleSolveRun::kept_guess says why.
  std::optional<Vector> warm_start;
  // How the warm start is named: in StartOutcome::guess (e.g. the file it came from) and in the
  // STALLED message ("kept the <origin> cycle: ...").
  std::string warm_start_label = "warm-start";
  std::string warm_start_origin = "warm-start";
  // Further warm starts, for a multi-start from several guesses (e.g. the best-ranked candidates
  // of a trajectory library): start k (1 <= k <= further_warm_starts.size()) begins from
  // further_warm_starts[k - 1] instead of a random guess, with the first start's rule (it keeps
  // its guess when that is the better feasible cycle) and labels; the starts after them are random
  // as usual. Needs warm_start, and starts > further_warm_starts.size().
  struct WarmStart {
    Vector guess;  // the problem's decision vector, within its bounds
    std::string label;
    std::string origin;
  };
  std::vector<WarmStart> further_warm_starts;
  // Threads (0 = every core). One start: the PSO particles' and the multiple-shooting
  // derivatives' threads. Several starts with sqp (alone or as a composition's local solver):
  // that many starts solved side by side, each on one thread (the result is the one-thread
  // result; the reported wall time is then the elapsed time, not the sum of the starts').
  int threads = 1;
  SolveBudget budget = SolveBudget::kDefault;
  double max_time_s = std::numeric_limits<double>::infinity();  // per start
  // Per-start iteration cap of the NLP backends (the local solver of a composition): each of the
  // start's NLP solves stops after that many iterations, its restoration phase included
  // (backends::make_capped_nlp_solver); >= 1. NLP backends and compositions only. Unset: none.
  std::optional<int> max_iterations;
  // Solve start k (0 <= k < starts) of the multi-start alone, exactly as the multi-start solves
  // it (seed + k, its guess rule): how a worker process runs one start. CycleSolveRun::starts then
  // holds that start's outcome only (best_start 0). Unset: every start.
  std::optional<int> only_start;
  // Multi-start: start k = 0..starts-1 uses seed + k; with guess = kDefault start 0 is the
  // scenario's guess (or the warm start) and the others random guesses; with kRandom all
  // are random, with kManoeuvre all are random manoeuvres (draw_manoeuvre_guess). The best
  // feasible start is kept (else the one closest to closure). >= 1.
  int starts = 1;
  // Basin hopping of the NLP pipeline (ClosedCycleNlpOptions::basin_hops / hop_size): for NLP
  // backends and the local half of a composition ("hybrid+sqp"); box solvers take none (>= 0,
  // (0, 1]). Unset: the budget's (basin_hops()).
  std::optional<int> hops;
  double hop_size = 0.01;
  // Candidates per basin-hopping round (ClosedCycleNlpOptions::hop_batch), >= 1.
  int hop_batch = 1;
  // Smoothing continuation of the NLP pipeline's first local solve
  // (ClosedCycleNlpOptions::presmoothing_m, m): NLP solvers and compositions only; empty = off.
  // Unset: the budget's (presmoothing()).
  std::optional<std::vector<double>> presmoothing_m;
  // Screened start of the NLP pipeline (ClosedCycleNlpOptions::screening_starts and
  // screening_steps): random manoeuvres screened on the first presmoothing width besides the
  // start, on that many RK4 steps (0 = the scenario's). Needs a smoothing continuation. Unset:
  // the budget's (screening_starts()).
  std::optional<int> screening_starts;
  std::optional<int> screening_steps;
  // The NLP backend's native options (`--option ipopt.tol=1e-9`, backends::parse_backend_option),
  // applied to the NLP solver (a composition's local one) after the budget's; options of other
  // backends are skipped. Box solvers take none.
  std::vector<backends::BackendOption> backend_options;
};

// Basin hops of a composition (hybrid+sqp, ...) when hops is unset, in every budget but small:
// which neighbouring optimum the local solver reaches from the global phase's cycle depends on
// rounding (the CPU's vector width, the number of HS blocks), and two hops without improvement
// make the result independent of it.
inline constexpr int kCompositionHops = 2;

// The basin hops a run takes: hops if set, else kCompositionHops for a composition outside the
// small budget, else 0.
int basin_hops(const CycleSolveSettings& s);

// The smoothing continuation of a composition under the fast budget when presmoothing_m is unset:
// 3 m, then 1 m, then the pipeline's 0.1 m stage.
inline const std::vector<double> kFastCompositionPresmoothing = {3.0, 1.0};

// The smoothing continuation a run takes: presmoothing_m if set (empty: off), else
// kFastCompositionPresmoothing for a composition under the fast budget, kScreenedComposition's
// under the screened budget, else none.
std::vector<double> presmoothing(const CycleSolveSettings& s);

// The screened budget: the fast budget's short global phase (without its rescue), then a screened
// start (40 random manoeuvres besides the global phase's cycle, each solved on the 10 m smoothed
// wind on 50 RK4 steps; a manoeuvre that would need the SQP's restoration phase drops out), the
// 10 m, 3 m, 1 m continuation from the best with warm starts after the first converged stage
// (ClosedCycleNlpOptions::warm_continuation), and no basin hops. Measured
// (docs/closed_cycle_solvers.md "Measured"): within 1 % of the best known on 10 of 10 seeds on S1
// and S2, from the scenarios' guesses and from random guesses. Fewer screens keep S1's quality but
// not S2's (docs/closed_cycle_solvers.md "Where the screened composition's time goes").
//
// Each screening solve stops after screening_max_iterations (a capped screen ranks after the
// converged ones: the screens that lead to the best cycles converge in 25-60 iterations, the
// others take up to 220), and the sparse SQP (the local solver of hybrid+sqp) takes
// degenerate_hessian_iterations = 1 (SparseSqpOptions: one factorization per iteration instead of
// two on these non-convex NLPs). Together they cut S1's CPU time by about 45 % (S2's by 5 %) at the
// same quality (docs/closed_cycle_solvers.md "Where the screened composition's time goes").
// Screens are pruned at their 15th iteration when their gain there is below 80 % of the best
// converged screen's (ClosedCycleNlpOptions::screening_prune_iteration; S1: about a third of the
// screening's CPU time, the same cycles on seeds 1-20), and the global phase runs alongside the
// screens (solve_closed_cycle_composed).
struct ScreenedComposition {
  std::vector<double> presmoothing_m;
  int screening_starts;
  int screening_steps;
  bool screening_restoration;    // ClosedCycleNlpOptions::screening_restoration
  int screening_max_iterations;  // ClosedCycleNlpOptions::screening_max_iterations
  int screening_prune_iteration;    // ClosedCycleNlpOptions::screening_prune_iteration
  double screening_prune_fraction;  // ClosedCycleNlpOptions::screening_prune_fraction
  int basin_hops;
  bool warm_continuation;             // ClosedCycleNlpOptions::warm_continuation
  int degenerate_hessian_iterations;  // SparseSqpOptions::degenerate_hessian_iterations
};
inline const ScreenedComposition kScreenedComposition = {
    {10.0, 3.0, 1.0}, 40, 50, false, 40, 15, 0.8, 0, true, 1};

// The screened starts a run takes: screening_starts if set, else kScreenedComposition's for a
// composition under the screened budget, else none.
int screening_starts(const CycleSolveSettings& s);
// The RK4 steps of the screening solves: screening_steps if set, else kScreenedComposition's for
// a composition under the screened budget, else 0 (the scenario's).
int screening_steps(const CycleSolveSettings& s);
// Whether the screening solves may run the SQP's restoration phase: not for a composition under
// the screened budget (kScreenedComposition), else yes.
bool screening_restoration(const CycleSolveSettings& s);
// The iteration cap of each screening solve: kScreenedComposition's for a composition under the
// screened budget, else -1 (none).
int screening_max_iterations(const CycleSolveSettings& s);
// The pruning of the screening solves (ClosedCycleNlpOptions::screening_prune_iteration and
// screening_prune_fraction): kScreenedComposition's for a composition under the screened budget,
// else off (-1).
int screening_prune_iteration(const CycleSolveSettings& s);
double screening_prune_fraction(const CycleSolveSettings& s);
// Whether the stages of a local solve start warm from a converged stage: for a composition under
// the screened budget (kScreenedComposition), else no.
bool warm_continuation(const CycleSolveSettings& s);

// The box pipeline's options of a run (the global phase's for a composition): the method's
// defaults adjusted by the budget.
ClosedCycleSolveOptions make_solve_options(const CycleSolveSettings& settings);

// One start of a multi-start.
struct StartOutcome {
  std::uint64_t seed = 0;
  std::string guess;  // "default", "random", "manoeuvre" or the warm_start_label
  std::string status;
  bool feasible = false;
  double altitude_gain_m = 0.0;
  double max_closure_ratio = 0.0;
  double wall_time_s = 0.0;
  // Stopped by a per-start cap: it ran max_time_s or longer, or its status or one of its stages'
  // is TIME_LIMIT_REACHED, or BUDGET_EXHAUSTED with max_iterations set, or Ipopt reports its
  // time or (with max_iterations) iteration limit.
  bool stopped_by_cap = false;
};

struct CycleSolveRun {
  Scenario scenario;
  ScenarioProblem problem;
  ClosedCycleSolveResult result;  // the kept start; counts, iterations and time summed over all
  Trajectory trajectory;          // solution re-simulated on the exact model
  WindField exact_wind;           // the scenario's wind without smoothing
  std::vector<StartOutcome> starts;
  int best_start = 0;
  std::string transcription;  // NLP backends: "multiple-shooting" / "single-shooting"; else ""
  // With a warm start: why the kept result is the warm start's cycle (the first start's solve ended
  // unusable, or on an infeasible cycle, or on a lower gain; its status is then STALLED), e.g.
  // "the solve ended INFEASIBLE"; empty if the solve's own result stands.
  std::string kept_guess;
};

// Whether the basin-hopping, smoothing and screening settings apply to `solver` (an NLP backend or
// a composition).
bool takes_basin_hops(const std::string& solver);

// For a box solver (no NLP backend, no composition), the first of the settings that apply only to
// NLP backends and compositions that is in use ("hops", "hop_batch", "presmoothing_m",
// "screening_starts"); nullptr if none (or for an NLP backend or composition).
const char* box_solver_misapplied_setting(const CycleSolveSettings& settings);

// Every non-composition name a scenario solve takes: closed_cycle_method_names() and the NLP
// backends of backends::solver_names().
std::vector<std::string> cycle_solver_names();
// Whether `name` is one of cycle_solver_names() or a composition.
bool is_cycle_solver_name(const std::string& name);

// Receives the progress of a scenario solve's starts. start_began(k, n) is called before start k
// of n (0-based) and returns the callback that start's iteration records go to (may be empty);
// start_ended(k) after it. With concurrent starts the calls come from several threads at once.
class CycleSolveObserver {
 public:
  virtual ~CycleSolveObserver() = default;
  virtual ProgressCallback start_began(int start, int starts) { return {}; }
  virtual void start_ended(int start) {}
};

// Solves a closed-cycle scenario settings.starts times (multi-start; start k uses seed + k, the
// first from settings.guess or the warm start, the next ones from the further warm starts, the
// others random guesses, or random manoeuvres with kManoeuvre) and keeps the best feasible start
// (else the one closest to closure; the earlier on a tie). Starts run side by side when the NLP
// backend can solve concurrently and settings.threads != 1 (each on one thread; the result is then
// the one-thread result and wall_time_s the elapsed time). Counts, iterations and times are summed
// over the starts. The kept cycle is re-simulated on the exact model (CycleSolveRun::trajectory).
// Throws std::invalid_argument for a scenario that is not a closed cycle, a solver name that is
// neither a method, an NLP backend nor a composition, settings out of range
// (check_cycle_solve_settings) or a warm start (first or further) of the wrong size;
// std::runtime_error if the solver rejects its options.
CycleSolveRun solve_scenario_cycle(const Scenario& scenario, const CycleSolveSettings& settings,
                                   CycleSolveObserver* observer = nullptr);

// Throws std::invalid_argument naming the field (e.g. "starts must be >= 1, got 0") unless:
// threads >= 0, starts >= 1, max_time_s > 0 (or +inf), hops >= 0, hop_size in (0, 1],
// hop_batch >= 1, max_iterations >= 1 (NLP backends and compositions only), only_start in
// [0, starts), further_warm_starts only with a warm_start and fewer than starts, presmoothing
// widths finite, strictly decreasing and above the pipeline's stage width, screening_starts and
// screening_steps >= 0; the basin-hopping and screening settings only with an NLP backend or a
// composition, the fast and screened budgets only with a composition, and a screened start only
// with a smoothing continuation.
void check_cycle_solve_settings(const CycleSolveSettings& settings);

}  // namespace updraft
