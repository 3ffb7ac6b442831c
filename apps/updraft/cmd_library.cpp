// updraft library SWEEP_DIR
// Builds the trajectory library of a sweep folder (studies/trajectory_library.hpp,
// docs/trajectory_library.md): SWEEP_DIR/library/index.json and one SWEEP_DIR/library/<case>.json
// per feasible case of SWEEP_DIR/sweep.json, written whole or not at all. `solve ... --guess
// library:SWEEP_DIR` then warm-starts from its nearest cases.

#include <fmt/core.h>

#include <memory>

#include "command.hpp"
#include "updraft/studies/trajectory_library.hpp"

namespace updraft::cli {

namespace {

int build(const std::string& dir) {
  studies::TrajectoryLibrary lib;
  try {
    lib = studies::build_library(dir);
  } catch (const studies::LibraryError& e) {
    throw UsageError(e.what());
  }
  std::string params;
  for (std::size_t i = 0; i < lib.parameter_names.size(); ++i) {
    params += fmt::format("{}{} (scale {:.4g})", i == 0 ? "" : ", ", lib.parameter_names[i],
                          lib.scales[i]);
  }
  fmt::print("{}: {} feasible cases of {} solved by {}, over {}\n", lib.dir, lib.cases.size(),
             lib.base, lib.solver, params);
  fmt::print("  wrote {}/index.json and one <case>.json per case\n", lib.dir);
  return kExitOk;
}

}  // namespace

void add_library_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "library", "Build the trajectory library of a sweep folder (for solve --guess library:DIR)");
  cmd->footer(
      "Reads DIR/sweep.json and each feasible case's result.json; writes DIR/library/index.json "
      "and DIR/library/<case>.json (docs/trajectory_library.md). Exit 2 on a missing or "
      "malformed sweep.");
  auto dir = std::make_shared<std::string>();
  cmd->add_option("dir", *dir, "The sweep folder (holding sweep.json and cases/)")->required();
  cmd->callback([&run, dir] { run = [dir] { return build(*dir); }; });
}

}  // namespace updraft::cli
