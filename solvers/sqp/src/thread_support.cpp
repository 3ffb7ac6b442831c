#include "updraft/sqp/thread_support.hpp"

#if defined(__linux__)
#include <pthread.h>
#include <sched.h>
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
#if defined(__linux__) && defined(SCHED_IDLE)
  bool done = true;
  if (avoid_cpu >= 0) {
    cpu_set_t cpus;
    CPU_ZERO(&cpus);
    if (pthread_getaffinity_np(pthread_self(), sizeof cpus, &cpus) == 0 &&
        avoid_cpu < CPU_SETSIZE && CPU_ISSET(avoid_cpu, &cpus) && CPU_COUNT(&cpus) > 1) {
      CPU_CLR(avoid_cpu, &cpus);
      done = pthread_setaffinity_np(pthread_self(), sizeof cpus, &cpus) == 0;
    }
  }
  sched_param p{};
  p.sched_priority = 0;
  return pthread_setschedparam(pthread_self(), SCHED_IDLE, &p) == 0 && done;
#else
  (void)avoid_cpu;
  return false;
#endif
}

}  // namespace updraft::sqp
