#include "updraft/core/stop_request.hpp"

#include <atomic>

namespace updraft {

namespace {
std::atomic<int> g_stop_reason{0};
static_assert(std::atomic<int>::is_always_lock_free, "request_stop must be async-signal-safe");
}  // namespace

void request_stop(int reason) noexcept {
  int none = 0;
  g_stop_reason.compare_exchange_strong(none, reason == 0 ? -1 : reason);
}

int stop_reason() noexcept { return g_stop_reason.load(); }

void clear_stop_request() noexcept { g_stop_reason.store(0); }

}  // namespace updraft
