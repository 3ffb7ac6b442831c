// The task farm under mpirun: farm_mpi_driver FARM_CHILD. Every rank calls run_tasks with the
// same tasks (many short ones, one failing, one crashing, one timing out). Rank 0 checks that the
// two ranks both worked, then runs the same tasks in local mode and checks that the outcomes
// agree. Exit 0 on success, 1 on a failed check, 77 when updraft was built without MPI (ctest's
// skip code).
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include "updraft/parallel/task_farm.hpp"

using namespace updraft::parallel;

int main(int argc, char** argv) {
  if (!built_with_mpi()) {
    std::printf("updraft was built without MPI: skipped\n");
    return 77;
  }
  if (argc != 2) {
    std::fprintf(stderr, "usage: farm_mpi_driver FARM_CHILD\n");
    return 2;
  }
  if (!launched_by_mpi()) {
    std::fprintf(stderr, "farm_mpi_driver: not launched by mpirun\n");
    return 1;
  }
  const std::string child = argv[1];
  std::vector<Task> tasks;
  for (int i = 0; i < 12; ++i) tasks.push_back({"sleep" + std::to_string(i), {child, "150"}, {}});
  tasks.push_back({"exit5", {child, "20", "exit", "5"}, {}});
  tasks.push_back({"segv", {child, "20", "signal", "SEGV"}, {}});
  tasks.push_back({"slow", {child, "30000"}, {}});
  FarmOptions options;
  options.workers = 1;  // one child per rank
  options.task_timeout_s = 1.0;
  options.kill_grace_s = 0.5;
  int reported = 0;
  const auto results = run_tasks(tasks, options, [&](const TaskResult&) { ++reported; });
  if (!is_coordinator()) {
    if (!results.empty()) {
      std::fprintf(stderr, "a worker rank got results\n");
      return 1;
    }
    return 0;
  }
  int failures = 0;
  auto check = [&](bool ok, const std::string& what) {
    if (!ok) {
      std::fprintf(stderr, "FAILED: %s\n", what.c_str());
      ++failures;
    }
  };
  check(results.size() == tasks.size(), "one result per task");
  check(reported == static_cast<int>(tasks.size()), "on_result once per task");
  std::set<int> workers;
  for (const auto& r : results) {
    std::printf("%-8s %-10s exit %3d signal %2d worker %d host %s %.2f s %s\n", r.id.c_str(),
                to_string(r.status), r.exit_code, r.signal, r.worker, r.host.c_str(), r.wall_s,
                r.reason.c_str());
    workers.insert(r.worker);
  }
  check(workers == std::set<int>{0, 1}, "both ranks ran tasks (workers 0 and 1)");
  FarmOptions local = options;
  local.workers = 2;
  local.use_mpi_if_launched = false;
  const auto expected = run_tasks(tasks, local);
  for (std::size_t i = 0; i < tasks.size() && i < results.size(); ++i) {
    check(results[i].index == i && results[i].id == tasks[i].id, "task order at " + tasks[i].id);
    check(results[i].status == expected[i].status &&
              results[i].exit_code == expected[i].exit_code &&
              results[i].signal == expected[i].signal && results[i].reason == expected[i].reason,
          "the MPI result of " + tasks[i].id + " equals the local one (" +
              to_string(expected[i].status) + ", " + expected[i].reason + ")");
  }
  check(results[12].status == TaskStatus::kFailed && results[12].exit_code == 5,
        "exit5 failed with 5");
  check(results[13].status == TaskStatus::kCrashed && results[13].reason == "SIGSEGV",
        "segv crashed");
  check(results[14].status == TaskStatus::kTimedOut, "slow timed out");
  std::printf("%zu tasks on %zu workers, %d failed checks\n", results.size(), workers.size(),
              failures);
  return failures == 0 ? 0 : 1;
}
