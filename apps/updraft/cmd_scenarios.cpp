// updraft scenarios: list the builtin scenarios.

#include <fmt/core.h>

#include "command.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft::cli {

void add_scenarios_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand("scenarios", "List the builtin scenarios (id, kind, summary)");
  cmd->callback([&run] {
    run = [] {
      for (const std::string& id : builtin_scenario_ids()) {
        const Scenario s = load_scenario(id);
        fmt::print("{:<4} {:<17} {}\n", s.id, to_string(s.kind), s.description);
      }
      return kExitOk;
    };
  });
}

}  // namespace updraft::cli
