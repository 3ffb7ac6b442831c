// `updraft plot`: figures of a simulate output (PNG signature, SVG text), the all-or-nothing
// contract when gnuplot fails, and exit 2 for bad directories, files and a missing gnuplot.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "apps/app_run.hpp"

namespace updraft {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kFigures = {"altitude_wind.png", "altitude_wind.svg",
                                           "bank_lift.png",     "bank_lift.svg",
                                           "top_view.png",      "top_view.svg"};

void expect_figures(const fs::path& dir, const std::string& stdout_text) {
  for (const std::string& name : kFigures) {
    SCOPED_TRACE(name);
    const fs::path p = dir / name;
    ASSERT_TRUE(fs::exists(p));
    const std::string data = read_text(p);
    ASSERT_GT(data.size(), 1000u);
    if (name.ends_with(".png")) {
      EXPECT_EQ(data.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    } else {
      EXPECT_NE(data.find("<svg"), std::string::npos);
      EXPECT_NE(data.find("</svg>"), std::string::npos);
    }
    EXPECT_NE(stdout_text.find(p.filename().string()), std::string::npos) << stdout_text;
  }
}

bool has_gnuplot() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

TEST(PlotCommand, SimulateOutputGetsPngAndSvgFigures) {
  if (!has_gnuplot()) GTEST_SKIP() << "gnuplot not installed";
  ScratchDir dir("plot");
  ASSERT_EQ(run_updraft({"simulate", "S1", "--out", "sim"}, dir.path()).code, 0);
  const RunResult r = run_updraft({"plot", "sim"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  expect_figures(dir.path() / "sim", r.out);
  // The wind grid beside them: Wz of S1's thermal, 101 x 101 points, peak near the core.
  const std::string grid = read_text(dir.path() / "sim" / "wind_wz_grid.dat");
  EXPECT_NE(grid.find("scenario S1"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir.path() / "sim" / "plot.gp"));
  // Nothing temporary is left behind.
  for (const std::string& name : apptest::entries(dir.path() / "sim")) {
    EXPECT_EQ(name.find(".updraft-plot-"), std::string::npos) << name;
  }
}

TEST(PlotCommand, SolvePlotRendersAfterSolving) {
  if (!has_gnuplot()) GTEST_SKIP() << "gnuplot not installed";
  ScratchDir dir("plot");
  const RunResult r = run_updraft(
      {"solve", "S2", "--solver", "ds", "--budget", "small", "--out", "s", "--plot"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  expect_figures(dir.path() / "s", r.out);
  EXPECT_TRUE(fs::exists(dir.path() / "s" / "result.json"));
}

TEST(PlotCommand, BadInputExitsTwo) {
  ScratchDir dir("plot");
  auto expect_two = [&](const RunResult& r, const std::string& fragment) {
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("updraft: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
  };
  expect_two(run_updraft({"plot", "nosuch"}, dir.path()), "nosuch: not a directory");
  fs::create_directories(dir.path() / "empty");
  expect_two(run_updraft({"plot", "empty"}, dir.path()), "trajectory.csv: no such file");
  ASSERT_EQ(run_updraft({"simulate", "S1", "--out", "sim"}, dir.path()).code, 0);
  // A non-finite number in the trajectory names the file, line and column.
  fs::create_directories(dir.path() / "bad");
  {
    std::ifstream in(dir.path() / "sim" / "trajectory.csv");
    std::ofstream out(dir.path() / "bad" / "trajectory.csv");
    std::string line;
    for (int k = 0; std::getline(in, line); ++k) {
      if (k == 3) line = "0.1,0,0,nan,9,0,0,0.7,1.2,0,0,1";
      out << line << "\n";
    }
  }
  expect_two(run_updraft({"plot", "bad"}, dir.path()), "trajectory.csv:4: column 'h'");
  EXPECT_EQ(apptest::entries(dir.path() / "bad"), std::vector<std::string>{"trajectory.csv"});
  // No gnuplot: exit 2 naming the program; nothing written.
  expect_two(run_updraft({"plot", "sim"}, dir.path(), {"UPDRAFT_GNUPLOT=/nonexistent/gnuplot"}),
             "/nonexistent/gnuplot");
  expect_two(run_updraft({"plot", "sim"}, dir.path(), {"PATH=/nonexistent"}),
             "cannot run 'gnuplot': not installed");
  EXPECT_EQ(apptest::entries(dir.path() / "sim"),
            (std::vector<std::string>{".updraft-output", "summary.json", "trajectory.csv"}));
}

TEST(PlotCommand, FailingGnuplotExitsOneAndWritesNothing) {
  ScratchDir dir("plot");
  ASSERT_EQ(run_updraft({"simulate", "S1", "--out", "sim"}, dir.path()).code, 0);
  const RunResult r = run_updraft({"plot", "sim"}, dir.path(), {"UPDRAFT_GNUPLOT=/bin/false"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("failed with exit code 1"), std::string::npos) << r.err;
  EXPECT_EQ(apptest::entries(dir.path() / "sim"),
            (std::vector<std::string>{".updraft-output", "summary.json", "trajectory.csv"}));
}

}  // namespace
}  // namespace updraft
