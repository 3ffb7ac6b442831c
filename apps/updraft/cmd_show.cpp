// updraft show ID|FILE: print every resolved parameter of a scenario (SI units).

#include <fmt/core.h>

#include "command.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft::cli {

void add_show_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand("show", "Print a scenario's resolved parameters (SI units)");
  auto scenario = std::make_shared<std::string>();
  cmd->add_option("scenario", *scenario, "Builtin id (S1, S2, M1, M2, M3) or a scenario file")
      ->required();
  cmd->callback([&run, scenario] {
    run = [scenario] {
      fmt::print("{}", describe(load_scenario(*scenario)));
      return kExitOk;
    };
  });
}

}  // namespace updraft::cli
