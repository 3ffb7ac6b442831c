// libFuzzer harness of the files `updraft plot DIR` reads (apps/updraft/input_files.cpp): the input
// is taken as DIR/trajectory.csv (parse_trajectory_csv), as DIR/plans.csv (parse_plans_csv, an
// mpc output's plans), as DIR/estimate.csv (parse_estimate_csv, an mpc --estimate output's
// thermal estimate) and as DIR/result.json or summary.json (describe_run_json, the figure
// titles).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "command.hpp"
#include "fuzz_check.hpp"
#include "input_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace updraft;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const cli::TrajectoryColumns c = cli::parse_trajectory_csv(text, "trajectory.csv");
    if (c.t.size() < 2 || c.x.size() != c.t.size() || c.wz.size() != c.t.size()) {
      fuzz::finding("parse_trajectory_csv returned ragged or short columns");
    }
  } catch (const cli::UsageError& e) {
    fuzz::check_one_line("UsageError", e);
  } catch (const std::exception& e) {
    fuzz::finding(std::string("parse_trajectory_csv threw a non-UsageError: ") + e.what());
  }
  try {
    for (const auto& row : cli::parse_plans_csv(text, "plans.csv"))
      for (double v : row)
        if (!std::isfinite(v)) fuzz::finding("parse_plans_csv returned a non-finite cell");
  } catch (const cli::UsageError& e) {
    fuzz::check_one_line("UsageError", e);
  } catch (const std::exception& e) {
    fuzz::finding(std::string("parse_plans_csv threw a non-UsageError: ") + e.what());
  }
  try {
    const auto rows = cli::parse_estimate_csv(text, "estimate.csv");
    if (rows.empty()) fuzz::finding("parse_estimate_csv returned no rows");
    for (const auto& row : rows)
      for (double v : row)
        if (!std::isfinite(v)) fuzz::finding("parse_estimate_csv returned a non-finite cell");
  } catch (const cli::UsageError& e) {
    fuzz::check_one_line("UsageError", e);
  } catch (const std::exception& e) {
    fuzz::finding(std::string("parse_estimate_csv threw a non-UsageError: ") + e.what());
  }
  try {
    const auto title = cli::describe_run_json(text);
    if (title && title->find('\n') != std::string::npos) {
      fuzz::finding("describe_run_json gave a title of more than one line");
    }
  } catch (const std::exception& e) {
    fuzz::finding(std::string("describe_run_json threw: ") + e.what());
  }
  return 0;
}
