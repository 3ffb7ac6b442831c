#pragma once
// updraft/parallel/task_farm.hpp (module `parallel`, target updraft_parallel, alias updraft::parallel)
// A farm of worker processes: runs command lines (tasks) as child processes, at most `workers` at
// once on this machine, or one per MPI rank across machines when the program was launched by
// mpirun (and updraft was built with MPI). Dynamic load balancing: each worker takes the next
// task as soon as it is free. Processes, not threads, so every task may run Ipopt.
// MPI never appears in this header.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace updraft::parallel {

struct Task {
  std::string id;                  // unique within a run; names the task in messages
  std::vector<std::string> argv;   // argv[0]: the program (absolute path, or found on PATH)
  std::filesystem::path log_file;  // the child's stdout and stderr (empty: discarded)
};

enum class TaskStatus {
  kSucceeded,  // exit code 0
  kFailed,     // exited with a nonzero code
  kCrashed,    // killed by a signal it did not get from the farm (SIGSEGV, SIGABRT, SIGKILL ...)
  kTimedOut,   // ran past FarmOptions::task_timeout_s and was stopped by the farm
  kCancelled,  // not run, or stopped, because the run was interrupted (stop_requested)
};
const char* to_string(TaskStatus status);  // "succeeded", "failed", "crashed", "timed_out", "cancelled"

struct TaskResult {
  std::size_t index = 0;  // position in the task list
  std::string id;
  TaskStatus status = TaskStatus::kCancelled;
  int exit_code = -1;    // when it exited
  int signal = 0;        // when a signal ended it
  double wall_s = 0.0;   // elapsed time of the child
  int worker = -1;       // local worker slot, or MPI rank, that ran it
  std::string host;      // host name of that worker
  std::string reason;    // one line for anything but kSucceeded ("exit code 1", "SIGSEGV", "timed out after 30 s")
};

struct FarmOptions {
  // Local worker processes at once (>= 0; 0 = all cores). Under MPI: worker processes per rank
  // (0 = one per rank, mpirun's usual layout being one rank per core).
  int workers = 0;
  // Wall-time limit of one task in seconds (> 0; +inf = none). A task past it gets SIGTERM, then
  // SIGKILL after kill_grace_s, and is recorded kTimedOut.
  double task_timeout_s = std::numeric_limits<double>::infinity();
  double kill_grace_s = 2.0;  // >= 0
  // Use MPI when launched by mpirun (and built with MPI); false: local workers only.
  bool use_mpi_if_launched = true;
  // Polled about every 50 ms by the coordinator (e.g. core/stop_request's stop_requested): when
  // it returns true the running children get SIGTERM (then SIGKILL) and every unfinished task is
  // kCancelled.
  std::function<bool()> stop_requested;
};
// Throws std::invalid_argument naming the field and value (e.g. "workers must be >= 0, got -1").
void validate(const FarmOptions& options);

// True when this process was started by mpirun/mpiexec (OMPI_COMM_WORLD_SIZE, PMI_SIZE, ...).
bool launched_by_mpi();
// True when updraft was built with MPI support.
bool built_with_mpi();

// Runs every task. Local mode: this process coordinates. MPI mode (launched_by_mpi() &&
// built_with_mpi() && use_mpi_if_launched): collective over MPI_COMM_WORLD, every rank calls it
// with the same tasks; rank 0 coordinates and also works; MPI is initialised and finalised inside.
// on_result is called in the coordinating process only, once per task as it finishes (completion
// order; the tasks a stop cancelled included), so the caller can write each row at once; it must
// not throw. A task whose program cannot be started (not found, log file not writable) is
// kFailed with exit code 127 and the reason. Children run in their own process group (a kill
// reaches their own children), with stdin from /dev/null and without the launcher's MPI
// environment (OMPI_*, PMIX_*, PMI_* removed), so a child may itself be an MPI-built program.
// Throws std::invalid_argument for invalid options or duplicate task ids; no child outlives the
// call, whatever happens. Returns, on the
// coordinator, the results in task order; on other ranks an empty vector.
std::vector<TaskResult> run_tasks(const std::vector<Task>& tasks, const FarmOptions& options,
                                  const std::function<void(const TaskResult&)>& on_result = {});

// True in the process that coordinates run_tasks (always true in local mode; rank 0 under MPI).
// Valid before and after run_tasks.
bool is_coordinator();

}  // namespace updraft::parallel
