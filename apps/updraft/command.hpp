#pragma once
// Subcommands of the `updraft` program. Each subcommand lives in its own cmd_<name>.cpp and
// registers itself on the CLI11 app through an add_<name>_command() function listed in main.cpp;
// the registered callback stores the work to run after parsing in `Runner`.
//
// Exit codes: 0 success, 1 internal numerical failure, 2 bad input (usage, scenario file, output
// path, a full or read-only disk, out of memory), 128 + signal (130, 143) when SIGINT or SIGTERM
// stopped the run (interrupt.hpp). Errors are reported by main() as one line "updraft: error: ..."
// on stderr, interrupts as "updraft: interrupted by SIGINT: <what completed>".

#include <CLI/CLI.hpp>
#include <functional>
#include <stdexcept>
#include <string>

namespace updraft::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitNumerical = 1;
inline constexpr int kExitUsage = 2;

// Bad input that CLI11 cannot detect (bad output directory, inconsistent options): exit 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The numerics failed (non-finite trajectory, solver breakdown): exit 1.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The check of every --out DIR option: an empty path is refused ("--out: must name a directory,
// got ''"), exit 2.
inline CLI::Validator output_directory_check() {
  return CLI::Validator(
      [](std::string& dir) {
        return dir.empty() ? std::string("must name a directory, got ''") : std::string();
      },
      "", "DIR");
}

// The work a parsed subcommand runs; returns the exit code.
using Runner = std::function<int()>;

void add_scenarios_command(CLI::App& app, Runner& run);
void add_show_command(CLI::App& app, Runner& run);
void add_simulate_command(CLI::App& app, Runner& run);
void add_mpc_command(CLI::App& app, Runner& run);
void add_sensitivity_command(CLI::App& app, Runner& run);
void add_solve_command(CLI::App& app, Runner& run);
void add_bench_command(CLI::App& app, Runner& run);
void add_plot_command(CLI::App& app, Runner& run);
void add_library_command(CLI::App& app, Runner& run);
void add_static_soar_command(CLI::App& app, Runner& run);
void add_trade_study_command(CLI::App& app, Runner& run);
void add_reference_command(CLI::App& app, Runner& run);
void add_sweep_command(CLI::App& app, Runner& run);

}  // namespace updraft::cli
