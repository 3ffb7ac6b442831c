// The benchmark harness as a library: two reference-catalogue problems x two NLP backends
// (records, the problems' own feasibility check, ratios to the baseline, the rendered files), the
// statistics of minimized and maximized objectives, and option checks.

#include "updraft/studies/bench.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

#include "updraft/problems/reference/catalogue.hpp"
#include "updraft/studies/ocp_bench.hpp"

namespace updraft::studies {
namespace {

// Lines of `text`.
int line_count(const std::string& text) {
  int n = 0;
  for (const char c : text) n += c == '\n' ? 1 : 0;
  return n;
}

TEST(Bench, CatalogueProblemsOnTwoBackends) {
  Bench bench;
  bench.add_problem(
      std::make_shared<OcpBenchProblem>(ocp_bench_spec(reference::bryson_denham(200))));
  bench.add_problem(
      std::make_shared<OcpBenchProblem>(ocp_bench_spec(reference::brachistochrone(60))));
  BenchOptions options;
  options.solvers = {"ipopt", "sqp"};
  options.seeds = {1, 2};
  int reported = 0;
  options.on_record = [&reported](const std::vector<BenchRecord>& records, int total) {
    EXPECT_EQ(total, 8);
    EXPECT_EQ(static_cast<int>(records.size()), ++reported);
  };
  const BenchReport report = bench.run(options);
  ASSERT_EQ(report.records.size(), 8u);
  EXPECT_EQ(reported, 8);
  // Problem-major, then solver, then seed.
  EXPECT_EQ(report.records[0].problem, report.problems[0]->name());
  EXPECT_EQ(report.records[0].solver, "ipopt");
  EXPECT_EQ(report.records[1].seed, 2u);
  EXPECT_EQ(report.records[2].solver, "sqp");
  for (const BenchRecord& r : report.records) {
    SCOPED_TRACE(r.problem + " " + r.solver);
    EXPECT_TRUE(r.usable) << r.status;
    EXPECT_TRUE(r.feasible);
    const auto known = report.problems[r.problem == report.problems[0]->name() ? 0 : 1]->known_best();
    ASSERT_TRUE(known.has_value());
    EXPECT_NEAR(r.objective, known->first, 1e-2 * std::max(1.0, std::abs(known->first)));
    EXPECT_GT(r.wall_time_s, 0.0);
    EXPECT_GT(r.cost_evals, 0);
    ASSERT_EQ(r.figures.size(), 1u);
    EXPECT_EQ(r.figures[0].first, "violation");
    EXPECT_LE(r.figures[0].second, 1e-6);
  }
  ASSERT_EQ(report.stats.size(), 4u);
  for (const BenchStats& s : report.stats) {
    EXPECT_EQ(s.runs, 2);
    EXPECT_EQ(s.feasible, 2);
    EXPECT_DOUBLE_EQ(s.success_rate, 1.0);
    EXPECT_TRUE(std::isfinite(s.time_ratio_to_baseline));
    if (s.solver == "ipopt") EXPECT_DOUBLE_EQ(s.time_ratio_to_baseline, 1.0);
    // Minimized: the gap is positive when the method's value lies above the best known.
    EXPECT_LT(std::abs(s.gap_to_best_pct), 1.0);
  }
  ASSERT_EQ(report.best.size(), 2u);
  EXPECT_TRUE(report.best[0].found);

  const nlohmann::ordered_json j = bench_json(report);
  EXPECT_EQ(j["config"]["solvers"].size(), 2u);
  EXPECT_EQ(j["config"]["baseline_solver"], "ipopt");
  EXPECT_EQ(j["runs"].size(), 8u);
  EXPECT_TRUE(j["runs"][0].contains("objective"));
  EXPECT_TRUE(j["runs"][0].contains("violation"));
  EXPECT_FALSE(j["runs"][0].contains("guess"));  // one guess only
  EXPECT_TRUE(j["summary"][0].contains("time_ratio_to_ipopt"));
  EXPECT_TRUE(j["summary"][0].contains("objective_median"));
  EXPECT_EQ(j["best_feasible"].size(), 2u);

  const std::string csv = bench_csv(report);
  EXPECT_EQ(line_count(csv), 9);  // header + 8 runs
  EXPECT_EQ(csv.rfind("scenario,solver,seed,status,usable,feasible,objective,violation,", 0), 0u);

  const std::string md = bench_markdown(report);
  EXPECT_EQ(md.rfind("# updraft bench\n\n", 0), 0u);
  for (const auto& p : report.problems) {
    EXPECT_NE(md.find("\n## " + p->name() + "\n"), std::string::npos) << md;
  }
  EXPECT_NE(md.find("| time / ipopt |"), std::string::npos);
  EXPECT_NE(md.find("| sqp | 2 | 2/2 (100%) |"), std::string::npos) << md;
}

// A problem with a fixed table of outcomes per (solver, seed), to check the statistics.
class TableProblem : public BenchProblem {
 public:
  explicit TableProblem(ObjectiveSense sense) : sense_(sense) {}
  std::string name() const override {
    return sense_ == ObjectiveSense::kMaximize ? "max" : "min";
  }
  BenchObjective objective() const override {
    BenchObjective o;
    o.sense = sense_;
    o.key = "value_m";
    o.stem = "value";
    o.unit = "m";
    return o;
  }
  std::optional<std::pair<double, std::string>> known_best() const override {
    return std::make_pair(10.0, "recorded");
  }
  BenchRecord run(const BenchCase& c) const override {
    BenchRecord r;
    r.status = "CONVERGED";
    r.usable = true;
    r.feasible = c.seed != 3;  // seed 3: infeasible, its value does not count
    r.objective = (c.solver == "a" ? 9.0 : 11.0) + 0.1 * static_cast<double>(c.seed);
    r.wall_time_s = c.solver == "a" ? 1.0 : 4.0;
    return r;
  }

 private:
  ObjectiveSense sense_;
};

TEST(Bench, StatisticsFollowTheObjectiveSense) {
  Bench bench;
  bench.add_problem(std::make_shared<TableProblem>(ObjectiveSense::kMaximize));
  bench.add_problem(std::make_shared<TableProblem>(ObjectiveSense::kMinimize));
  BenchOptions options;
  options.solvers = {"a", "b"};
  options.seeds = {1, 2, 3};
  options.baseline_solver = "a";
  const BenchReport report = bench.run(options);
  ASSERT_EQ(report.stats.size(), 4u);
  const BenchStats& max_a = report.stats[0];
  const BenchStats& max_b = report.stats[1];
  const BenchStats& min_a = report.stats[2];
  EXPECT_EQ(max_a.feasible, 2);
  EXPECT_DOUBLE_EQ(max_a.objective_best, 9.2);
  EXPECT_DOUBLE_EQ(min_a.objective_best, 9.1);
  EXPECT_DOUBLE_EQ(max_b.time_ratio_to_baseline, 4.0);
  // Maximized: the run's 11.2 beats the recorded 10, so it becomes the best known.
  EXPECT_DOUBLE_EQ(report.best[0].best_known, 11.2);
  EXPECT_EQ(report.best[0].best_known_source, "this run (b, seed 2)");
  EXPECT_NEAR(max_a.gap_to_best_pct, (11.2 - 9.2) / 11.2 * 100.0, 1e-12);
  // Minimized: 9.1 beats the recorded 10.
  EXPECT_DOUBLE_EQ(report.best[1].best_known, 9.1);
  EXPECT_NEAR(min_a.gap_to_best_pct, 0.0, 1e-12);
  EXPECT_NEAR(report.stats[3].gap_median_pct, (11.15 - 9.1) / 9.1 * 100.0, 1e-12);
  const nlohmann::ordered_json j = bench_json(report);
  EXPECT_DOUBLE_EQ(j["summary"][0]["value_best_m"].get<double>(), 9.2);
  EXPECT_DOUBLE_EQ(j["best_feasible"][0]["best_known_m"].get<double>(), 11.2);
  EXPECT_TRUE(j["summary"][0].contains("time_ratio_to_a"));
}

TEST(Bench, RefusesInvalidOptionsAndDuplicateProblems) {
  Bench bench;
  EXPECT_THROW(bench.run(BenchOptions{}), std::invalid_argument);
  bench.add_problem(std::make_shared<TableProblem>(ObjectiveSense::kMaximize));
  EXPECT_THROW(bench.add_problem(std::make_shared<TableProblem>(ObjectiveSense::kMaximize)),
               std::invalid_argument);
  BenchOptions options;
  EXPECT_EQ(options.validate(), "solvers: at least one is needed");
  options.solvers = {"a", "a"};
  EXPECT_EQ(options.validate(), "solvers: a name is listed twice");
  options.solvers = {"a"};
  options.seeds = {};
  EXPECT_EQ(options.validate(), "seeds: at least one is needed");
  options.seeds = {1};
  EXPECT_EQ(options.validate(), "");
  EXPECT_EQ(bench.run(options).records.size(), 1u);
}

TEST(OcpBench, RefusesUnknownSolversAndGuesses) {
  const OcpBenchProblem p(ocp_bench_spec(reference::brachistochrone(20)));
  EXPECT_THROW(p.run({"pso", 1, "default"}), std::invalid_argument);
  EXPECT_THROW(p.run({"ipopt", 1, "nearby"}), std::invalid_argument);
  OcpBenchSpec bad = ocp_bench_spec(reference::brachistochrone(20));
  bad.single_shooting_guess.resize(1);
  EXPECT_THROW(OcpBenchProblem{bad}, std::invalid_argument);
}

TEST(OcpBench, RandomGuessesAreSeededAndJudgedByTheProblem) {
  const OcpBenchProblem p(ocp_bench_spec(reference::brachistochrone(30)));
  const BenchRecord a = p.run({"ipopt", 7, "random"});
  const BenchRecord b = p.run({"ipopt", 7, "random"});
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.objective, b.objective);  // same seed, same start, same solve
  if (a.feasible) EXPECT_LE(a.figures[0].second, 1e-6);
}

}  // namespace
}  // namespace updraft::studies
