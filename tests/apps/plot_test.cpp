// `updraft plot`, `solve --plot` and `mpc --plot`: every figure written, non-empty and of its kind
// (PNG at 300 dpi, PDF, compact SVG), the bounds and the wind gradient drawn, the all-or-nothing
// contract when gnuplot fails, exit 2 for bad directories, files and a missing gnuplot, and a solve
// that stands without gnuplot.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "apps/app_run.hpp"

namespace updraft {
namespace {

namespace fs = std::filesystem;

// The figures of a flight, each in every format.
std::vector<std::string> flight_figures() {
  std::vector<std::string> names;
  for (const char* figure : {"top_view", "side_view", "controls", "energy"}) {
    for (const char* ext : {".png", ".pdf", ".svg"}) names.push_back(std::string(figure) + ext);
  }
  return names;
}

void expect_figures(const fs::path& dir, const std::string& stdout_text) {
  for (const std::string& name : flight_figures()) {
    SCOPED_TRACE(name);
    const fs::path p = dir / name;
    EXPECT_EQ(apptest::figure_problem(
                  p, name == "top_view.svg" ? apptest::kMaxTopViewSvgBytes : apptest::kMaxSvgBytes),
              "");
    EXPECT_NE(stdout_text.find(p.filename().string()), std::string::npos) << stdout_text;
  }
}

using apptest::has_gnuplot;

// The kinds the checks of figure_problem tell apart: a file of another kind under a figure's name
// is refused (the plot tests can fail).
TEST(PlotCommand, FigureCheckRefusesOtherKinds) {
  ScratchDir dir("plot");
  const std::string filler(2000, 'x');
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir.path() / name, std::ios::binary) << text;
    return dir.path() / name;
  };
  EXPECT_NE(apptest::figure_problem(write("a.png", "%PDF-1.5" + filler)), "");
  EXPECT_NE(apptest::figure_problem(write("b.png", std::string("\x89PNG\r\n\x1a\n", 8) + filler)),
            "");  // no 300 dpi pHYs chunk
  EXPECT_NE(apptest::figure_problem(write("c.pdf", "<?xml?><svg>" + filler)), "");
  EXPECT_NE(apptest::figure_problem(write("d.svg", "<?xml?><html>" + filler + "</svg>")), "");
  EXPECT_NE(apptest::figure_problem(write("e.svg", "<?xml?><svg>" + filler + "</svg>"), 1000), "");
  EXPECT_EQ(apptest::figure_problem(write("f.svg", "<?xml?>\n<svg>" + filler + "</svg>")), "");
  EXPECT_NE(apptest::figure_problem(dir.path() / "missing.pdf"), "");
}

TEST(PlotCommand, SimulateOutputGetsPngPdfAndSvgFigures) {
  if (!has_gnuplot()) GTEST_SKIP() << "gnuplot not installed";
  ScratchDir dir("plot");
  ASSERT_EQ(run_updraft({"simulate", "S1", "--out", "sim"}, dir.path()).code, 0);
  const RunResult r = run_updraft({"plot", "sim"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  expect_figures(dir.path() / "sim", r.out);
  // The wind grid beside them: Wz of S1's thermal over its whole extent (1.6 r2 = 66 m around the
  // centre), a raster of about 100 cells a side.
  const std::string grid = read_text(dir.path() / "sim" / "wind_wz_grid.dat");
  EXPECT_NE(grid.find("scenario S1"), std::string::npos);
  EXPECT_NE(grid.find("\n-6"), std::string::npos);  // x from about -70 m
  const std::string gp = read_text(dir.path() / "sim" / "plot.gp");
  // The bounds of MODELS.md section 4 as dashed lines: |phi| <= 130 deg, |phidot| <= 45 deg/s,
  // -0.2 <= CL <= 1.2, |CLdot| <= 0.5 1/s, 3 <= V <= 30 m/s; the Okabe-Ito colours, no rainbow.
  for (const char* bound :
       {"-130 with lines dt 2", "130 with lines dt 2", "45 with lines dt 2", "-0.2 with lines dt 2",
        "1.2 with lines dt 2", "0.5 with lines dt 2", "3 with lines dt 2", "30 with lines dt 2"}) {
    EXPECT_NE(gp.find(bound), std::string::npos) << bound;
  }
  EXPECT_NE(gp.find("#D55E00"), std::string::npos);
  EXPECT_EQ(gp.find("rgbformulae"), std::string::npos);
  EXPECT_NE(gp.find("S1, initial guess"), std::string::npos);
  // Nothing temporary is left behind.
  for (const std::string& name : apptest::entries(dir.path() / "sim")) {
    EXPECT_EQ(name.find(".updraft-tmp."), std::string::npos) << name;
    EXPECT_EQ(name.find(".tmp."), std::string::npos) << name;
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
  // S2's wind gradient: the side view shades its layer, the top view names its direction.
  const std::string gp = read_text(dir.path() / "s" / "plot.gp");
  EXPECT_NE(gp.find("wind-gradient layer (4 to 9 m/s)"), std::string::npos);
  EXPECT_NE(gp.find("toward 180°"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir.path() / "s" / "wind_profile.dat"));
}

// The figures never fail a solve: without gnuplot the solve writes its files and exits 0, with one
// line saying why there are no figures.
TEST(PlotCommand, SolvePlotWithoutGnuplotStillSolves) {
  ScratchDir dir("plot");
  const RunResult r =
      run_updraft({"solve", "S1", "--solver", "ds", "--budget", "small", "--out", "s", "--plot"},
                  dir.path(), {"UPDRAFT_GNUPLOT=/nonexistent/gnuplot"});
  EXPECT_EQ(r.code, 0) << r.err;
  const std::string line =
      "updraft: note: no figures: cannot run '/nonexistent/gnuplot' (from UPDRAFT_GNUPLOT): not "
      "installed or not executable\n";
  EXPECT_NE(r.err.find(line), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("no figures"), r.err.rfind("no figures")) << r.err;
  EXPECT_EQ(apptest::entries(dir.path() / "s"),
            (std::vector<std::string>{".updraft-output", "result.json", "trajectory.csv"}));
}

// An mpc flight's figures draw the controller's plans and are titled as a closed-loop flight.
TEST(PlotCommand, MpcPlotDrawsThePlanHorizon) {
  if (!has_gnuplot()) GTEST_SKIP() << "gnuplot not installed";
  ScratchDir dir("plot");
  const RunResult r =
      run_updraft({"mpc", "M1", "--duration", "12", "--out", "m", "--plot"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  expect_figures(dir.path() / "m", r.out);
  // Plans at t = 0.05 s and 10.05 s (one per 10 s horizon), 201 states each.
  const apptest::CsvTable plans = read_csv_table(dir.path() / "m" / "plans.csv");
  ASSERT_EQ(plans.header, (std::vector<std::string>{"plan", "t", "x", "y", "h", "V"}));
  ASSERT_EQ(plans.rows.size(), 402u);
  EXPECT_EQ(plans.rows.front()[0], "0");
  EXPECT_EQ(plans.rows.back()[0], "1");
  EXPECT_NEAR(std::stod(plans.rows.back()[1]) - std::stod(plans.rows[201][1]), 10.0, 1e-9);
  const std::string gp = read_text(dir.path() / "m" / "plot.gp");
  EXPECT_NE(gp.find("plans (10 s horizon)"), std::string::npos);
  EXPECT_NE(gp.find("M1, receding-horizon flight"), std::string::npos);
  EXPECT_EQ(gp.find("initial guess"), std::string::npos);
}

// `mpc --estimate --plot` adds the estimate's figures: its centre's track over the true Wz field
// (the plant's thermal moved 15 m) and its errors against time; `updraft plot` redraws them.
TEST(PlotCommand, MpcEstimatePlotDrawsTheEstimateTrackAndErrors) {
  if (!has_gnuplot()) GTEST_SKIP() << "gnuplot not installed";
  ScratchDir dir("plot");
  const RunResult r = run_updraft({"mpc", "M3", "--duration", "4", "--estimate", "--plant",
                                   "thermal.x_center_m=15", "--out", "m", "--plot"},
                                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  expect_figures(dir.path() / "m", r.out);
  for (const char* figure : {"estimate_track", "estimate_errors"}) {
    for (const char* ext : {".png", ".pdf", ".svg"}) {
      const fs::path p = dir.path() / "m" / (std::string(figure) + ext);
      EXPECT_EQ(apptest::figure_problem(p, std::string(figure) == "estimate_track"
                                               ? apptest::kMaxTopViewSvgBytes
                                               : apptest::kMaxSvgBytes),
                "")
          << p;
      EXPECT_NE(r.out.find(p.filename().string()), std::string::npos) << r.out;
    }
  }
  const std::string gp = read_text(dir.path() / "m" / "plot.gp");
  EXPECT_NE(gp.find("'estimate_wz_grid.dat' using 1:2:3 with image"), std::string::npos);
  EXPECT_NE(gp.find("title 'true centre'"), std::string::npos);
  EXPECT_NE(gp.find("title 'estimate'"), std::string::npos);
  // The true field's thermal is the plant's: 15 m off the scenario's centre.
  const std::string grid = read_text(dir.path() / "m" / "estimate_wz_grid.dat");
  EXPECT_NE(grid.find("# x y Wz (m/s) of scenario M3"), std::string::npos);
  const std::string data = read_text(dir.path() / "m" / "estimate.dat");
  EXPECT_NE(data.find("\n0 "), std::string::npos);
  EXPECT_NE(data.find(" 15 0 "), std::string::npos) << data.substr(0, 300);
  // Without --estimate there are no estimate figures.
  const RunResult plain =
      run_updraft({"mpc", "M1", "--duration", "1", "--out", "p", "--plot"}, dir.path());
  ASSERT_EQ(plain.code, 0) << plain.err;
  EXPECT_FALSE(fs::exists(dir.path() / "p" / "estimate_track.png"));
  // A broken estimate.csv is refused by `updraft plot` with one line, exit 2.
  std::ofstream(dir.path() / "m" / "estimate.csv") << "t,x\n";
  const RunResult bad = run_updraft({"plot", "m"}, dir.path());
  EXPECT_EQ(bad.code, 2) << bad.err;
  EXPECT_NE(bad.err.find("estimate.csv:1: expected the header"), std::string::npos) << bad.err;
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
