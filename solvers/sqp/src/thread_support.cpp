#include "updraft/sqp/thread_support.hpp"

#if defined(__linux__)
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>
#endif

namespace updraft::sqp {

int current_cpu() {
#if defined(__linux__)
  return sched_getcpu();
#else
  return -1;
#endif
}

bool make_this_thread_background(int avoid_cpu) {
#if defined(__linux__)
  bool moved = true;
  if (avoid_cpu >= 0) {
    cpu_set_t cpus;
    CPU_ZERO(&cpus);
    if (pthread_getaffinity_np(pthread_self(), sizeof cpus, &cpus) == 0 &&
        avoid_cpu < CPU_SETSIZE && CPU_ISSET(avoid_cpu, &cpus) && CPU_COUNT(&cpus) > 1) {
      CPU_CLR(avoid_cpu, &cpus);
      moved = pthread_setaffinity_np(pthread_self(), sizeof cpus, &cpus) == 0;
    }
  }
  // The idle class; failing that the lowest nice value (per thread on Linux: the thread id).
  sched_param p{};
  p.sched_priority = 0;
  const bool lowered = pthread_setschedparam(pthread_self(), SCHED_IDLE, &p) == 0 ||
                       setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), 19) == 0;
  return moved && lowered;
#else
  (void)avoid_cpu;
  return false;
#endif
}

void let_run_anywhere(std::thread& t) {
#if defined(__linux__)
  cpu_set_t cpus;
  CPU_ZERO(&cpus);
  if (sched_getaffinity(0, sizeof cpus, &cpus) == 0) {
    pthread_setaffinity_np(t.native_handle(), sizeof cpus, &cpus);
  }
#else
  (void)t;
#endif
}

}  // namespace updraft::sqp
