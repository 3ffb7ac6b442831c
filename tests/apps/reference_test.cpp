// updraft reference: the catalogue from the command line, its verdicts and exit codes.

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace updraft::apptest
