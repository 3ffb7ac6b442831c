// `updraft solve --starts N --workers W`: the starts run as child processes of the updraft binary
// (the task farm, updraft/parallel) and the output set equals the in-process multi-start's; the
// per-start caps (--max-time, --max-iterations) are recorded; bad flags exit 2.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/app_run.hpp"

namespace updraft {
namespace {

using apptest::expect_usage_error;
using apptest::read_output_json;
using apptest::read_text;
using apptest::run_updraft;
using apptest::RunResult;
using apptest::ScratchDir;

// The same multi-start in one process and on two worker processes: the same kept start, cycle,
// solution, per-start outcomes, summed counts and trajectory.csv. Ipopt (not thread-safe, so
// its starts are serial in one process) with the small budget, three starts.
TEST(SolveWorkers, WorkerProcessesGiveTheInProcessMultiStart) {
  ScratchDir dir("solve_workers");
  const std::vector<std::string> base = {"solve", "S1",     "--solver", "ipopt",    "--budget",
                                         "small", "--seed", "5",        "--starts", "3"};
  std::vector<std::string> one = base, two = base;
  one.insert(one.end(), {"--out", "one"});
  two.insert(two.end(), {"--workers", "2", "--out", "two"});
  const RunResult r1 = run_updraft(one, dir.path());
  ASSERT_EQ(r1.code, 0) << r1.err;
  const RunResult r2 = run_updraft(two, dir.path());
  ASSERT_EQ(r2.code, 0) << r2.err << r2.out;
  EXPECT_NE(r2.out.find("multi-start: 3 starts on 2 workers"), std::string::npos) << r2.out;
  const auto a = read_output_json(dir.path(), "one", "result.json");
  const auto b = read_output_json(dir.path(), "two", "result.json");
  for (const char* key : {"scenario",
                          "solver",
                          "seed",
                          "guess",
                          "budget",
                          "status",
                          "usable",
                          "feasible",
                          "altitude_gain_m",
                          "tf_s",
                          "max_closure_ratio",
                          "closure",
                          "objective",
                          "iterations",
                          "cost_evals",
                          "grad_evals",
                          "starts",
                          "best_start",
                          "solution",
                          "message",
                          "reintegrated"}) {
    EXPECT_EQ(a[key], b[key]) << key;
  }
  ASSERT_EQ(a["stages"].size(), b["stages"].size());
  for (std::size_t i = 0; i < a["stages"].size(); ++i) {
    for (const char* key : {"name", "status", "objective", "cost_evals", "grad_evals"}) {
      EXPECT_EQ(a["stages"][i][key], b["stages"][i][key]) << "stage " << i << " " << key;
    }
  }
  ASSERT_EQ(a["start_outcomes"].size(), 3u);
  ASSERT_EQ(b["start_outcomes"].size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const auto& x = a["start_outcomes"][k];
    const auto& y = b["start_outcomes"][k];
    for (const char* key : {"seed", "guess", "status", "feasible", "altitude_gain_m",
                            "max_closure_ratio", "stopped_by_cap"}) {
      EXPECT_EQ(x[key], y[key]) << "start " << k + 1 << " " << key;
    }
    const std::string ws = y["worker_status"];
    EXPECT_TRUE(ws == "succeeded" || ws == "failed") << ws;  // failed: exit 1, an unusable start
    EXPECT_NE(y["worker"].get<std::string>(), "");
  }
  EXPECT_EQ(b["workers"], 2);
  EXPECT_EQ(read_text(dir.path() / "one" / "trajectory.csv"),
            read_text(dir.path() / "two" / "trajectory.csv"));
  // The children's folder beside the output is gone.
  EXPECT_FALSE(std::filesystem::exists(dir.path() / ".two.starts"));
  std::printf("[workers] kept start %d of 3, %.6f m\n", b["best_start"].get<int>(),
              b["altitude_gain_m"].get<double>());
}

// A start stopped by --max-time is recorded as stopped by its cap, in process and in workers.
TEST(SolveWorkers, StartStoppedByItsTimeCapIsRecorded) {
  ScratchDir dir("solve_workers");
  for (const char* workers : {"1", "2"}) {
    const std::string out = std::string("cap") + workers;
    const RunResult r = run_updraft({"solve", "S1", "--solver", "ipopt", "--starts", "2",
                                     "--max-time", "0.05", "--workers", workers, "--out", out},
                                    dir.path());
    ASSERT_TRUE(r.code == 0 || r.code == 1) << r.err;  // a capped start may end unusable
    ASSERT_TRUE(std::filesystem::exists(dir.path() / out / "result.json")) << r.err;
    const auto j = read_output_json(dir.path(), out, "result.json");
    EXPECT_EQ(j["starts_stopped_by_cap"], 2) << j["start_outcomes"].dump();
    for (const auto& o : j["start_outcomes"])
      EXPECT_TRUE(o["stopped_by_cap"].get<bool>()) << o.dump();
    EXPECT_NE(r.out.find("2 stopped by a cap"), std::string::npos) << r.out;
    EXPECT_EQ(j["max_time_s"], 0.05);
  }
}

// Only the user's caps count: under the screened composition with a loose --max-iterations, the
// global phase's own move budget and the screening solves' own cap stop no start; a tight one does.
TEST(SolveWorkers, OnlyTheUsersCapsCountAsStoppingAStart) {
  ScratchDir dir("solve_workers");
  for (const char* cap : {"5000", "5"}) {
    const std::string out = std::string("iter") + cap;
    const RunResult r =
        run_updraft({"solve", "S1", "--max-iterations", cap, "--out", out}, dir.path());
    ASSERT_TRUE(r.code == 0 || r.code == 1) << r.err;
    const auto j = read_output_json(dir.path(), out, "result.json");
    const bool loose = std::string(cap) == "5000";
    EXPECT_EQ(j["starts_stopped_by_cap"], loose ? 0 : 1) << j["start_outcomes"].dump();
    if (loose) EXPECT_TRUE(j["feasible"].get<bool>());
  }
}

// --max-iterations caps every Ipopt solve of a start: at most that many iterations per stage.
TEST(SolveWorkers, IterationCapLimitsEachNlpSolve) {
  ScratchDir dir("solve_workers");
  const RunResult r = run_updraft(
      {"solve", "S1", "--solver", "ipopt", "--max-iterations", "4", "--out", "capped"}, dir.path());
  ASSERT_TRUE(r.code == 0 || r.code == 1) << r.err;
  const auto j = read_output_json(dir.path(), "capped", "result.json");
  EXPECT_EQ(j["max_iterations"], 4);
  ASSERT_GE(j["stages"].size(), 1u);
  EXPECT_LE(j["iterations"].get<int>(), 4 * static_cast<int>(j["stages"].size()))
      << j["stages"].dump();
  EXPECT_GT(j["iterations"].get<int>(), 0);
}

TEST(SolveWorkers, BadFlagsExitTwo) {
  ScratchDir dir("solve_workers");
  expect_usage_error(run_updraft({"solve", "S1", "--solver", "ds", "--workers", "-1"}, dir.path()),
                     "--workers must be >= 0 (0 = all cores), got -1");
  expect_usage_error(
      run_updraft({"solve", "S1", "--solver", "ipopt", "--max-iterations", "0"}, dir.path()),
      "--max-iterations must be >= 1, got 0");
  expect_usage_error(
      run_updraft({"solve", "S1", "--solver", "ds", "--max-iterations", "10"}, dir.path()),
      "--max-iterations applies to NLP solvers (ipopt, sqp, nlopt:<algorithm>) and compositions, "
      "not to 'ds'");
  expect_usage_error(
      run_updraft({"solve", "S1", "--solver", "ds", "--starts", "3", "--start-index", "3"},
                  dir.path()),
      "--start-index must be in [0, --starts = 3), got 3");
  // Checked before any worker starts: one line, nothing written.
  expect_usage_error(run_updraft({"solve", "S1", "--solver", "hybrid", "--hops", "2", "--starts",
                                  "2", "--workers", "2", "--out", "res"},
                                 dir.path()),
                     "--hops applies to NLP solvers and compositions");
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "res"));
  EXPECT_FALSE(std::filesystem::exists(dir.path() / ".res.starts"));
}

}  // namespace
}  // namespace updraft
