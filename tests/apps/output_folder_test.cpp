// Output folders: default names unique per run configuration and portable; an existing folder is
// replaced whole if updraft wrote it, refused otherwise (apps/updraft/output_folder.hpp,
// docs/usage.md "Output folders").

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "app_run.hpp"

namespace updraft {
namespace {

namespace fs = std::filesystem;

// The folders directly under DIR/out.
std::vector<std::string> out_folders(const fs::path& dir) { return apptest::entries(dir / "out"); }

TEST(OutputFolders, DefaultNamesDifferPerConfigurationAndArePortable) {
  ScratchDir dir("out_names");
  const std::vector<std::vector<std::string>> solves = {
      {"--solver", "pso", "--budget", "small"},
      {"--solver", "pso", "--budget", "small", "--seed", "2"},
      {"--solver", "pso", "--budget", "small", "--starts", "2"},
      {"--solver", "pso", "--budget", "small", "--guess", "random"},
      {"--solver", "pso", "--budget", "small", "--set", "glider.mass_kg=2"},
      {"--solver", "ds", "--budget", "small"},
      {"--solver", "nlopt:slsqp", "--budget", "small"},
      {"--solver", "pso+sqp", "--budget", "small"},
  };
  for (std::vector<std::string> args : solves) {
    args.insert(args.begin(), {"solve", "S1"});
    args.push_back("--quiet");
    const RunResult r = run_updraft(args, dir.path());
    ASSERT_NE(r.code, 2) << r.err;  // the small budget may end infeasible (exit 1): files written
  }
  const std::vector<std::vector<std::string>> benches = {
      {"--solvers", "pso"}, {"--solvers", "ds"}, {"--solvers", "pso", "--seed", "3"}};
  for (std::vector<std::string> args : benches) {
    args.insert(args.begin(), {"bench", "--scenarios", "S1", "--budget", "small", "--seeds", "1"});
    args.push_back("--quiet");
    const RunResult r = run_updraft(args, dir.path());
    ASSERT_EQ(r.code, 0) << r.err;
  }
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"mpc", "M1", "--duration", "0.5", "--quiet"},
        std::vector<std::string>{"mpc", "M1", "--duration", "0.5", "--set", "glider.cd0=0.02",
                                 "--quiet"},
        std::vector<std::string>{"simulate", "M1", "--quiet"},
        std::vector<std::string>{"simulate", "M1", "--set", "glider.cd0=0.02", "--quiet"}}) {
    const RunResult r = run_updraft(args, dir.path());
    ASSERT_EQ(r.code, 0) << r.err;
  }
  EXPECT_EQ(apptest::entries(dir.path()), std::vector<std::string>{"out"}) << "all under out/";
  const std::vector<std::string> folders = out_folders(dir.path());
  EXPECT_EQ(folders.size(), solves.size() + benches.size() + 4)
      << ::testing::PrintToString(folders);
  const std::regex portable("[A-Za-z0-9._-]+");
  for (const std::string& f : folders) EXPECT_TRUE(std::regex_match(f, portable)) << f;
  const std::set<std::string> names(folders.begin(), folders.end());
  EXPECT_TRUE(names.count("S1-pso-small-seed1")) << ::testing::PrintToString(folders);
  EXPECT_TRUE(names.count("S1-nlopt-slsqp-small-seed1")) << ::testing::PrintToString(folders);
  EXPECT_TRUE(names.count("S1-pso_sqp-small-seed1")) << ::testing::PrintToString(folders);
  EXPECT_TRUE(names.count("bench-S1-pso-small-seeds1-1")) << ::testing::PrintToString(folders);
  EXPECT_TRUE(names.count("bench-S1-pso-small-seeds3-3")) << ::testing::PrintToString(folders);
  EXPECT_TRUE(names.count("M1-mpc-0.5s")) << ::testing::PrintToString(folders);
  EXPECT_TRUE(names.count("M1")) << ::testing::PrintToString(folders);
  // The settings outside the name as settings_hash of the options given, after a '-'.
  EXPECT_TRUE(names.count("M1-mpc-0.5s-d29025fd")) << ::testing::PrintToString(folders);
  EXPECT_TRUE(names.count("M1-413a9528")) << ::testing::PrintToString(folders);
}

// A folder updraft wrote is replaced whole: the previous run's files (figures, a stale file, a
// killed run's temporaries) do not stay beside the new ones.
TEST(OutputFolders, AFolderUpdraftWroteIsReplacedWhole) {
  ScratchDir dir("out_replace");
  const RunResult first = run_updraft({"simulate", "S1", "--out", "run"}, dir.path());
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_TRUE(fs::exists(dir.path() / "run/.updraft-output"));
  std::ofstream(dir.path() / "run/stale.txt") << "from an earlier run\n";
  std::ofstream(dir.path() / "run/.result.json.tmp.1.0") << "a killed run's temporary\n";
  const RunResult second = run_updraft(
      {"solve", "S1", "--solver", "pso", "--budget", "small", "--out", "run"}, dir.path());
  ASSERT_EQ(second.code, 0) << second.err;
  EXPECT_EQ(apptest::entries(dir.path() / "run"),
            (std::vector<std::string>{".updraft-output", "result.json", "trajectory.csv"}));
  EXPECT_EQ(apptest::read_output_json(dir.path(), "run", "result.json")["solver"], "pso");
  // An empty folder is used as it is.
  fs::create_directory(dir.path() / "empty");
  EXPECT_EQ(run_updraft({"simulate", "S1", "--out", "empty"}, dir.path()).code, 0);
  EXPECT_TRUE(fs::exists(dir.path() / "empty/summary.json"));
}

// Any other non-empty folder is refused before the run, with one line, and left untouched.
TEST(OutputFolders, AFolderUpdraftDidNotWriteIsRefused) {
  ScratchDir dir("out_refuse");
  fs::create_directory(dir.path() / "mine");
  std::ofstream(dir.path() / "mine/notes.txt") << "keep me\n";
  const std::vector<std::vector<std::string>> runs = {
      {"simulate", "S1"},
      {"solve", "S1", "--solver", "pso", "--budget", "small"},
      {"bench", "--scenarios", "S1", "--solvers", "pso", "--budget", "small", "--seeds", "1"},
      {"mpc", "M1", "--duration", "0.5"},
      {"sensitivity", "--duration", "0.5"},
      {"trade-study", "mass"},
      {"static-soar"}};
  for (std::vector<std::string> args : runs) {
    SCOPED_TRACE(args.front());
    args.insert(args.end(), {"--out", "mine"});
    const RunResult r = run_updraft(args, dir.path());
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(r.err,
              "updraft: error: --out: 'mine' is a non-empty folder that updraft did not write; "
              "name a new or empty folder\n");
    EXPECT_EQ(apptest::entries(dir.path() / "mine"), std::vector<std::string>{"notes.txt"});
  }
}

}  // namespace
}  // namespace updraft
