// The readers of the files `updraft` takes back (apps/updraft/input_files.cpp): --guess result.json
// files, and the trajectory.csv / result.json that `plot` reads. Each input refused by a one-line
// UsageError naming the file; the inputs the fuzz harnesses (fuzz/) found are kept here.

#include "input_files.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "command.hpp"

namespace updraft::cli {
namespace {

namespace fs = std::filesystem;

std::string read_source_file(const std::string& relative) {
  std::ifstream in(fs::path(UPDRAFT_SOURCE_DIR) / relative, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The UsageError message of f(), or "no error".
template <class F>
std::string refusal(F&& f) {
  try {
    f();
  } catch (const UsageError& e) {
    return e.what();
  }
  return "no error";
}

TEST(GuessFile, BestCycleIsReadBack) {
  const ScenarioProblem s1 = build_problem(load_scenario("S1"));
  const Vector v = parse_guess_json(read_source_file("docs/s1_best_cycle.json"), "s1.json", s1);
  ASSERT_EQ(v.size(), s1.guess.size());
  EXPECT_TRUE(v.allFinite());
}

TEST(GuessFile, BadContentIsRefusedInOneLineNamingTheFile) {
  const ScenarioProblem s1 = build_problem(load_scenario("S1"));
  auto message = [&](const std::string& text) {
    return refusal([&] { parse_guess_json(text, "g.json", s1); });
  };
  for (const auto& [text, fragment] : std::vector<std::pair<std::string, std::string>>{
           {"", "--guess g.json: not a JSON result file"},
           {"[1, 2]", "has no \"solution\""},
           {"{\"solution\": 3}", "\"solution\" is not an array"},
           {"{\"solution\": [1, 2]}", "\"solution\" has 2 numbers, this scenario has 36"},
           {"{\"solution\": [1e999]}", "has a number that is not finite"},
       }) {
    SCOPED_TRACE(text);
    const std::string m = message(text);
    EXPECT_NE(m.find(fragment), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

TEST(TrajectoryCsv, ColumnsAreFoundByName) {
  const TrajectoryColumns c = parse_trajectory_csv(
      "x,t,Wz,CL,phi,h,y,V,gamma,psi,Wx,Wy\n1,0,0,1,0,50,2,9,0,0,0,0\n\n"
      "2,0.1,0.5,1.1,0.1,51,2,9.5,0.1,0.2,-4,0\n",
      "trajectory.csv");
  ASSERT_EQ(c.t.size(), 2u);
  EXPECT_EQ(c.t[1], 0.1);
  EXPECT_EQ(c.h[1], 51.0);
  EXPECT_EQ(c.wz[1], 0.5);
  EXPECT_EQ(c.v[1], 9.5);
  EXPECT_EQ(c.psi[1], 0.2);
  EXPECT_EQ(c.wx[1], -4.0);
}

TEST(TrajectoryCsv, BadContentIsRefusedInOneLineNamingFileAndLine) {
  auto message = [](const std::string& text) {
    return refusal([&] { parse_trajectory_csv(text, "t.csv"); });
  };
  EXPECT_EQ(message(""), "t.csv: empty file");
  EXPECT_EQ(message("t,x\n"), "t.csv:1: the header has no column 'y' (got 't,x')");
  EXPECT_EQ(message("t,x,y,h,phi,CL,Wz\n"),
            "t.csv:1: the header has no column 'V' (got 't,x,y,h,phi,CL,Wz')");
  const std::string header = "t,x,y,h,V,gamma,psi,phi,CL,Wx,Wy,Wz\n";
  EXPECT_EQ(message(header + "0,0,0,0,0,0,0,0,0,0,0\n"), "t.csv:2: expected 12 columns, got 11");
  EXPECT_EQ(message(header + "0,0,0,nan,0,0,0,0,0,0,0,0\n"),
            "t.csv:2: column 'h' must be a finite number, got 'nan'");
  EXPECT_EQ(message(header + "0,0,0,0,0,0,0,0,0,0,0,0\n"), "t.csv: needs at least 2 rows, got 1");
}

TEST(PlansCsv, RowsAreReadAndBadContentIsRefusedInOneLine) {
  const auto rows = parse_plans_csv("plan,t,x,y,h,V\n0,0,1,2,3,4\n\n0,0.05,1.5,2,3,4.1\n", "p.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1][1], 0.05);
  EXPECT_EQ(rows[1][5], 4.1);
  auto message = [](const std::string& text) {
    return refusal([&] { parse_plans_csv(text, "p.csv"); });
  };
  EXPECT_EQ(message("t,x\n"), "p.csv:1: expected the header 'plan,t,x,y,h,V', got 't,x'");
  EXPECT_EQ(message("plan,t,x,y,h,V\n0,0,1,2,3\n"), "p.csv:2: expected 6 columns");
  EXPECT_EQ(message("plan,t,x,y,h,V\n0,0,1,2,3,4,5\n"), "p.csv:2: expected 6 columns");
  EXPECT_EQ(message("plan,t,x,y,h,V\n0,inf,1,2,3,4\n"),
            "p.csv:2: cell 2 must be a finite number, got 'inf'");
}

TEST(EstimateCsv, RowsAreReadAndBadContentIsRefusedInOneLine) {
  const std::string header =
      "t,x_center_est,y_center_est,strength_est,radius_est,x_center,y_center,strength,radius,"
      "centre_error\n";
  const auto rows =
      parse_estimate_csv(header + "0,1,2,3,30,5,6,2,30,4\n\n0.05,1,2,3,31,5,6,2,30,4.5\n", "e.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1][0], 0.05);
  EXPECT_EQ(rows[1][4], 31.0);
  EXPECT_EQ(rows[1][9], 4.5);
  auto message = [](const std::string& text) {
    return refusal([&] { parse_estimate_csv(text, "e.csv"); });
  };
  EXPECT_EQ(message("t,x\n"), "e.csv:1: expected the header '" +
                                  header.substr(0, header.size() - 1) + "', got 't,x'");
  EXPECT_EQ(message(header), "e.csv: needs at least 1 row, got 0");
  EXPECT_EQ(message(header + "0,1,2,3,30,5,6,2,30\n"), "e.csv:2: expected 10 columns");
  EXPECT_EQ(message(header + "0,1,2,3,30,5,6,2,30,nan\n"),
            "e.csv:2: cell 10 must be a finite number, got 'nan'");
}

TEST(RunDetails, ResultAndSummaryGiveTheTitle) {
  EXPECT_EQ(describe_run_json(R"({"scenario": "S1", "solver": "sqp", "seed": 3,
                                  "altitude_gain_m": 18.8, "tf_s": 20, "feasible": true})"),
            "S1, sqp seed 3, gain 18.80 m in 20.00 s, feasible");
  EXPECT_EQ(describe_run_json(R"({"scenario": "S2", "tf_s": 9.5})"), "S2, initial guess in 9.50 s");
  EXPECT_EQ(describe_run_json(R"({"scenario": "M1", "updates": 1200, "altitude_gain_m": 12.5})"),
            "M1, receding-horizon flight, gain 12.50 m");
  EXPECT_EQ(describe_run_json("not json"), std::nullopt);
  EXPECT_EQ(describe_run_json("[1]"), std::nullopt);
}

// Found by fuzz/plot_inputs_fuzzer: a member of another type (here "solver" a number) threw
// json::type_error out of `updraft plot` (exit 1, "internal error"); a string member with a
// newline would have split the gnuplot script's title line.
TEST(RunDetails, MembersOfAnotherTypeAreShownAsUnknown) {
  EXPECT_EQ(describe_run_json(R"({"scenario": "S1", "solver": 68698796038, "tf_s": 20})"),
            "S1, ? seed ? in 20.00 s");
  EXPECT_EQ(describe_run_json(R"({"scenario": 5, "solver": ["sqp"], "seed": "x"})"),
            "?, ? seed \"x\"");
  EXPECT_EQ(describe_run_json(R"j({"scenario": "S1\nsystem('true')"})j"),
            "S1 system('true'), initial guess");
}

}  // namespace
}  // namespace updraft::cli
