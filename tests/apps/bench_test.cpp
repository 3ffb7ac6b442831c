// `updraft bench` on a tiny configuration (1 scenario, 1 solver, 2 seeds, small budget): the
// three files agree with each other and with the statistics recomputed here.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "best_known.hpp"
#include "apps/app_run.hpp"

namespace updraft {
namespace {

namespace fs = std::filesystem;

nlohmann::json bench_json(const ScratchDir& dir, const std::string& out) {
  return apptest::read_output_json(dir.path(), out, "bench.json");
}

// A bench killed after its first run keeps that run in bench.partial.json (bench.json's layout,
// with runs_completed and runs_total), and writes none of the final files. The first run (sqp on
// S1, under a second) finishes long before the second (the default-budget hybrid, seconds).
TEST(BenchCommand, KilledBenchKeepsTheRunsSoFar) {
  ScratchDir dir("bench");
  const fs::path out = dir.path() / "b";
  const fs::path partial = out / "bench.partial.json";
  const pid_t pid = apptest::spawn_updraft(
      {"bench", "--scenarios", "S1", "--solvers", "sqp,hybrid", "--seeds", "1", "--out", "b"},
      dir.path(), {"/dev/null", "/dev/null"});
  ASSERT_GE(pid, 0);
  bool seen = false;
  int status = 0;
  for (int i = 0; i < 12000 && !seen; ++i) {  // up to 120 s
    if (fs::exists(partial))
      seen = true;
    else if (::waitpid(pid, &status, WNOHANG) == pid)
      break;
    else
      ::usleep(10000);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(seen) << "no " << partial << " while the bench ran";
  ASSERT_TRUE(WIFSIGNALED(status)) << "the bench ended before it was killed";
  EXPECT_EQ(apptest::entries(out),
            (std::vector<std::string>{".updraft-output", "bench.partial.json"}));
  const auto j = nlohmann::json::parse(read_text(partial));
  EXPECT_EQ(j["runs_completed"], 1);
  EXPECT_EQ(j["runs_total"], 2);
  ASSERT_EQ(j["runs"].size(), 1u);
  EXPECT_EQ(j["runs"][0]["solver"], "sqp");
  EXPECT_TRUE(j["runs"][0]["feasible"].get<bool>());
  EXPECT_GT(j["runs"][0]["altitude_gain_m"].get<double>(), 15.0);
}

TEST(BenchCommand, TinyRunWritesConsistentFiles) {
  ScratchDir dir("bench");
  const RunResult r = run_updraft({"bench", "--scenarios", "S1", "--solvers", "hybrid", "--seeds",
                                   "2", "--budget", "small", "--out", "b"},
                                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path out = dir.path() / "b";
  EXPECT_EQ(apptest::entries(out),
            (std::vector<std::string>{".updraft-output", "bench.csv", "bench.json", "bench.md"}));
  // Progress: one line per run on stderr.
  EXPECT_NE(r.err.find("[1/2] S1 hybrid seed 1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("[2/2] S1 hybrid seed 2"), std::string::npos) << r.err;

  const auto j = nlohmann::json::parse(read_text(out / "bench.json"));
  const auto csv = read_csv_table(out / "bench.csv");
  ASSERT_EQ(j["runs"].size(), 2u);
  ASSERT_EQ(csv.rows.size(), 2u);
  std::vector<double> times, gains, costs;
  int feasible = 0;
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& run = j["runs"][i];
    EXPECT_EQ(run["scenario"], "S1");
    EXPECT_EQ(run["solver"], "hybrid");
    EXPECT_EQ(run["seed"], i + 1);
    EXPECT_EQ(csv.rows[i][csv.column("seed")], std::to_string(i + 1));
    EXPECT_DOUBLE_EQ(csv.number(i, "altitude_gain_m"), run["altitude_gain_m"].get<double>());
    EXPECT_DOUBLE_EQ(csv.number(i, "wall_time_s"), run["wall_time_s"].get<double>());
    EXPECT_EQ(csv.number(i, "cost_evals"), run["cost_evals"].get<double>());
    EXPECT_EQ(csv.number(i, "feasible") == 1.0, run["feasible"].get<bool>());
    EXPECT_GT(run["cost_evals"].get<long>(), 0);
    times.push_back(run["wall_time_s"].get<double>());
    costs.push_back(run["cost_evals"].get<double>());
    if (run["feasible"].get<bool>()) {
      ++feasible;
      gains.push_back(run["altitude_gain_m"].get<double>());
    }
  }
  ASSERT_EQ(j["summary"].size(), 1u);
  const auto& s = j["summary"][0];
  EXPECT_EQ(s["runs"], 2);
  EXPECT_EQ(s["feasible"], feasible);
  EXPECT_DOUBLE_EQ(s["success_rate"].get<double>(), feasible / 2.0);
  EXPECT_DOUBLE_EQ(s["time_median_s"].get<double>(), 0.5 * (times[0] + times[1]));
  EXPECT_DOUBLE_EQ(s["time_min_s"].get<double>(), std::min(times[0], times[1]));
  EXPECT_DOUBLE_EQ(s["time_max_s"].get<double>(), std::max(times[0], times[1]));
  EXPECT_DOUBLE_EQ(s["cost_evals_median"].get<double>(), 0.5 * (costs[0] + costs[1]));
  // The seed paper's S1 hybrid (HS) figure: 8.6 m in 27 s (Table 2-9).
  EXPECT_DOUBLE_EQ(s["seed_paper"]["altitude_gain_m"].get<double>(), 8.6);
  EXPECT_DOUBLE_EQ(s["seed_paper"]["time_s"].get<double>(), 27.0);
  const std::string md = read_text(out / "bench.md");
  EXPECT_NE(md.find("8.6 m in 27 s"), std::string::npos) << md;
  EXPECT_NE(md.find("| hybrid | 2 | " + std::to_string(feasible) + "/2"), std::string::npos) << md;
  if (feasible == 0) {  // possible with a small budget: then no best and no gap
    EXPECT_TRUE(s["gain_best_m"].is_null());
    EXPECT_TRUE(s["gap_to_best_pct"].is_null());
    EXPECT_FALSE(j["best_feasible"][0]["found"].get<bool>());
    EXPECT_NE(md.find("No feasible run"), std::string::npos) << md;
    return;
  }
  const double best = *std::max_element(gains.begin(), gains.end());
  EXPECT_DOUBLE_EQ(s["gain_best_m"].get<double>(), best);
  EXPECT_DOUBLE_EQ(j["best_feasible"][0]["altitude_gain_m"].get<double>(), best);
  // The gap is to the best known optimum (docs/best_cycles.md: S1 20.4227 m) unless this run beats
  // it.
  const double known = std::max(testing::kBestKnownS1GainM, best);
  EXPECT_DOUBLE_EQ(j["best_feasible"][0]["best_known_m"].get<double>(), known);
  EXPECT_NEAR(s["gap_to_best_pct"].get<double>(), (known - best) / known * 100.0, 1e-9);
  EXPECT_TRUE(s["time_ratio_to_ipopt"].is_null());  // no ipopt in this run
  char best_text[32];
  std::snprintf(best_text, sizeof best_text, "%.3f m", best);
  EXPECT_NE(md.find(best_text), std::string::npos) << md;
}

// bench.md's "seed paper vs this run" tables: the seed's methods (pso, ds, hybrid) first, each
// beside the figure of Tables 2-9 / 2-12 it reproduces, then the project's variant beside the
// figure of the seed method it builds on; bench.json's summary names the counterpart. The
// differences to the seed are recomputed from bench.json.
TEST(BenchCommand, SeedMethodsStandBesideTheSeedPaper) {
  ScratchDir dir("bench");
  const RunResult r =
      run_updraft({"bench", "--scenarios", "S1,S2", "--solvers", "hybrid-lbfgs,pso,ds,hybrid",
                   "--seeds", "1", "--budget", "small", "--out", "b"},
                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = bench_json(dir, "b");
  ASSERT_EQ(j["summary"].size(), 8u);
  const std::string md = read_text(dir.path() / "b" / "bench.md");
  for (const auto& s : j["summary"]) {
    const std::string scenario = s["scenario"], solver = s["solver"];
    SCOPED_TRACE(scenario + " " + solver);
    const bool faithful = solver != "hybrid-lbfgs";
    EXPECT_EQ(s["seed_faithful"].get<bool>(), faithful);
    const std::string method = solver == "pso" ? "PSO" : solver == "ds" ? "DS" : "HS";
    EXPECT_EQ(s["seed_method"], method);
    if (method == "PSO") {
      EXPECT_TRUE(s["seed_paper"].is_null());  // the paper has no PSO-only result
      continue;
    }
    const auto& paper = s["seed_paper"];
    EXPECT_EQ(paper["method"], method);
    EXPECT_EQ(paper["table"], scenario == "S1" ? "Table 2-9" : "Table 2-12");
    if (scenario == "S2" && method == "DS") {
      EXPECT_TRUE(paper["failed"].get<bool>());
      continue;
    }
    const double seed_gain = paper["altitude_gain_m"].get<double>();
    const double seed_time = paper["time_s"].get<double>();
    EXPECT_DOUBLE_EQ(seed_gain, scenario == "S2" ? 9.9 : method == "HS" ? 8.6 : 7.5);
    EXPECT_DOUBLE_EQ(seed_time, scenario == "S2" ? 57.8 : method == "HS" ? 27.0 : 26.0);
    if (s["gain_median_m"].is_null()) continue;  // no feasible run with the small budget
    char diff[32], ratio[32];
    std::snprintf(diff, sizeof diff, "| %.2f |", s["gain_median_m"].get<double>() - seed_gain);
    std::snprintf(ratio, sizeof ratio, "| %.3f |", s["time_median_s"].get<double>() / seed_time);
    const std::string row_start = "| " + solver + " | ";
    const auto row = md.find(row_start, md.find("### " + scenario + ": seed paper vs this run"));
    ASSERT_NE(row, std::string::npos) << md;
    const std::string line = md.substr(row, md.find('\n', row) - row);
    EXPECT_NE(line.find(diff), std::string::npos) << line;
    EXPECT_NE(line.find(ratio), std::string::npos) << line;
  }
  for (const std::string scenario : {"S1", "S2"}) {
    SCOPED_TRACE(scenario);
    const auto table = md.find("### " + scenario + ": seed paper vs this run");
    ASSERT_NE(table, std::string::npos) << md;
    const auto at = [&](const std::string& row) { return md.find("| " + row + " | ", table); };
    // The seed's methods first, in the configured order, then the project's variant.
    EXPECT_LT(at("pso"), at("ds"));
    EXPECT_LT(at("ds"), at("hybrid"));
    EXPECT_LT(at("hybrid"), at("hybrid-lbfgs"));
  }
  EXPECT_NE(md.find("| hybrid | HS, as the seed describes it (Table 2-6) | HS 8.6 m in 27 s "
                    "(Table 2-9) |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| ds | DS, as the seed describes it (Table 2-5) | DS 7.5 m in 26 s "
                    "(Table 2-9) |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| ds | DS, as the seed describes it (Table 2-5) | DS failed (Table 2-12) |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| pso | PSO, as the seed describes it (Table 2-4) | PSO not reported |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| hybrid-lbfgs | HS, project variant | HS 9.9 m in 57.8 s (Table 2-12) |"),
            std::string::npos)
      << md;
  // bench --help names the default list: the seed's methods and the best composition.
  const RunResult help = run_updraft({"bench", "--help"}, dir.path());
  EXPECT_NE(help.out.find("default pso,ds,hybrid,hybrid+sqp"), std::string::npos) << help.out;
}

// Ipopt next to the hybrid in one run: each method's time ratio to Ipopt's median time.
TEST(BenchCommand, TimeRatioToIpoptInTheSameRun) {
  ScratchDir dir("bench");
  const RunResult r = run_updraft({"bench", "--scenarios", "S1", "--solvers", "hybrid,ipopt",
                                   "--seeds", "1", "--budget", "small", "--out", "b"},
                                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = bench_json(dir, "b");
  ASSERT_EQ(j["summary"].size(), 2u);
  const auto& hybrid = j["summary"][0];
  const auto& ipopt = j["summary"][1];
  EXPECT_EQ(ipopt["solver"], "ipopt");
  EXPECT_DOUBLE_EQ(ipopt["time_ratio_to_ipopt"].get<double>(), 1.0);
  EXPECT_NEAR(hybrid["time_ratio_to_ipopt"].get<double>(),
              hybrid["time_median_s"].get<double>() / ipopt["time_median_s"].get<double>(), 1e-12);
}

// The sparse-KKT SQP on both periodic cycles with the default budget: feasible cycles on the exact
// model, above the seed's HS figures (Tables 2-9 and 2-12: 8.6 and 9.9 m). Measured from the
// scenarios' guesses with every bound at every instant: S1 16.19 m, S2 about 28.7 m.
TEST(BenchCommand, SqpSolvesBothPeriodicCycles) {
  ScratchDir dir("bench");
  const RunResult r = run_updraft(
      {"bench", "--scenarios", "S1,S2", "--solvers", "sqp", "--seeds", "1", "--out", "b"},
      dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = bench_json(dir, "b");
  ASSERT_EQ(j["summary"].size(), 2u);
  for (const auto& [index, floor_m] : std::vector<std::pair<int, double>>{{0, 8.6}, {1, 9.9}}) {
    const auto& s = j["summary"][index];
    SCOPED_TRACE(s["scenario"].get<std::string>());
    EXPECT_EQ(s["solver"], "sqp");
    EXPECT_EQ(s["feasible"].get<int>(), 1);
    EXPECT_GT(s["gain_best_m"].get<double>(), floor_m);
  }
}

TEST(BenchCommand, BadConfigurationExitsTwoBeforeRunning) {
  ScratchDir dir("bench");
  const std::vector<std::vector<std::string>> cases = {
      {"--seeds", "0"},
      {"--solvers", "hybrid,foo"},
      {"--solvers", "nlopt:x"},
      {"--starts", "0"},
      {"--scenarios", "S1,,S2"},
      {"--scenarios", "M1"},
      {"--scenarios", "S9"},
      {"--guess", "bad"},
      {"--solvers", "sqp", "--guess", "library:out/lib"},  // a library warm-starts solve only
      {"--solvers", "ds,ds"},
      {"--solvers", "pso,ds", "--hops", "2"},
      {"--solvers", "hybrid+foo"},
      {"--hop-size", "2"},
      {"--hop-batch", "0"},
      {"--solvers", "pso,ds", "--hop-batch", "2"},
      {"--solvers", "pso,ds", "--screen", "2"},
      {"--solvers", "sqp", "--presmooth", "3", "--screen", "-1"},
  };
  for (const auto& extra : cases) {
    std::vector<std::string> args = {"bench", "--budget", "small", "--out", "b"};
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult r = run_updraft(args, dir.path());
    EXPECT_EQ(r.code, 2) << extra.back() << ": " << r.err;
    EXPECT_EQ(r.err.rfind("updraft: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir.path() / "b"));
  }
  // --budget fast is for compositions: a list without one is refused.
  const RunResult r = run_updraft(
      {"bench", "--solvers", "hybrid,sqp", "--budget", "fast", "--out", "b"}, dir.path());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--budget fast applies to compositions (e.g. hybrid+sqp), and --solvers "
                       "has none"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir.path() / "b"));
}

// --hop-batch in a list that mixes a box solver with an NLP solver: the box solver runs without
// it (as without --hops), and bench.json records it.
TEST(BenchCommand, HopBatchReachesOnlyTheNlpSolvers) {
  ScratchDir dir("bench");
  const RunResult r =
      run_updraft({"bench", "--scenarios", "S1", "--solvers", "ds,sqp", "--budget", "small",
                   "--hops", "1", "--hop-batch", "2", "--seeds", "1", "--out", "b"},
                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = bench_json(dir, "b");
  EXPECT_EQ(j["config"]["hop_batch"], 2);
  ASSERT_EQ(j["runs"].size(), 2u);
  EXPECT_NE(read_text(dir.path() / "b" / "bench.md").find("2 basin-hop candidates per round"),
            std::string::npos);
}

// --screen in a list with a fast composition and the SQP alone: the composition (with the fast
// budget's continuation) screens its start, the SQP (no continuation) runs without; bench.json
// and bench.md record the setting.
TEST(BenchCommand, ScreenReachesTheRunsWithAContinuation) {
  ScratchDir dir("bench");
  const RunResult r =
      run_updraft({"bench", "--scenarios", "S1", "--solvers", "hybrid+sqp,sqp", "--budget", "fast",
                   "--screen", "2", "--screen-steps", "50", "--seeds", "1", "--out", "b"},
                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = bench_json(dir, "b");
  EXPECT_EQ(j["config"]["screening_starts"], 2);
  EXPECT_EQ(j["config"]["screening_steps"], 50);
  ASSERT_EQ(j["runs"].size(), 2u);
  for (const auto& run : j["runs"]) EXPECT_TRUE(run["feasible"].get<bool>()) << run.dump();
  EXPECT_NE(read_text(dir.path() / "b" / "bench.md")
                .find("screened start: 2 random manoeuvres besides the start, each solved on the "
                      "first smoothing width on 50 RK4 steps"),
            std::string::npos);
}

// --budget screened in a list with the SQP alone: the composition takes the budget's continuation
// and screened start (bench.json's composition_* fields, bench.md's header), the SQP neither.
TEST(BenchCommand, ScreenedBudgetAppliesToTheCompositionsInTheList) {
  ScratchDir dir("bench");
  const RunResult r =
      run_updraft({"bench", "--scenarios", "S2", "--solvers", "hybrid+sqp,sqp", "--budget",
                   "screened", "--seeds", "1", "--threads", "2", "--out", "b"},
                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = bench_json(dir, "b");
  EXPECT_EQ(j["config"]["budget"], "screened");
  EXPECT_EQ(j["config"]["composition_hops"], 0);
  EXPECT_EQ(j["config"]["composition_presmoothing_m"], nlohmann::json::parse("[10.0, 3.0, 1.0]"));
  EXPECT_EQ(j["config"]["composition_screening_starts"], 40);
  EXPECT_EQ(j["config"]["composition_screening_steps"], 50);
  EXPECT_FALSE(j["config"]["composition_screening_restoration"].get<bool>());
  EXPECT_EQ(j["config"]["screening_starts"], 0);
  ASSERT_EQ(j["runs"].size(), 2u);
  EXPECT_EQ(j["runs"][0]["solver"], "hybrid+sqp");
  EXPECT_TRUE(j["runs"][0]["feasible"].get<bool>());
  EXPECT_GE(j["runs"][0]["altitude_gain_m"].get<double>(), 0.99 * testing::kBestKnownS2GainM);
  const std::string md = read_text(dir.path() / "b" / "bench.md");
  EXPECT_NE(md.find("screened start (compositions): 40 random manoeuvres besides the start"),
            std::string::npos);
  EXPECT_NE(md.find("(a manoeuvre that would need the SQP's restoration phase drops out)"),
            std::string::npos);
}

// --budget fast in a list that mixes a composition with an NLP solver (so that a reference
// backend can sit in the same run): the composition gets the short global phase and reaches S1's
// best known cycle's band (measured 18.80 m, 4.3 % below it: asserted within 5 %); the SQP alone
// runs as with the default budget.
TEST(BenchCommand, FastBudgetAppliesToTheCompositionsInTheList) {
  ScratchDir dir("bench");
  const RunResult r = run_updraft({"bench", "--scenarios", "S1", "--solvers", "hybrid+sqp,sqp",
                                   "--budget", "fast", "--seeds", "1", "--out", "b"},
                                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = bench_json(dir, "b");
  EXPECT_EQ(j["config"]["budget"], "fast");
  EXPECT_EQ(j["config"]["hops"], 0);  // no --hops: the compositions take the budget's own
  EXPECT_EQ(j["config"]["composition_hops"], 2);
  // ... and its smoothing continuation (kFastCompositionPresmoothing), --presmooth not given.
  EXPECT_EQ(j["config"]["composition_presmoothing_m"], nlohmann::json::parse("[3.0, 1.0]"));
  EXPECT_EQ(j["config"]["presmoothing_m"], nlohmann::json::array());
  ASSERT_EQ(j["runs"].size(), 2u);
  for (const auto& run : j["runs"]) {
    ASSERT_TRUE(run["feasible"].get<bool>()) << run.dump();
    const double gain = run["altitude_gain_m"];
    if (run["solver"] == "hybrid+sqp") {
      EXPECT_GE(gain, 0.95 * testing::kBestKnownS1GainM);
    } else {
      EXPECT_GE(gain, 8.6);  // the floor of SqpSolvesBothPeriodicCycles
    }
  }
  EXPECT_NE(read_text(dir.path() / "b" / "bench.md")
                .find("fast (compositions; the other solvers default) budget; 1 thread(s); 1 "
                      "start(s) per run; basin hopping (compositions): stop after 2 hops without "
                      "improvement"),
            std::string::npos);
}

}  // namespace
}  // namespace updraft
