#pragma once
// `updraft solve --starts N --workers W` (or under mpirun): every start of the multi-start runs as
// a child `updraft solve ... --start-index K` (this binary), on the task farm
// (updraft/parallel/task_farm.hpp), each writing its result.json and trajectory.csv into a
// hidden folder beside the output folder. The starts are then reduced exactly as the in-process
// multi-start reduces them (solve_scenario_cycle: the best usable feasible start by gain, else
// the usable one closest to closure, earlier starts winning ties), so the output set equals the
// single-process one but for the times and the fields that say how it ran ("workers",
// "elapsed_s", per start "worker_status" and "worker").

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "solve_common.hpp"

namespace updraft::cli {

struct WorkerSolve {
  nlohmann::ordered_json result;  // result.json, as result_json() of the in-process multi-start
  std::string trajectory_csv;     // the kept start's trajectory.csv; empty if it diverged
  int stopped_by_cap = 0;         // starts stopped by --max-time, --max-iterations or the farm
  bool interrupted = false;       // a stop request (SIGINT, SIGTERM) cancelled starts
};

// The arguments of a child solving one start: `solve SCENARIO` and every option given on `cmd`
// but --out, --workers, --start-index, --plot and the verbosity flags.
std::vector<std::string> start_arguments(const CLI::App& cmd, const std::string& scenario);

// Runs settings.starts starts as children on `workers` local worker processes (0 = all cores;
// under mpirun: one per rank) and reduces them. `arguments` from start_arguments; `out` the
// output folder (the children write beside it, in a hidden folder removed afterwards); `label`
// prefixes the progress line (starts done, best gain so far, starts stopped by a cap). A start
// past 2 x --max-time + 30 s is stopped by the farm and counted as stopped by its cap. Throws
// NumericalError when no start produced a result (each start's reason in the message), Interrupted
// when a stop request came before any start finished. On MPI ranks other than 0 it returns an
// empty result (the caller writes nothing).
WorkerSolve solve_starts_in_workers(const SolveSettings& settings,
                                    const std::vector<std::string>& arguments,
                                    const std::string& out, int workers, const std::string& label);

}  // namespace updraft::cli
