#pragma once
// A process-wide request to stop long computations early, e.g. from a SIGINT or SIGTERM handler.
//
// request_stop() is async-signal-safe (one lock-free atomic store), so a signal handler may call
// it. Long loops check it between their units of work: the receding-horizon closed loop
// (control::run_closed_loop) before each controller update and the static-soaring simulation
// (control::run_static_soar) before each step throw StopRequested; solvers are stopped through
// their progress callbacks (a callback that returns !stop_requested()). A stop is never cleared
// by the library: the program that requested it decides what to do next.

#include <exception>
#include <string>

namespace updraft {

// Records a stop request; `reason` != 0 (a signal number, say). The first reason is kept.
void request_stop(int reason) noexcept;
// The reason of the first request, 0 if none.
int stop_reason() noexcept;
inline bool stop_requested() noexcept { return stop_reason() != 0; }
// Forgets the request (tests; a program that handled it).
void clear_stop_request() noexcept;

// Thrown by a long loop that stops at a request; what() says where it stopped ("closed loop
// stopped at t = 12 s of 60 s"). Not a std::runtime_error, so that handlers of numerical failures
// (catch (const std::runtime_error&)) let it through.
class StopRequested : public std::exception {
 public:
  explicit StopRequested(std::string where) : where_(std::move(where)) {}
  const char* what() const noexcept override { return where_.c_str(); }

 private:
  std::string where_;
};

// Throws StopRequested(where) if a stop was requested.
inline void throw_if_stop_requested(const std::string& where) {
  if (stop_requested()) throw StopRequested(where);
}

}  // namespace updraft
