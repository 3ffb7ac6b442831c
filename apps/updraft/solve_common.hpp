#pragma once
// Shared by `updraft solve` and `updraft bench`: flag parsing (solver names, seeds, guesses,
// budgets), one closed-cycle solve of a scenario with a progress line on stderr, the exact-model
// re-simulation of its solution and the result.json document.

#include <CLI/CLI.hpp>
#include <array>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "output_folder.hpp"
#include "updraft/core/transcription.hpp"
#include "updraft/cycles/closed_cycle_solve.hpp"
#include "updraft/cycles/scenario_solve.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/studies/bench.hpp"

namespace updraft::cli {

// A scenario solve as the command line states it: the library's settings, and the path of the
// result.json whose "solution" is the warm start, or "library:DIR" for a warm start from the
// trajectory library in DIR (studies/trajectory_library.hpp) ("" = none).
struct SolveSettings : CycleSolveSettings {
  std::string guess_file;
  int library_neighbours = 4;  // --neighbours: the nearest library cases a library: guess uses
  // --library-starts: with a library: guess, the first that many starts begin from the
  // best-ranked distinct candidates (studies::LibraryWarmStart::ranking: the nearest cases and
  // their blend evaluated on the problem), the later starts from random guesses; the multi-start
  // keeps the best. In [1, library_neighbours + 1] and at most starts.
  int library_starts = 1;
};

// Throws UsageError unless library_starts is 1, or in [1, library_neighbours + 1] with a
// library: guess and at most starts.
void check_library_starts(const SolveSettings& settings);

// The prefix of a --guess that names a trajectory library: "library:DIR".
inline constexpr const char* kLibraryGuessPrefix = "library:";
// Whether `guess` is "library:DIR".
bool is_library_guess(const std::string& guess);

// A solve's run, and with a library: guess the warm start's record (result.json's
// "library_guess": the library, the query, the cases used with their distances and weights, every
// candidate's evaluation, the best-evaluated one, the candidates the starts began from in rank
// order ("started") and "chosen": the one the kept start began from, null when a random start
// won; null otherwise).
struct SolveRun : CycleSolveRun {
  nlohmann::ordered_json library_guess;
};

// The flags `solve` and `bench` share, as typed: --guess (default, random, manoeuvre or the path of
// a result.json), --budget, --threads, --starts, --max-time.
struct SharedSolveFlags {
  std::string guess = "default";
  std::string budget = "default";  // used only if --budget is given
  int threads = 1;
  int starts = 1;
  double max_time_s = std::numeric_limits<double>::infinity();
  int hops = 0;
  double hop_size = 0.01;
  int hop_batch = 1;
  std::string presmooth;  // --presmooth: widths (m) or "none"; empty = not given
  int screen = 0;         // --screen
  int screen_steps = 0;   // --screen-steps
  std::vector<std::string> backend_options;  // --option BACKEND.NAME=VALUE (repeatable)
  const CLI::Option* screen_option = nullptr;        // set by add_to: whether --screen was given
  const CLI::Option* screen_steps_option = nullptr;  // ... and --screen-steps
  const CLI::Option* hops_option = nullptr;          // set by add_to: whether --hops was given
  const CLI::Option* max_time_option = nullptr;      // ... --max-time
  const CLI::Option* presmooth_option = nullptr;     // ... --presmooth
  const CLI::Option* budget_option = nullptr;        // ... --budget

  // Registers these options on `cmd`; `starts_help` describes --starts for that command.
  void add_to(CLI::App& cmd, const std::string& starts_help);
  // A SolveSettings with these fields parsed and checked (UsageError naming the flag); solver and
  // seed keep their defaults. Without --budget the budget is screened if `composition` (the
  // solver, or one of bench's, is a composition such as hybrid+sqp), else default.
  SolveSettings settings(bool composition) const;
};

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
// The text of a --guess file: a regular file of at most kMaxInputFileBytes; UsageError
// "--guess PATH: ..." otherwise.
std::string read_guess_text(const std::string& path);
SolveBudget parse_budget(const std::string& text, const std::string& what);
// Checks threads >= 0, starts >= 1, max_time_s > 0 (finite or +inf, the default: no limit; a
// --max-time given must be finite: SharedSolveFlags::settings), hops >= 0 and hop_size in
// (0, 1]; throws UsageError.
void check_settings(const SolveSettings& settings);
// Splits "a,b,c" (no empty items); throws UsageError naming `what`.
std::vector<std::string> split_list(const std::string& text, const std::string& what);

// solve_scenario_cycle with the flags' checks (UsageError naming the flag; also for a
// receding-horizon scenario) and the guess file read. While the solve runs longer than a second,
// a progress line goes to stderr (every 0.5 s on a terminal, rewritten in place; every 5 s
// otherwise) prefixed by `label`. The solve stops early, with the best so far, once a stop is
// requested (SIGINT, SIGTERM: interrupt.hpp). The re-simulated trajectory may be non-finite (a
// diverging cycle): write_solve_files (solve_files.hpp) reports it. Throws NumericalError if the
// solver rejected its options or the solve threw.
SolveRun run_solve(const Scenario& scenario, const SolveSettings& settings,
                   const std::string& label);
// run_solve's checks (UsageError naming the flag) and the guess file read, without the solve:
// the settings solve_scenario_cycle gets.
CycleSolveSettings checked_solve_settings(const Scenario& scenario, const SolveSettings& settings,
                                          nlohmann::ordered_json* library_guess_out = nullptr);

// result.json: scenario, solver, seed, status, feasible, altitude gain, closure, counts, ...
nlohmann::ordered_json result_json(const SolveRun& run, const SolveSettings& settings);
// The closure residuals {x_m, y_m, V_mps, gamma_rad, psi_rad} (null where not finite).
nlohmann::ordered_json closure_json(const std::array<double, 5>& closure);
// The feasibility verdict's fields of result.json (gain, tf, climb rate, closure, airspeed range,
// bounds_held, bound_violations, control_extremes) of `cycle`, set in `j`.
void add_cycle_verdict_json(const CycleAnalysis& cycle, nlohmann::ordered_json& j);
// The fields of result.json that name the run, set in `j` in this order: scenario, source (the
// scenario's), solver, seed and guess (settings').
void add_run_identity_json(const Scenario& scenario, const SolveSettings& settings,
                           nlohmann::ordered_json& j);
// The solver's outcome and the cycle's verdict, set in `j` in this order: status, usable, feasible,
// violation, message (of `solve`), then add_cycle_verdict_json(cycle, j).
void add_solve_outcome_json(const SolverResult& solve, const CycleAnalysis& cycle,
                            nlohmann::ordered_json& j);
// result.json's "reintegrated" object: the integrator, `control` (how the control is held between
// the nodes; left out when empty), ok, altitude_gain_m, closure, max_closure_ratio, closes (ok and
// a closure ratio <= 1) and steps of `re`.
nlohmann::ordered_json reintegrated_json(const CycleReintegration& re, const std::string& control);

// The summary's gain and closure lines ("  altitude gain ... m in tf = ...", "  closure: ..."),
// the first ending in gain_suffix; nothing for a cycle that diverged (`diverged`: the error line
// that follows says where), so that no NaN figure is printed.
void print_gain_and_closure(bool diverged, double gain_m, double tf_s, double climb_rate_mps,
                            const std::array<double, 5>& closure, double max_closure_ratio,
                            const std::string& gain_suffix = "");

using studies::number_or_null;  // a JSON number, or null if not finite

}  // namespace updraft::cli
