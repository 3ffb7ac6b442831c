#pragma once
// Small pieces of the Riccati SQP's two-thread machinery (riccati_sqp.hpp): waiting on the other
// thread, and background work that should take only CPU time no other thread wants.

#include <thread>

namespace updraft::sqp {

// One spin-wait step: the CPU's pause hint (x86), else nothing.
inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// Waiting on the other thread (finishing a block, making its workspaces): spins briefly, then
// yields. `spins` counts the calls so far.
inline void pause_or_yield(int spins) {
  if (spins < 4096) {
    cpu_relax();
  } else {
    std::this_thread::yield();
  }
}

// The CPU the calling thread runs on now (-1 if unknown).
int current_cpu();

// Makes the calling thread a background one: it leaves CPU avoid_cpu (if it may run elsewhere;
// -1: none) and enters the idle scheduling class (Linux SCHED_IDLE: it runs where no other thread
// wants the core; failing that, nice 19). Irreversible for an unprivileged thread, so meant for a
// short-lived helper. Returns whether both took effect (false off Linux, or if refused).
bool make_this_thread_background(int avoid_cpu);

// Lets thread t run on every CPU the calling thread may use (undoes the move of
// make_this_thread_background(), so that t can finish on the core its joiner leaves idle).
void let_run_anywhere(std::thread& t);

}  // namespace updraft::sqp
