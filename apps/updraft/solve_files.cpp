#include "solve_files.hpp"

#include <fmt/format.h>

#include <cmath>

#include "command.hpp"
#include "interrupt.hpp"
#include "output.hpp"
#include "trajectory_output.hpp"

namespace updraft::cli {

SolveFiles write_solve_files(const std::string& out, const SolveRun& run,
                             nlohmann::ordered_json result) {
  SolveFiles files;
  try {
    check_trajectory_finite(run.trajectory);
  } catch (const NumericalError& e) {
    files.divergence = e.what();
  }
  if (const int signal = interrupt_signal()) result["interrupted"] = signal_name(signal);
  result["trajectory_finite"] = files.divergence.empty();
  if (!files.divergence.empty()) result["diverged"] = files.divergence;
  // A non-finite solution vector (a broken backend) is written as nulls, which --guess refuses.
  nlohmann::ordered_json solution = nlohmann::ordered_json::array();
  for (const auto& v : result["solution"]) solution.push_back(number_or_null(v.get<double>()));
  result["solution"] = std::move(solution);
  files.written = files.divergence.empty()
                      ? std::vector<std::string>{"trajectory.csv", "result.json"}
                      : std::vector<std::string>{"result.json"};
  result["files"] = files.written;
  OutputTransaction set(out);
  if (files.divergence.empty()) {
    set.add("trajectory.csv", trajectory_csv(run.trajectory, run.exact_wind));
  }
  set.add("result.json", json_text(result));
  set.commit();
  return files;
}

nlohmann::ordered_json solve_error_json(const Scenario& scenario, const SolveSettings& settings,
                                        const std::string& message) {
  nlohmann::ordered_json j;
  add_run_identity_json(scenario, settings, j);
  j["budget"] = to_string(settings.budget);
  j["status"] = "ERROR";
  j["usable"] = false;
  j["feasible"] = false;
  j["message"] = message;
  j["files"] = {"result.json"};
  return j;
}

}  // namespace updraft::cli
