// The task farm in local mode, driving the real child program tests/parallel/farm_child.cpp.
#include "updraft/parallel/task_farm.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using updraft::parallel::FarmOptions;
using updraft::parallel::run_tasks;
using updraft::parallel::Task;
using updraft::parallel::TaskResult;
using updraft::parallel::TaskStatus;

namespace {

const std::string kChild = UPDRAFT_FARM_CHILD;

Task child_task(const std::string& id, std::vector<std::string> args, fs::path log = {}) {
  Task t;
  t.id = id;
  t.argv.push_back(kChild);
  for (auto& a : args) t.argv.push_back(std::move(a));
  t.log_file = std::move(log);
  return t;
}

fs::path temp_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("updraft_farm_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// True while `pid` names a live process (a zombie counts as gone: nothing runs).
bool alive(int pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  const auto close = line.rfind(')');
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] != 'Z';
}

}  // namespace

TEST(TaskFarm, ResultsInTaskOrderWithExitCodesAndCrashes) {
  const fs::path dir = temp_dir("codes");
  std::vector<Task> tasks = {
      child_task("ok", {"30"}, dir / "ok.log"),
      child_task("exit3", {"10", "exit", "3"}, dir / "exit3.log"),
      child_task("abort", {"10", "signal", "ABRT"}, dir / "abort.log"),
      child_task("segv", {"20", "signal", "SEGV"}),
      child_task("missing", {"0"}),
  };
  tasks.back().argv[0] = (dir / "no_such_program").string();
  FarmOptions options;
  options.workers = 2;
  std::vector<std::string> completion;
  const auto results =
      run_tasks(tasks, options, [&](const TaskResult& r) { completion.push_back(r.id); });
  ASSERT_EQ(results.size(), tasks.size());
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    EXPECT_EQ(results[i].index, i);
    EXPECT_EQ(results[i].id, tasks[i].id);
    EXPECT_FALSE(results[i].host.empty());
    EXPECT_GE(results[i].worker, 0);
    EXPECT_LT(results[i].worker, 2);
  }
  EXPECT_EQ(completion.size(), tasks.size());  // on_result once per task
  EXPECT_EQ(std::set<std::string>(completion.begin(), completion.end()).size(), tasks.size());

  EXPECT_EQ(results[0].status, TaskStatus::kSucceeded);
  EXPECT_EQ(results[0].exit_code, 0);
  EXPECT_TRUE(results[0].reason.empty());
  EXPECT_NE(read_text(dir / "ok.log").find("farm_child"), std::string::npos);  // stdout to the log
  EXPECT_EQ(results[1].status, TaskStatus::kFailed);
  EXPECT_EQ(results[1].exit_code, 3);
  EXPECT_EQ(results[1].reason, "exit code 3");
  EXPECT_EQ(results[2].status, TaskStatus::kCrashed);
  EXPECT_EQ(results[2].signal, SIGABRT);
  EXPECT_EQ(results[2].reason, "SIGABRT");
  EXPECT_EQ(results[3].status, TaskStatus::kCrashed);
  EXPECT_EQ(results[3].signal, SIGSEGV);
  EXPECT_EQ(results[3].reason, "SIGSEGV");
  EXPECT_EQ(results[4].status, TaskStatus::kFailed);
  EXPECT_EQ(results[4].exit_code, 127);
  EXPECT_NE(results[4].reason.find("cannot start"), std::string::npos) << results[4].reason;
  EXPECT_STREQ(updraft::parallel::to_string(results[2].status), "crashed");
  fs::remove_all(dir);
}

TEST(TaskFarm, TimeoutStopsTheTaskAndTheRunGoesOn) {
  const fs::path dir = temp_dir("timeout");
  std::vector<Task> tasks = {
      child_task("slow", {"20000"}),
      child_task("stubborn", {"20000", "ignore-term"}),  // needs the SIGKILL after the grace time
      child_task("family", {"20000", "grandchild", (dir / "grandchild.pid").string()}),
      child_task("quick", {"10"}),
  };
  FarmOptions options;
  options.workers = 4;
  options.task_timeout_s = 0.5;
  options.kill_grace_s = 0.2;
  const auto results = run_tasks(tasks, options);
  ASSERT_EQ(results.size(), 4u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(results[i].status, TaskStatus::kTimedOut) << results[i].id;
    EXPECT_EQ(results[i].reason, "timed out after 0.5 s");
  }
  EXPECT_EQ(results[3].status, TaskStatus::kSucceeded);
  // The kill reached the grandchild too (same process group).
  const int grandchild = std::stoi(read_text(dir / "grandchild.pid"));
  for (int i = 0; i < 100 && alive(grandchild); ++i) usleep(20000);
  EXPECT_FALSE(alive(grandchild));
  fs::remove_all(dir);
}

TEST(TaskFarm, StopRequestCancelsRunningAndUnstartedTasks) {
  std::vector<Task> tasks;
  for (int i = 0; i < 5; ++i) tasks.push_back(child_task("t" + std::to_string(i), {"20000"}));
  tasks.insert(tasks.begin(), child_task("fast", {"0"}));
  FarmOptions options;
  options.workers = 2;
  // The stop comes once the fast task is done and two slow ones run.
  std::atomic<int> finished{0};
  const auto t0 = std::chrono::steady_clock::now();
  options.stop_requested = [&] {
    return finished.load() >= 1 &&
           std::chrono::steady_clock::now() - t0 > std::chrono::milliseconds(300);
  };
  const auto results = run_tasks(tasks, options, [&](const TaskResult&) { ++finished; });
  ASSERT_EQ(results.size(), 6u);
  EXPECT_EQ(results[0].status, TaskStatus::kSucceeded);
  int stopped = 0, not_run = 0;
  for (std::size_t i = 1; i < results.size(); ++i) {
    EXPECT_EQ(results[i].status, TaskStatus::kCancelled) << results[i].id;
    if (results[i].reason == "stopped: the run was interrupted") ++stopped;
    if (results[i].reason == "not run: the run was interrupted") ++not_run;
  }
  EXPECT_EQ(stopped, 2);
  EXPECT_EQ(not_run, 3);
  EXPECT_EQ(finished.load(), 6);
}

TEST(TaskFarm, DynamicBalancingGivesTheShortTasksToTheFreeWorker) {
  // One long task and many short ones on two workers: the long one keeps its worker, the other
  // worker takes every short task as soon as it is free.
  std::vector<Task> tasks = {child_task("long", {"3000"})};
  for (int i = 0; i < 8; ++i) tasks.push_back(child_task("short" + std::to_string(i), {"20"}));
  FarmOptions options;
  options.workers = 2;
  std::vector<std::size_t> completion;
  const auto results =
      run_tasks(tasks, options, [&](const TaskResult& r) { completion.push_back(r.index); });
  ASSERT_EQ(results.size(), tasks.size());
  for (const auto& r : results) EXPECT_EQ(r.status, TaskStatus::kSucceeded) << r.id;
  for (std::size_t i = 1; i < tasks.size(); ++i) EXPECT_NE(results[i].worker, results[0].worker);
  ASSERT_EQ(completion.size(), tasks.size());
  EXPECT_EQ(completion.back(), 0u);  // the long one finishes last
  for (std::size_t k = 0; k + 1 < completion.size(); ++k) EXPECT_EQ(completion[k], k + 1);
}

TEST(TaskFarm, ChildrenDoNotInheritTheMpiEnvironment) {
  setenv("OMPI_COMM_WORLD_SIZE", "2", 1);
  setenv("PMIX_RANK", "0", 1);
  setenv("UPDRAFT_FARM_TEST_KEPT", "1", 1);
  const std::vector<Task> tasks = {child_task("ompi", {"0", "env", "OMPI_COMM_WORLD_SIZE"}),
                                   child_task("pmix", {"0", "env", "PMIX_RANK"}),
                                   child_task("kept", {"0", "env", "UPDRAFT_FARM_TEST_KEPT"})};
  FarmOptions options;
  options.workers = 1;
  options.use_mpi_if_launched = false;  // this process now looks launched by mpirun
  const auto results = run_tasks(tasks, options);
  unsetenv("OMPI_COMM_WORLD_SIZE");
  unsetenv("PMIX_RANK");
  unsetenv("UPDRAFT_FARM_TEST_KEPT");
  EXPECT_EQ(results[0].exit_code, 0);
  EXPECT_EQ(results[1].exit_code, 0);
  EXPECT_EQ(results[2].exit_code, 3);  // other variables are passed on
}

TEST(TaskFarm, ZeroWorkersMeansAllCoresAndNoTasksIsFine) {
  FarmOptions options;
  EXPECT_TRUE(run_tasks({}, options).empty());
  const auto results = run_tasks({child_task("a", {"0"}), child_task("b", {"0"})}, options);
  ASSERT_EQ(results.size(), 2u);
  EXPECT_EQ(results[1].status, TaskStatus::kSucceeded);
  EXPECT_TRUE(updraft::parallel::is_coordinator());
}

TEST(TaskFarm, ValidateNamesTheFieldAndValue) {
  auto message = [](const FarmOptions& o) {
    try {
      updraft::parallel::validate(o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  FarmOptions o;
  EXPECT_EQ(message(o), "");
  o.workers = -1;
  EXPECT_EQ(message(o), "workers must be >= 0, got -1");
  o = FarmOptions{};
  o.task_timeout_s = 0.0;
  EXPECT_NE(message(o).find("task_timeout_s must be > 0"), std::string::npos) << message(o);
  o.task_timeout_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(o).find("task_timeout_s"), std::string::npos);
  o = FarmOptions{};
  o.kill_grace_s = -1.0;
  EXPECT_NE(message(o).find("kill_grace_s must be finite and >= 0"), std::string::npos)
      << message(o);
  // run_tasks checks the options and the tasks before starting anything.
  o = FarmOptions{};
  o.workers = -2;
  EXPECT_THROW(run_tasks({child_task("a", {"0"})}, o), std::invalid_argument);
  try {
    run_tasks({child_task("a", {"0"}), child_task("a", {"0"})}, FarmOptions{});
    ADD_FAILURE() << "duplicate ids accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "task id 'a' is not unique (task 1)");
  }
  Task empty;
  empty.id = "empty";
  EXPECT_THROW(run_tasks({empty}, FarmOptions{}), std::invalid_argument);
}
