// `updraft sensitivity`: the table written as Markdown, CSV and JSON with every seed case, the
// figure, and --no-estimate (the study's numbers: tests/studies/sensitivity_test.cpp).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "apps/app_run.hpp"

namespace updraft {
namespace {

namespace fs = std::filesystem;
using apptest::has_gnuplot;

// `sensitivity` writes its table three ways and its figure: 44 cases, seed / ours / with
// estimation, the breach flag columns.
TEST(SensitivityCli, WritesTheTableThreeWaysAndItsFigure) {
  ScratchDir dir("plot");
  const RunResult r = run_updraft({"sensitivity", "--duration", "0.5", "--out", "s"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path out = dir.path() / "s";
  for (const char* name : {"sensitivity.md", "sensitivity.csv", "sensitivity.json"}) {
    EXPECT_TRUE(fs::is_regular_file(out / name)) << name;
    EXPECT_NE(r.out.find(name), std::string::npos) << r.out;
  }
  const apptest::CsvTable csv = read_csv_table(out / "sensitivity.csv");
  ASSERT_EQ(csv.rows.size(), 44u);
  EXPECT_EQ(csv.number(5, "seed_gain_m"), -34.927);
  EXPECT_GE(csv.column("estimated_gain_m"), 0);
  EXPECT_EQ(csv.rows[5].at(csv.column("breach")), "0");
  const nlohmann::json j = nlohmann::json::parse(read_text(out / "sensitivity.json"));
  EXPECT_EQ(j["cases"].size(), 44u);
  EXPECT_TRUE(j["with_estimation"].get<bool>());
  EXPECT_EQ(j["cases_breaching_airspeed_bound"], 0);
  const std::string md = read_text(out / "sensitivity.md");
  EXPECT_NE(md.find("| seed (m) | ours (m) | min V | with estimation (m) | min V | flag |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| 3-11 | k ratio | 2 | 36.0991 |"), std::string::npos) << md;
  if (has_gnuplot()) {
    for (const char* ext : {".png", ".pdf", ".svg"})
      EXPECT_EQ(apptest::figure_problem(out / (std::string("sensitivity") + ext)), "") << ext;
  }
  // --no-estimate: the seed's way only, the estimation columns empty.
  const RunResult seed_only =
      run_updraft({"sensitivity", "--duration", "0.5", "--no-estimate", "--out", "t"}, dir.path());
  ASSERT_EQ(seed_only.code, 0) << seed_only.err;
  const nlohmann::json k = nlohmann::json::parse(read_text(dir.path() / "t" / "sensitivity.json"));
  EXPECT_FALSE(k["with_estimation"].get<bool>());
  EXPECT_FALSE(k["cases"][0].contains("with_estimation"));
}

}  // namespace
}  // namespace updraft
