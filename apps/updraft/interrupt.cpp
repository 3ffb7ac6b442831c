#include "interrupt.hpp"

#include <csignal>
#include <string>

#include "updraft/core/stop_request.hpp"

namespace updraft::cli {

namespace {

extern "C" void on_interrupt(int signal) {
  if (stop_requested()) {  // the second one: the default action, now
    std::signal(signal, SIG_DFL);
    std::raise(signal);
    return;
  }
  request_stop(signal);
}

}  // namespace

void install_interrupt_handlers() {
  struct sigaction action = {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // file I/O in progress goes on
  for (const int signal : {SIGINT, SIGTERM}) sigaction(signal, &action, nullptr);
}

int interrupt_signal() {
  const int reason = stop_reason();
  return reason > 0 ? reason : 0;
}

int interrupt_exit_code(int signal) { return 128 + signal; }

std::string signal_name(int signal) {
  if (signal == SIGINT) return "SIGINT";
  if (signal == SIGTERM) return "SIGTERM";
  return "signal " + std::to_string(signal);
}

}  // namespace updraft::cli
