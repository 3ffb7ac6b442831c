// updraft reference: the catalogue from the command line, its verdicts and exit codes.

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/app_run.hpp"

namespace updraft::apptest {
namespace {

TEST(ReferenceCommand, ListsTheCatalogue) {
  ScratchDir dir("reference");
  const RunResult r = run_updraft({"reference", "list"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* name : {"brachistochrone", "bryson-denham", "goddard", "particle-steering"})
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
}

TEST(ReferenceCommand, ReachesTheOptimumByCollocationAndWritesItsRuns) {
  ScratchDir dir("reference");
  const RunResult r = run_updraft({"reference", "brachistochrone", "--transcription",
                                   "hermite-simpson,ms", "--solver", "ipopt,sqp", "--out", "r"},
                                  dir.path());
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const nlohmann::json doc = read_output_json(dir.path(), "r", "reference.json");
  ASSERT_EQ(doc["runs"].size(), 4u);
  EXPECT_EQ(doc["missed"], 0);
  for (const auto& run : doc["runs"]) {
    EXPECT_EQ(run["verdict"], "ok") << run.dump();
    EXPECT_LE(run["relative_error"].get<double>(), run["tolerance"].get<double>());
    // Collocation rows carry the costates and the Hamiltonian: minimum time, free tf, H = -1.
    if (run["transcription"] == "ms") {
      EXPECT_FALSE(run.contains("multipliers"));
      continue;
    }
    const auto& m = run["multipliers"];
    ASSERT_TRUE(m["available"].get<bool>()) << run.dump();
    EXPECT_TRUE(m["tf_free"].get<bool>());
    EXPECT_FALSE(m["tf_at_bound"].get<bool>());
    EXPECT_EQ(m["hamiltonian_transversality"].get<double>(), -1.0);
    EXPECT_NEAR(m["hamiltonian_min"].get<double>(), -1.0, 1e-3);
    EXPECT_NEAR(m["hamiltonian_max"].get<double>(), -1.0, 1e-3);
    EXPECT_EQ(m["boundary"].size(), 2u);
    const auto& points = m["points"];
    ASSERT_EQ(points["costate"].size(), 3u);  // x, y, v
    EXPECT_EQ(points["costate"]["v"].size(), points["t"].size());
    EXPECT_EQ(points["hamiltonian"].size(), points["t"].size());
    // p_v(tf) = 0 (v(tf) free).
    EXPECT_NEAR(points["costate"]["v"].back().get<double>(), 0.0, 1e-3);
  }
}

// A grid too coarse for the published digits misses, exits 1, and says the RK4 grid's local
// error is above the tolerance.
TEST(ReferenceCommand, AMissedToleranceExitsOne) {
  ScratchDir dir("reference");
  const RunResult r = run_updraft(
      {"reference", "bryson-denham", "--transcription", "ms", "--solver", "ipopt", "--steps", "8"},
      dir.path());
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("MISSED"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("missed"), std::string::npos) << r.err;
}

TEST(ReferenceCommand, BadNamesAndFlagsExitTwo) {
  ScratchDir dir("reference");
  for (const std::vector<std::string>& args : {std::vector<std::string>{"reference", "zermelo"},
                                               {"reference", "goddard", "--transcription", "euler"},
                                               {"reference", "goddard", "--solver", "pso"},
                                               {"reference", "goddard", "--mesh-tolerance", "0"},
                                               {"reference", "goddard", "--steps", "0"}}) {
    const RunResult r = run_updraft(args, dir.path());
    EXPECT_EQ(r.code, 2) << args.back() << ": " << r.err;
    EXPECT_NE(r.err.find("reference"), std::string::npos) << r.err;
  }
}

// --option passes a backend's native option: Ipopt's max_iter = 3 ends the first mesh at its
// iteration limit after 3 iterations, which reference.json's run and its iteration log show;
// --verbose prints one line per iteration.
TEST(ReferenceCommand, BackendOptionsReachTheBackendAndTheLogIsKept) {
  ScratchDir dir("reference");
  const RunResult r =
      run_updraft({"reference", "brachistochrone", "--transcription", "hermite-simpson", "--solver",
                   "ipopt", "--option", "ipopt.max_iter=3", "--verbose", "--out", "r"},
                  dir.path());
  EXPECT_EQ(r.code, 1) << r.out << r.err;  // 3 iterations do not reach the optimum
  const nlohmann::json doc = read_output_json(dir.path(), "r", "reference.json");
  ASSERT_EQ(doc["runs"].size(), 1u);
  const auto& run = doc["runs"][0];
  EXPECT_EQ(run["iterations"], 3) << run.dump();
  const auto& log = run["iteration_log"];
  ASSERT_TRUE(log.is_array());
  int ipopt_iterations = 0;
  for (const auto& rec : log) {
    for (const char* key : {"phase", "iteration", "objective", "inf_pr", "inf_du", "step",
                            "regularization", "cost_evals", "grad_evals", "elapsed_s"})
      ASSERT_TRUE(rec.contains(key)) << key << " " << rec.dump();
    if (rec["phase"] != "mesh0/ipopt") continue;
    EXPECT_EQ(rec["iteration"].get<int>(), ipopt_iterations) << rec.dump();  // Ipopt's iter
    EXPECT_GE(rec["inf_du"].get<double>(), 0.0);
    EXPECT_GE(rec["inf_pr"].get<double>(), 0.0);
    ++ipopt_iterations;
  }
  EXPECT_EQ(ipopt_iterations, 4);  // Ipopt's iterations 0..3
  EXPECT_NE(r.err.find("[mesh0/ipopt] iter     3  f = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("inf_du = "), std::string::npos) << r.err;

  // The same run with a larger budget reaches the optimum: the option is what changed it.
  const RunResult ok = run_updraft(
      {"reference", "brachistochrone", "--transcription", "hermite-simpson", "--solver", "ipopt",
       "--option", "ipopt.max_iter=200", "--option", "ipopt.tol=1e-9", "--out", "ok"},
      dir.path());
  EXPECT_EQ(ok.code, 0) << ok.out << ok.err;
}

TEST(ReferenceCommand, UnknownBackendOptionsAndBadValuesExitTwo) {
  ScratchDir dir("reference");
  struct Case {
    const char* option;
    std::vector<std::string> expected;
  };
  for (const Case& c :
       {Case{"ipopt.tolerance=1e-9", {"ipopt", "tolerance", "unknown"}},
        Case{"ipopt.max_iter=many", {"max_iter", "many"}},
        Case{"ipopt.linear_solver=gauss", {"linear_solver", "gauss"}},
        Case{"nlopt.xtol=1", {"nlopt", "xtol", "unknown"}},
        Case{"nlopt.xtol_rel=-1", {"xtol_rel", "-1"}},
        Case{"sqp.tolerance=abc", {"sqp", "tolerance", "abc"}}, Case{"cplex.tol=1", {"cplex"}}}) {
    const RunResult r =
        run_updraft({"reference", "brachistochrone", "--transcription", "hermite-simpson",
                     "--solver", "ipopt", "--option", c.option, "--out", "x"},
                    dir.path());
    EXPECT_EQ(r.code, 2) << c.option << ": " << r.err;
    for (const std::string& word : c.expected)
      EXPECT_NE(r.err.find(word), std::string::npos) << c.option << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "x")) << c.option;
  }
}

}  // namespace
}  // namespace updraft::apptest
