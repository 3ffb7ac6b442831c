#include "updraft/parallel/task_farm.hpp"

#include <cmath>
#include <cstdlib>
#include <deque>
#include <stdexcept>
#include <thread>
#include <unordered_set>

#include "child_process.hpp"
#include "farm_internal.hpp"

namespace updraft::parallel {

const char* to_string(TaskStatus status) {
  switch (status) {
    case TaskStatus::kSucceeded:
      return "succeeded";
    case TaskStatus::kFailed:
      return "failed";
    case TaskStatus::kCrashed:
      return "crashed";
    case TaskStatus::kTimedOut:
      return "timed_out";
    case TaskStatus::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

void validate(const FarmOptions& options) {
  auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  if (options.workers < 0) fail("workers must be >= 0, got " + std::to_string(options.workers));
  if (std::isnan(options.task_timeout_s) || options.task_timeout_s <= 0.0) {
    fail("task_timeout_s must be > 0 (+inf: none), got " + std::to_string(options.task_timeout_s));
  }
  if (!std::isfinite(options.kill_grace_s) || options.kill_grace_s < 0.0) {
    fail("kill_grace_s must be finite and >= 0, got " + std::to_string(options.kill_grace_s));
  }
}

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"}) {
    if (std::getenv(v) != nullptr) return true;
  }
  return false;
}

bool built_with_mpi() {
#ifdef UPDRAFT_HAVE_MPI
  return true;
#else
  return false;
#endif
}

bool is_coordinator() {
  if (!built_with_mpi() || !launched_by_mpi()) return true;
  for (const char* v : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"}) {
    if (const char* r = std::getenv(v)) return std::atoi(r) == 0;
  }
  return true;
}

namespace detail {

void check_tasks(const std::vector<Task>& tasks) {
  std::unordered_set<std::string> ids;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    if (tasks[i].argv.empty() || tasks[i].argv[0].empty()) {
      throw std::invalid_argument("task " + std::to_string(i) + " ('" + tasks[i].id +
                                  "') has no program (argv is empty)");
    }
    if (!ids.insert(tasks[i].id).second) {
      throw std::invalid_argument("task id '" + tasks[i].id + "' is not unique (task " +
                                  std::to_string(i) + ")");
    }
  }
}

TaskResult not_run(std::size_t index, const Task& task) {
  TaskResult r;
  r.index = index;
  r.id = task.id;
  r.status = TaskStatus::kCancelled;
  r.reason = "not run: the run was interrupted";
  return r;
}

void sleep_a_tick() { std::this_thread::sleep_for(std::chrono::milliseconds(10)); }

std::vector<TaskResult> run_tasks_local(const std::vector<Task>& tasks, const FarmOptions& options,
                                        const std::function<void(const TaskResult&)>& on_result) {
  std::vector<std::optional<TaskResult>> results(tasks.size());
  auto record = [&](TaskResult r) {
    const std::size_t i = r.index;
    results[i] = std::move(r);
    if (on_result) on_result(*results[i]);
  };
  int workers = options.workers == 0 ? available_cores() : options.workers;
  workers =
      std::max(1, std::min<int>(workers, static_cast<int>(std::max<std::size_t>(1, tasks.size()))));
  ChildSlots slots(workers, -1, options.task_timeout_s, options.kill_grace_s);
  std::size_t next = 0;
  bool stopping = false;
  while (true) {
    if (!stopping && options.stop_requested && options.stop_requested()) {
      stopping = true;
      slots.cancel_all();
    }
    if (!stopping) {
      while (next < tasks.size() && slots.has_free_slot()) {
        if (auto failed = slots.start(next, tasks[next])) record(std::move(*failed));
        ++next;
      }
    }
    for (auto& r : slots.poll()) record(std::move(r));
    if (slots.running() == 0 && (stopping || next == tasks.size())) break;
    // A free slot with work left starts at once; otherwise wait a tick.
    if (stopping || next == tasks.size() || !slots.has_free_slot()) sleep_a_tick();
  }
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    if (!results[i]) record(not_run(i, tasks[i]));
  }
  std::vector<TaskResult> out;
  out.reserve(tasks.size());
  for (auto& r : results) out.push_back(std::move(*r));
  return out;
}

}  // namespace detail

std::vector<TaskResult> run_tasks(const std::vector<Task>& tasks, const FarmOptions& options,
                                  const std::function<void(const TaskResult&)>& on_result) {
  validate(options);
  detail::check_tasks(tasks);
  if (options.use_mpi_if_launched && built_with_mpi() && launched_by_mpi()) {
    return detail::run_tasks_mpi(tasks, options, on_result);
  }
  return detail::run_tasks_local(tasks, options, on_result);
}

}  // namespace updraft::parallel
