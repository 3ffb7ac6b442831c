#pragma once
// The flags that mean the same in every subcommand that takes them (docs/usage.md):
//   --threads N       threads, 0 = all cores
//   --seed N          the first random seed (an integer >= 0)
//   --seeds N         runs with the seeds seed..seed+N-1
//   --set key=value   changes a value of the loaded scenario (glider.mass_kg, wind.0.peak_mps,
//                     thermal.strength_mps, gradient.w_max_mps, ...)
//   --plot/--no-plot  render the figures into the output folder (default: no)
//   --out DIR         the output folder (default: a name unique to the run's settings)
//   --option BACKEND.NAME=VALUE   a native option of an NLP backend (repeatable): ipopt.tol=1e-9,
//                     ipopt.max_iter=200, ipopt.linear_solver=mumps, nlopt.xtol_rel=1e-8,
//                     sqp.max_iterations=50 (updraft/solvers/backend_options.hpp)
//   --quiet/--verbose (progress.hpp); --verbose also prints one line per solver iteration

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "updraft/control/mpc.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/solvers/backend_options.hpp"
#include "updraft/solvers/solver.hpp"

namespace updraft::cli {

// --threads N (0 = all cores) into `threads`, whose value is the default; `what` says what the
// threads do. The command checks N with check_core_count("--threads", N).
CLI::Option* add_threads_flag(CLI::App& cmd, int& threads, const std::string& what);
// The number of threads `threads` asks for: itself, or the number of cores for 0.
int resolved_threads(int threads);
// --workers N (0 = all cores) into `workers`, the number of processes that run a command's solves
// (the starts of solve, the cases of sweep); `help` says what they run and the default. The command
// checks N with check_core_count("--workers", N).
CLI::Option* add_workers_flag(CLI::App& cmd, int& workers, const std::string& help);
// Refuses a --threads / --workers count below 0 (0 = all cores) with a UsageError naming `flag`
// and the value ("--workers must be >= 0 (0 = all cores), got -1").
void check_core_count(const std::string& flag, int count);

// --seed N into `seed` (parsed by parse_seed, solve_common.hpp), shown as N.
CLI::Option* add_seed_flag(CLI::App& cmd, std::string& seed, const std::string& help);
// --seeds N (N >= 1) into `seeds`.
CLI::Option* add_seeds_flag(CLI::App& cmd, int& seeds, const std::string& help);

// --set key=value (repeatable) into `settings`.
CLI::Option* add_set_flag(CLI::App& cmd, std::vector<std::string>& settings);
// `plant` with every "key=value" of `settings` applied in turn (control::apply_plant_setting's
// keys, the thermal's drift too); `flag` names the flag in errors (UsageError).
void apply_plant_settings(control::PlantModel& plant, const std::vector<std::string>& settings,
                          const std::string& flag);
// `scenario` with every "key=value" of `settings` applied in turn to its glider and wind (the keys
// of control::apply_plant_setting); `flag` names the flag in errors (UsageError). A closed cycle
// whose glider or wind changes keeps its initial guess, and its guess_note says so.
void apply_scenario_settings(Scenario& scenario, const std::vector<std::string>& settings,
                             const std::string& flag = "--set");

// --option BACKEND.NAME=VALUE (repeatable) into `options`.
CLI::Option* add_backend_option_flag(CLI::App& cmd, std::vector<std::string>& options);
// The --option values parsed and checked against their backends (backends::parse_backend_options);
// throws UsageError "--option ipopt.foo=1: unknown ipopt option 'foo'" (exit 2).
std::vector<backends::BackendOption> parse_backend_option_flags(
    const std::vector<std::string>& options);
// Under --verbose, prints format_iteration(record) on stderr (one line per solver iteration).
void print_iteration(const IterationRecord& record);
// The records as the "iteration_log" array of result.json and reference.json (thin_history'd to kMaxHistoryRecords): each
// {"phase", "iteration", "objective", "inf_pr", "inf_du", "step", "regularization",
// "cost_evals", "grad_evals", "elapsed_s"}, null where a backend does not know a value.
nlohmann::ordered_json iterations_json(const std::vector<IterationRecord>& history);

// --plot / --no-plot into `plot` (default false).
CLI::Option* add_plot_flags(CLI::App& cmd, bool& plot);

// --out DIR into `out`; `default_help` describes the default folder.
CLI::Option* add_out_flag(CLI::App& cmd, std::string& out, const std::string& default_help);

}  // namespace updraft::cli
