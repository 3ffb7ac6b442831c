#pragma once
// Shared by `updraft solve` and `updraft bench`: flag parsing (solver names, seeds, guesses,
// budgets), one closed-cycle solve of a scenario with a progress line on stderr, the exact-model
// re-simulation of its solution and the result.json document.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "updraft/core/transcription.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/solvers/closed_cycle_solve.hpp"

namespace updraft::cli {

// Budgets: "default" (ClosedCycleSolveOptions(method): the seed's settings for pso, ds and
// hybrid, the project's tuned ones for ds-lbfgs and hybrid-lbfgs, about 2 s), "thorough" (the
// box solvers' DS stages run close to convergence: continuation 4000, exact polish 2000, hybrid
// polish 6000 iterations, L-BFGS memory 40; 20-50 s; measured hybrid-lbfgs S1 20.412 m vs
// 18.69 m by default, S2 30.83 m vs 28.44 m, docs/closed_cycle_solvers.md; the NLP backends are
// unchanged)
// or "small" (a few dozen iterations per stage, for smoke tests; the result is a poor, usually
// infeasible cycle). "fast" and "screened" are for compositions (global+local): see
// kFastCompositionPresmoothing and kScreenedComposition below.
enum class SolveBudget { kDefault, kThorough, kSmall, kFast, kScreened };

// Is `budget` one of the compositions' budgets (fast, screened): a short global phase whose
// cycle only starts the local solver?
bool is_composition_budget(SolveBudget budget);

struct SolveSettings {
  std::string solver = "hybrid";
  std::uint64_t seed = 1;
  CycleGuessKind guess = CycleGuessKind::kDefault;
  // Non-empty: the first start's guess is the "solution" of this result.json (of an earlier
  // `updraft solve`) instead of the scenario's guess; guess is then kDefault. That start keeps the
  // guess itself if it is a feasible cycle better than the solve's result (or the solve ended
  // unusable or infeasible), so a warm start never ends below its guess; it is then reported
  // STALLED and SolveRun::kept_guess says why.
  std::string guess_file;
  // Threads (0 = every core). One start: the PSO particles' and the multiple-shooting
  // derivatives' threads. Several starts with sqp (alone or as a composition's local solver):
  // that many starts solved side by side, each on one thread (the result is the one-thread
  // result; the reported wall time is then the elapsed time, not the sum of the starts').
  int threads = 1;
  SolveBudget budget = SolveBudget::kDefault;
  double max_time_s = std::numeric_limits<double>::infinity();  // per start
  // Multi-start: start k = 0..starts-1 uses seed + k; with guess = kDefault start 0 is the
  // scenario's guess (or guess_file's solution) and the others random guesses; with kRandom all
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
};

// Basin hops of a composition (hybrid+sqp, ...) when --hops is not given, in every budget but
// small. Which neighbouring optimum the local solver reaches from the global phase's cycle
// depends on rounding: under --budget fast on S1, 20.42, 20.35, 20.07 or 19.22 m by the CPU's
// vector width or the number of HS blocks, and two hops in a row without improvement reached
// 20.4227 m from every one of ten such starts (docs/closed_cycle_solvers.md, session 11); under
// the default budget, since the fixed-size RK4 kernels of session 14, the SQP fails from HS's
// cycle without hops (19.888 m from the guess) and reaches 20.4227 m in the first hop.
inline constexpr int kCompositionHops = 2;

// The basin hops a run takes: --hops if given, else kCompositionHops for a composition outside
// --budget small, else 0.
int basin_hops(const SolveSettings& s);

// The smoothing continuation of a composition under --budget fast when --presmooth is not given:
// 3 m, then 1 m, then the pipeline's 0.1 m stage. Measured on 30 seeds of S2's fast hybrid+sqp
// (docs/closed_cycle_solvers.md "Session 17", one window): median gain 29.37 -> 30.32 m, within
// 1 % of the best known 1 -> 8 of 30, median time 4.75 -> 2.43 s; S1 10/10 at 20.423 m as before.
inline const std::vector<double> kFastCompositionPresmoothing = {3.0, 1.0};

// The smoothing continuation a run takes: --presmooth if given ("none": off), else
// kFastCompositionPresmoothing for a composition under --budget fast, kScreenedComposition's under
// --budget screened, else none.
std::vector<double> presmoothing(const SolveSettings& s);

// --budget screened: the fast budget's short global phase (without its rescue), then a screened
// start (40 random manoeuvres besides the global phase's cycle, each solved on the 10 m smoothed
// wind on 50 RK4 steps; a manoeuvre that would need the SQP's restoration phase drops out), the
// 10 m, 3 m, 1 m continuation from the best with warm starts after the first converged stage
// (ClosedCycleNlpOptions::warm_continuation), and no basin hops. Measured
// (docs/closed_cycle_solvers.md "Measured"): within 1 % of the best known on 10 of 10 seeds on S1
// and S2, from the scenarios' guesses and from random guesses. Fewer screens keep S1's quality but
// not S2's (docs/closed_cycle_solvers.md "Where the screened composition's time goes").
struct ScreenedComposition {
  std::vector<double> presmoothing_m;
  int screening_starts;
  int screening_steps;
  bool screening_restoration;  // ClosedCycleNlpOptions::screening_restoration
  int basin_hops;
  bool warm_continuation;  // ClosedCycleNlpOptions::warm_continuation
};
inline const ScreenedComposition kScreenedComposition = {{10.0, 3.0, 1.0}, 40, 50, false, 0, true};

// The screened starts a run takes: --screen if given, else kScreenedComposition's for a
// composition under --budget screened, else none.
int screening_starts(const SolveSettings& s);
// The RK4 steps of the screening solves: --screen-steps if given, else kScreenedComposition's for
// a composition under --budget screened, else 0 (the scenario's).
int screening_steps(const SolveSettings& s);
// Whether the screening solves may run the SQP's restoration phase: not for a composition under
// --budget screened (kScreenedComposition), else yes.
bool screening_restoration(const SolveSettings& s);
// Whether the stages of a local solve start warm from a converged stage: for a composition under
// --budget screened (kScreenedComposition), else no.
bool warm_continuation(const SolveSettings& s);

// The flags `solve` and `bench` share, as typed: --guess (default, random, manoeuvre or the path of
// a result.json), --budget, --threads, --starts, --max-time.
struct SharedSolveFlags {
  std::string guess = "default";
  std::string budget = "default";
  int threads = 1;
  int starts = 1;
  double max_time_s = std::numeric_limits<double>::infinity();
  int hops = 0;
  double hop_size = 0.01;
  int hop_batch = 1;
  std::string presmooth;  // --presmooth: widths (m) or "none"; empty = not given
  int screen = 0;         // --screen
  int screen_steps = 0;   // --screen-steps
  const CLI::Option* screen_option = nullptr;        // set by add_to: whether --screen was given
  const CLI::Option* screen_steps_option = nullptr;  // ... and --screen-steps
  const CLI::Option* hops_option = nullptr;          // set by add_to: whether --hops was given
  const CLI::Option* max_time_option = nullptr;      // ... --max-time
  const CLI::Option* presmooth_option = nullptr;     // ... --presmooth

  // Registers these options on `cmd`; `starts_help` describes --starts for that command.
  void add_to(CLI::App& cmd, const std::string& starts_help);
  // A SolveSettings with these fields parsed and checked (UsageError naming the flag); solver and
  // seed keep their defaults.
  SolveSettings settings() const;
};

// Every solver `solve` and `bench` accept: the closed-cycle methods "pso", "ds", "ds-lbfgs",
// "hybrid", "hybrid-lbfgs" (solve_closed_cycle; closed_cycle_method_names: pso, ds and hybrid are
// the seed's methods, the -lbfgs ones the project's variants), "ipopt", "sqp" and
// "nlopt:<algorithm>" (solve_closed_cycle_nlp); besides these, any composition
// "<method>+<NLP backend>" (solve_closed_cycle_composed), e.g. "hybrid+sqp", whose global phase
// is composition_global_method(method) (hybrid+sqp runs hybrid-lbfgs, then the SQP).
std::vector<std::string> cycle_solver_names();
// Throws UsageError naming the flag `what` for a name that is neither in cycle_solver_names() nor
// a composition.
void check_solver_name(const std::string& name, const std::string& what);
// A decimal integer in [0, 2^64); throws UsageError naming `what` for anything else (sign, junk,
// overflow).
std::uint64_t parse_seed(const std::string& text, const std::string& what);
CycleGuessKind parse_guess(const std::string& text, const std::string& what);
// "default", "random", "manoeuvre" or the guess file's path, as recorded in result.json's "guess".
std::string guess_label(const SolveSettings& settings);
// The "solution" array of the result.json at `path` (written by `updraft solve`) as a starting
// point for `problem`: exactly the problem's number of decision variables, all finite, each within
// its bound (values outside by at most 1e-6 of the bound width, at least 1e-6, are clipped onto
// it). Only the size is compared, not the scenario id, so a result of a variant of the scenario
// (same controls) is accepted. Throws UsageError naming the file and what is wrong.
Vector read_guess_file(const std::string& path, const ScenarioProblem& problem);
SolveBudget parse_budget(const std::string& text, const std::string& what);
std::string to_string(SolveBudget budget);
// Checks threads >= 0, starts >= 1, max_time_s > 0 (finite or +inf, the default: no limit; a
// --max-time given must be finite: SharedSolveFlags::settings), hops >= 0 and hop_size in
// (0, 1]; throws UsageError.
void check_settings(const SolveSettings& settings);
// Splits "a,b,c" (no empty items); throws UsageError naming `what`.
std::vector<std::string> split_list(const std::string& text, const std::string& what);

// Fails early (UsageError) if `dir` exists and is not a directory, so that a long run does not
// end in an unwritable output.
void check_output_dir(const std::string& dir, const std::string& what);

ClosedCycleSolveOptions make_solve_options(const SolveSettings& settings);

// One start of a multi-start.
struct StartOutcome {
  std::uint64_t seed = 0;
  std::string guess;  // "default", "random", "manoeuvre" or the guess file
  std::string status;
  bool feasible = false;
  double altitude_gain_m = 0.0;
  double max_closure_ratio = 0.0;
  double wall_time_s = 0.0;
};

struct SolveRun {
  Scenario scenario;
  ScenarioProblem problem;
  ClosedCycleSolveResult result;  // the kept start; counts, iterations and time summed over all
  Trajectory trajectory;          // solution re-simulated on the exact model
  WindField exact_wind;           // the scenario's wind without smoothing
  std::vector<StartOutcome> starts;
  int best_start = 0;
  std::string transcription;  // NLP backends: "multiple-shooting" / "single-shooting"; else ""
  // --guess FILE: why the kept result is the guess file's cycle (the first start's solve ended
  // unusable, or on an infeasible cycle, or on a lower gain; its status is then STALLED), e.g.
  // "the solve ended INFEASIBLE"; empty if the solve's own result stands.
  std::string kept_guess;
};

// Whether settings.hops applies to `solver` (an NLP backend or a composition).
bool takes_basin_hops(const std::string& solver);

// Solves a closed-cycle scenario (UsageError for a receding-horizon one), settings.starts times
// (multi-start) with the box pipeline, for "ipopt" / "sqp" / "nlopt:*" the NLP pipeline, or for
// "<global>+<local>" the composition of the two. While the
// solve runs longer than a second, a progress line goes to stderr (every 0.5 s on a terminal,
// rewritten in place; every 5 s otherwise) prefixed by `label`. Throws NumericalError if the
// re-simulated solution is not finite.
SolveRun run_solve(const Scenario& scenario, const SolveSettings& settings,
                   const std::string& label);

// result.json: scenario, solver, seed, status, feasible, altitude gain, closure, counts, ...
nlohmann::ordered_json result_json(const SolveRun& run, const SolveSettings& settings);

// A JSON number, or null if not finite.
nlohmann::ordered_json number_or_null(double value);

}  // namespace updraft::cli
