// updraft show ID|FILE [--set KEY=VALUE ...]: print every resolved parameter of a scenario (SI
// units), after the --set changes.

#include <fmt/core.h>

#include "command.hpp"
#include "common_flags.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft::cli {

void add_show_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand("show", "Print a scenario's resolved parameters (SI units)");
  struct ShowFlags {
    std::string scenario;
    std::vector<std::string> settings;
  };
  auto f = std::make_shared<ShowFlags>();
  cmd->add_option("scenario", f->scenario, "Builtin id (S1, S2, M1, M2, M3) or a scenario file")
      ->required();
  add_set_flag(*cmd, f->settings);
  cmd->callback([&run, f] {
    run = [f] {
      Scenario scenario = load_scenario(f->scenario);
      apply_scenario_settings(scenario, f->settings);
      fmt::print("{}", describe(scenario));
      return kExitOk;
    };
  });
}

}  // namespace updraft::cli
