// updraft: command-line front end of the optimal-control toolkit for autonomous soaring.

#include <exception>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "command.hpp"
#include "interrupt.hpp"
#include "updraft/core/stop_request.hpp"
#include "updraft/problems/scenario.hpp"

#ifndef UPDRAFT_VERSION
#define UPDRAFT_VERSION "unknown"
#endif

namespace {

std::string one_line(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

int report(int code, const std::string& message) {
  std::cerr << "updraft: error: " << one_line(message) << "\n";
  return code;
}

// An interrupted run: "updraft: interrupted by SIGINT: <what completed>", exit 128 + signal.
int report_interrupt(const std::string& what) {
  const int signal = updraft::cli::interrupt_signal();
  std::cerr << "updraft: interrupted by " << updraft::cli::signal_name(signal) << ": "
            << one_line(what) << "\n";
  return updraft::cli::interrupt_exit_code(signal);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace updraft::cli;
  CLI::App app{"updraft: optimal soaring trajectories for a small autonomous glider", "updraft"};
  app.set_version_flag("--version", "updraft " UPDRAFT_VERSION);
  app.require_subcommand(1);
  app.fallthrough(false);

  Runner run;
  add_scenarios_command(app, run);
  add_show_command(app, run);
  add_simulate_command(app, run);
  add_mpc_command(app, run);
  add_sensitivity_command(app, run);
  add_solve_command(app, run);
  add_bench_command(app, run);
  add_plot_command(app, run);
  add_library_command(app, run);
  add_static_soar_command(app, run);
  add_trade_study_command(app, run);
  add_reference_command(app, run);
  add_sweep_command(app, run);

  // `updraft help [COMMAND]`: the same as `updraft [COMMAND] --help`.
  std::vector<std::string> help_args;
  if (argc >= 2 && std::string(argv[1]) == "help") {
    if (argc > 3) return report(kExitUsage, "help takes at most one command (see 'updraft help')");
    help_args = {argv[0]};
    if (argc == 3) help_args.emplace_back(argv[2]);
    help_args.emplace_back("--help");
  }
  std::vector<char*> help_argv;
  for (std::string& a : help_args) help_argv.push_back(a.data());
  if (!help_args.empty()) {
    argc = static_cast<int>(help_argv.size());
    argv = help_argv.data();
  }

  // CLI11 reports an unknown subcommand as "A subcommand is required"; name it instead.
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.empty() || arg[0] == '-') continue;
    bool known = false;
    std::string names;
    for (const CLI::App* sub : app.get_subcommands({})) {
      known = known || sub->get_name() == arg;
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      return report(kExitUsage, "unknown subcommand '" + arg + "' (expected one of " + names +
                                    "; see 'updraft --help')");
    }
    break;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // CLI11 checks required options before unknown ones, so "--solver is required" would hide a
    // mistyped flag: name the first flag the command does not know instead.
    CLI::App* command = &app;
    std::string help = "updraft --help";
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg.empty() || arg[0] == '-') continue;
      for (CLI::App* sub : app.get_subcommands({})) {
        if (sub->get_name() != arg) continue;
        command = sub;
        help = "updraft " + arg + " --help";
      }
      break;
    }
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg.size() < 2 || arg[0] != '-' || (arg[1] >= '0' && arg[1] <= '9') || arg[1] == '.') {
        continue;  // a value or a negative number
      }
      if (arg == "--") break;
      const std::string name = arg.substr(0, arg.find('='));
      if (command->get_option_no_throw(name) == nullptr && app.get_option_no_throw(name) == nullptr) {
        return report(kExitUsage, "unknown flag '" + name + "' (see '" + help + "')");
      }
    }
    return report(kExitUsage, std::string(e.what()) + " (see '" + help + "')");
  }
  if (!run) return report(kExitUsage, "no subcommand given (see 'updraft --help')");
  install_interrupt_handlers();
  try {
    const int code = run();
    // A stop requested after the last check (the outputs are complete): still an interrupt.
    if (interrupt_signal() != 0)
      return report_interrupt("the run had completed; its outputs are written");
    return code;
  } catch (const Interrupted& e) {
    return report_interrupt(e.what());
  } catch (const updraft::StopRequested& e) {
    return report_interrupt(std::string(e.what()) + "; nothing written");
  } catch (const std::bad_alloc&) {
    return report(kExitUsage,
                  "out of memory: the run needs more memory than the system gives it (fewer "
                  "segments, steps, particles, starts or threads need less)");
  } catch (const std::length_error& e) {
    return report(kExitUsage, std::string("out of memory: a size exceeds what can be allocated (") +
                                  e.what() + ")");
  } catch (const updraft::ScenarioError& e) {
    return report(kExitUsage, e.what());
  } catch (const UsageError& e) {
    return report(kExitUsage, e.what());
  } catch (const NumericalError& e) {
    return report(kExitNumerical, e.what());
  } catch (const std::exception& e) {
    if (interrupt_signal() != 0)
      return report_interrupt(std::string("the run failed: ") + e.what());
    return report(kExitNumerical, std::string("internal error: ") + e.what());
  }
}
