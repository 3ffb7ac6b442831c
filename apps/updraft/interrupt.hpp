#pragma once
// SIGINT and SIGTERM end a run cleanly. install_interrupt_handlers() (main) makes the first of
// them only record a stop request (updraft/core/stop_request.hpp); the running command notices it
// between its units of work (solver iterations through the progress callbacks, bench runs,
// closed-loop updates, simulation steps), finishes or abandons the unit in hand and throws
// Interrupted (or lets StopRequested through), which main reports as one line
// "updraft: interrupted by SIGINT: <what completed>" with exit code 128 + signal (130 for SIGINT,
// 143 for SIGTERM). A second signal ends the process at once with the default action (an output
// set being committed then is left for the next run to clean up: output.hpp).

#include <stdexcept>
#include <string>

namespace updraft::cli {

void install_interrupt_handlers();

// The signal that requested the stop (SIGINT or SIGTERM), 0 if none.
int interrupt_signal();
// 128 + signal: 130 for SIGINT, 143 for SIGTERM.
int interrupt_exit_code(int signal);
// "SIGINT", "SIGTERM", or "signal N".
std::string signal_name(int signal);

// A command stopped at an interrupt; what() says what it completed and what it wrote.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace updraft::cli
