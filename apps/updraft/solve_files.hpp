#pragma once
// The output set of `updraft solve`: DIR/trajectory.csv and DIR/result.json, written for every
// solve that ran, whatever its outcome.
//
// - A re-simulated cycle that is finite: both files.
// - A cycle whose re-simulation diverges (a non-finite state): result.json only, with the status,
//   "trajectory_finite": false and "diverged" saying where; the caller exits 1.
// - A solve stopped by SIGINT / SIGTERM (interrupt.hpp): both files of the best cycle so far,
//   result.json with "interrupted": "SIGINT" (or "SIGTERM").
// - A solve that threw: solve_error_json, a result.json with status "ERROR" and the message.

#include <nlohmann/json.hpp>
#include <string>

#include "solve_common.hpp"

namespace updraft::cli {

struct SolveFiles {
  std::vector<std::string> written;  // the names, in order ("trajectory.csv", "result.json")
  std::string divergence;            // where the re-simulated cycle diverged; empty if it did not
};

// Writes the set into `out` (OutputTransaction: all or nothing). `result` is result_json(run, ...).
SolveFiles write_solve_files(const std::string& out, const SolveRun& run,
                             nlohmann::ordered_json result);

// result.json of a solve that threw `message` mid-way: scenario, solver, seed, guess, budget,
// status "ERROR", usable and feasible false, the message.
nlohmann::ordered_json solve_error_json(const Scenario& scenario, const SolveSettings& settings,
                                        const std::string& message);

}  // namespace updraft::cli
