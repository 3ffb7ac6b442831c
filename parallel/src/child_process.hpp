#pragma once
// Internal to updraft_parallel: the worker slots of one process. Starts tasks as child processes
// (posix_spawn, own process group, output to the task's log file, MPI environment removed),
// reaps them without blocking, enforces the task timeout (SIGTERM, then SIGKILL after the grace
// time) and cancels them. Single-threaded: the owner calls poll() from its event loop.

#include <sys/types.h>

#include <chrono>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "updraft/parallel/task_farm.hpp"

namespace updraft::parallel::detail {

using Clock = std::chrono::steady_clock;

// "SIGSEGV" for SIGSEGV, "signal 77" for a number without a name.
std::string signal_name(int signal);
// This machine's host name ("localhost" if it has none).
std::string host_name();
// Cores this process may run on (>= 1).
int available_cores();
// The environment of a child: this process's, less OMPI_*, PMIX_*, PMI_* (and MPICH's
// HYDRA_*/HYDI_*/MPI_LOCALRANKID/MPI_LOCALNRANKS).
std::vector<std::string> child_environment();

class ChildSlots {
 public:
  // `slots` >= 1 children at once; `worker` is recorded in every result (local: the slot index is
  // used instead when `worker` < 0).
  ChildSlots(int slots, int worker, double timeout_s, double kill_grace_s);
  ~ChildSlots();  // SIGKILLs and reaps every running child
  ChildSlots(const ChildSlots&) = delete;
  ChildSlots& operator=(const ChildSlots&) = delete;

  bool has_free_slot() const;
  std::size_t running() const { return running_count_; }
  // Starts `task` (its position `index`) on a free slot. A task that cannot start is returned at
  // once as kFailed (exit code 127); otherwise nullopt and the result comes from poll().
  std::optional<TaskResult> start(std::size_t index, const Task& task);
  // Reaps the finished children, enforces timeouts and kill escalation; returns the results of
  // the children that ended since the last call.
  std::vector<TaskResult> poll();
  // SIGTERM to every running child (SIGKILL after the grace time, from poll()); they end as
  // kCancelled. Idempotent.
  void cancel_all();

 private:
  struct Child {
    pid_t pid = -1;
    std::size_t index = 0;
    std::string id;
    Clock::time_point started;
    std::optional<Clock::time_point> term_sent;
    bool timed_out = false;
    bool cancelled = false;
    bool killed = false;
  };
  void kill_and_reap_all() noexcept;

  std::vector<std::optional<Child>> slots_;
  std::size_t running_count_ = 0;
  int worker_;
  double timeout_s_;
  double kill_grace_s_;
  std::string host_;
  std::vector<std::string> env_;
};

}  // namespace updraft::parallel::detail
