// `updraft solve --transcription hermite-simpson|radau|trapezoidal` end to end: the result.json
// verdict, mesh history and re-integrated trajectory.csv of a small S1 mesh; bad flags refused
// with exit code 2 and one line.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/app_run.hpp"

namespace updraft {
namespace {

TEST(SolveCollocationCommand, S1HermiteSimpsonWritesTheVerdictAndTheMeshHistory) {
  ScratchDir dir("solvecoll");
  const RunResult r =
      run_updraft({"solve", "S1", "--transcription", "hermite-simpson", "--intervals", "30",
                   "--max-refinements", "1", "--solver", "ipopt", "--out", "res", "--verbose"},
                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = apptest::read_output_json(dir.path(), "res", "result.json");
  EXPECT_EQ(j["transcription"], "hermite-simpson");
  // --verbose: one line per iteration of every mesh's solve; result.json keeps the records, their
  // phases prefixed by the mesh, as many as the meshes' iterations plus each solve's record 0.
  EXPECT_NE(r.err.find("[mesh0/ipopt] iter     1 "), std::string::npos) << r.err;
  const auto& log = j["iteration_log"];
  ASSERT_GE(log.size(), 2u);
  EXPECT_EQ(log[0]["phase"], "mesh0/ipopt");
  EXPECT_EQ(log[0]["iteration"], 0);
  long iterations_on_meshes = 0;
  for (const auto& m : j["mesh"]["history"]) iterations_on_meshes += m["iterations"].get<long>();
  EXPECT_EQ(static_cast<long>(log.size()),
            iterations_on_meshes + static_cast<long>(j["mesh"]["history"].size()));
  EXPECT_EQ(log.back()["phase"],
            "mesh" + std::to_string(j["mesh"]["history"].size() - 1) + "/ipopt");
  EXPECT_EQ(j["solver"], "ipopt");
  EXPECT_TRUE(j["usable"].get<bool>());
  EXPECT_TRUE(j["feasible"].get<bool>()) << j["violation"];
  EXPECT_TRUE(j["bounds_held"].get<bool>());
  EXPECT_TRUE(j["reintegrated"]["closes"].get<bool>());
  EXPECT_EQ(j["reintegrated"]["altitude_gain_m"], j["altitude_gain_m"]);
  EXPECT_GT(j["altitude_gain_m"].get<double>(), 15.0);
  const auto& mesh = j["mesh"];
  ASSERT_GE(mesh["history"].size(), 1u);
  EXPECT_LE(mesh["history"].size(), 2u);  // the first mesh and at most one refinement
  EXPECT_EQ(mesh["history"][0]["intervals"], 30);
  EXPECT_EQ(mesh["history"].back()["intervals"], mesh["intervals"]);
  EXPECT_EQ(mesh["history"].back()["max_error"], mesh["max_error"]);
  EXPECT_GT(mesh["max_error"].get<double>(), 0.0);
  // The costates of the six states at every point, the boundary (periodicity) and
  // periodic-control multipliers, and the Hamiltonian; S1's tf ends on its upper bound, so the
  // transversality value does not apply (tf_at_bound).
  const auto& m = j["multipliers"];
  ASSERT_TRUE(m["available"].get<bool>());
  EXPECT_TRUE(m["tf_free"].get<bool>());
  EXPECT_EQ(m["tf_at_bound"].get<bool>(), std::abs(j["tf_s"].get<double>() - 20.0) < 1e-6);
  EXPECT_EQ(m["boundary"].size(), 5u);
  EXPECT_EQ(m["periodic_controls"].size(), 4u);
  EXPECT_EQ(m["points"]["costate"].size(), 6u);
  EXPECT_EQ(m["points"]["hamiltonian"].size(), m["points"]["t"].size());
  EXPECT_LE(m["hamiltonian_min"].get<double>(), m["hamiltonian_max"].get<double>());
  // trajectory.csv is the re-integrated cycle: its gain is the verdict's.
  const apptest::CsvTable t = apptest::read_csv_table(dir.path() / "res" / "trajectory.csv");
  ASSERT_GE(t.rows.size(), 2u);
  EXPECT_NEAR(t.number(t.rows.size() - 1, "h") - t.number(0, "h"),
              j["altitude_gain_m"].get<double>(), 1e-6);
  EXPECT_NEAR(t.number(t.rows.size() - 1, "t"), j["tf_s"].get<double>(), 1e-9);
}

// --guess FILE of a collocation solve: its own result.json (the mesh's "breaks" and z) or
// trajectory.csv, resampled onto the first mesh, starts next to the cycle it came from; another
// method and mesh take it too; a bad file is refused with exit 2, one line and no output folder.
TEST(SolveCollocationCommand, GuessFromAResultJsonOrTrajectoryCsvOfAnyMesh) {
  ScratchDir dir("solvecoll");
  const std::vector<std::string> base = {
      "solve",    "S1",    "--transcription",   "hermite-simpson",
      "--solver", "ipopt", "--max-refinements", "0"};
  auto run = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = base;
    args.insert(args.end(), extra.begin(), extra.end());
    return run_updraft(args, dir.path());
  };
  RunResult r = run({"--intervals", "40", "--out", "cold"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json cold = apptest::read_output_json(dir.path(), "cold", "result.json");
  ASSERT_EQ(cold["mesh"]["breaks"].size(), 41u);
  const double gain = cold["collocated_altitude_gain_m"].get<double>();
  const int cold_iterations = cold["iterations"].get<int>();

  for (const std::string file : {"cold/result.json", "cold/trajectory.csv"}) {
    SCOPED_TRACE(file);
    const std::string out = file == "cold/result.json" ? "warm_json" : "warm_csv";
    r = run({"--intervals", "40", "--guess", (dir.path() / file).string(), "--out", out});
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json warm = apptest::read_output_json(dir.path(), out, "result.json");
    EXPECT_TRUE(warm["usable"].get<bool>());
    EXPECT_NEAR(warm["collocated_altitude_gain_m"].get<double>(), gain, 1e-3);
    EXPECT_LT(warm["iterations"].get<int>(), cold_iterations / 2);
  }
  // Another method and mesh from the Hermite-Simpson result.
  {
    std::vector<std::string> args = {
        "solve",       "S1",    "--transcription",   "radau",
        "--solver",    "ipopt", "--max-refinements", "0",
        "--intervals", "30",    "--guess",           (dir.path() / "cold/result.json").string(),
        "--out",       "radau"};
    r = run_updraft(args, dir.path());
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json radau = apptest::read_output_json(dir.path(), "radau", "result.json");
    EXPECT_TRUE(radau["usable"].get<bool>());
    EXPECT_NEAR(radau["collocated_altitude_gain_m"].get<double>(), gain, 0.2);
  }

  // Bad files.
  nlohmann::json no_breaks = cold;
  no_breaks["mesh"].erase("breaks");
  nlohmann::json short_solution = cold;
  short_solution["solution"].erase(short_solution["solution"].size() - 1);
  nlohmann::json bad_number = cold;
  bad_number["solution"][3] = "x";
  const std::string csv = apptest::read_text(dir.path() / "cold" / "trajectory.csv");
  std::string shifted = csv;  // t starting at 0.5: the first data row's t
  shifted.replace(shifted.find('\n') + 1, 1, "0.5");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"no_breaks.json", no_breaks.dump()},
      {"short.json", short_solution.dump()},
      {"bad_number.json", bad_number.dump()},
      {"truncated.csv", csv.substr(0, 300)},
      {"shifted.csv", shifted},
      {"garbage.json", "{not json"}};
  for (const auto& [name, text] : bad) {
    SCOPED_TRACE(name);
    std::ofstream(dir.path() / name, std::ios::binary) << text;
    r = run({"--intervals", "40", "--guess", (dir.path() / name).string(), "--out", "bad"});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find("--guess"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "bad"));
  }
}

TEST(SolveCollocationCommand, BadFlagsExitTwoWithOneLine) {
  ScratchDir dir("solvecoll");
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"solve", "S1", "--transcription", "simpson"},
           {"solve", "S1", "--transcription", "radau", "--solver", "hybrid"},
           {"solve", "S1", "--transcription", "radau", "--starts", "3"},
           {"solve", "S1", "--transcription", "trapezoidal", "--intervals", "0"},
           {"solve", "S1", "--transcription", "hermite-simpson", "--mesh-tolerance", "-1"},
           {"solve", "S1", "--intervals", "30"},
           {"solve", "S1", "--transcription", "multiple-shooting", "--controls", "scenario"}}) {
    SCOPED_TRACE(args[3] + " " + args.back());
    const RunResult r = run_updraft(args, dir.path());
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(apptest::entries(dir.path()).empty());
  }
}

// --scaling auto with --scale overrides reaches a usable cycle and says so in result.json; a bad
// mode, an unknown name or a non-positive or non-finite factor is refused with exit 2, one line
// naming it and no output folder (solve and reference).
TEST(SolveCollocationCommand, ScalingFlags) {
  ScratchDir dir("solvecoll");
  const RunResult ok =
      run_updraft({"solve", "S1", "--transcription", "hermite-simpson", "--intervals", "20",
                   "--max-refinements", "0", "--solver", "ipopt", "--scaling", "auto", "--scale",
                   "state.h=0.1", "--scale", "objective=0.5", "--out", "scaled"},
                  dir.path());
  ASSERT_EQ(ok.code, 0) << ok.err;
  const nlohmann::json j = apptest::read_output_json(dir.path(), "scaled", "result.json");
  EXPECT_EQ(j["mesh"]["scaling"], "auto");
  EXPECT_EQ(j["mesh"]["scale"], nlohmann::json::array({"state.h=0.1", "objective=0.5"}));
  EXPECT_TRUE(j["usable"].get<bool>());
  std::filesystem::remove_all(dir.path() / "scaled");
  const std::vector<std::string> base = {"solve", "S1", "--transcription", "hermite-simpson"};
  for (const auto& [extra, fragment] :
       std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"--scaling", "bounds"},
            "--scaling: expected a scaling mode auto or none, got 'bounds'"},
           {{"--scale", "state.q=1"},
            "--scale: ScalingOptions.states: the OCP has no state named 'q'"},
           {{"--scale", "constraint.load=1"}, "no boundary or path constraint named 'load'"},
           {{"--scale", "state.h=-1"}, "--scale 'state.h=-1': the scale must be finite and > 0"},
           {{"--scale", "control.CL=nan"}, "'control.CL=nan': the scale must be finite and > 0"},
           {{"--scale", "tf"}, "--scale expected KIND.NAME=VALUE"},
           {{"--scale", "mass.m=1"}, "expected state., control., parameter., constraint."}}) {
    std::vector<std::string> args = base;
    args.insert(args.end(), extra.begin(), extra.end());
    SCOPED_TRACE(extra.back());
    apptest::expect_usage_error(run_updraft(args, dir.path()), fragment);
    EXPECT_TRUE(apptest::entries(dir.path()).empty());
  }
  apptest::expect_usage_error(
      run_updraft({"reference", "brachistochrone", "--scaling", "some"}, dir.path()),
      "reference: --scaling: expected a scaling mode auto or none, got 'some'");
  EXPECT_TRUE(apptest::entries(dir.path()).empty());
}

// --controls scenario collocates the scenario's own control parameterization: result.json says
// so and holds the states, S1's 31 control parameters and tf; its result.json is read back as a
// --guess; a bad --controls text, or --scaling auto with it, is refused with exit 2 and one line.
TEST(SolveCollocationCommand, ScenarioControls) {
  ScratchDir dir("solvecoll");
  const std::vector<std::string> base = {
      "solve",       "S1",    "--transcription",   "hermite-simpson",
      "--intervals", "20",    "--max-refinements", "0",
      "--solver",    "ipopt", "--controls",        "scenario"};
  std::vector<std::string> args = base;
  args.insert(args.end(), {"--out", "param"});
  const RunResult ok = run_updraft(args, dir.path());
  ASSERT_EQ(ok.code, 0) << ok.err;
  const nlohmann::json j = apptest::read_output_json(dir.path(), "param", "result.json");
  EXPECT_EQ(j["mesh"]["controls"], "scenario");
  EXPECT_TRUE(j["usable"].get<bool>());
  // 41 Hermite-Simpson points x 6 states, 15 x [value, rate] of the bank and one CL, tf.
  EXPECT_EQ(j["solution"].size(), 41u * 6u + 31u + 1u);
  args = base;
  args.insert(args.end(),
              {"--guess", (dir.path() / "param" / "result.json").string(), "--out", "again"});
  const RunResult again = run_updraft(args, dir.path());
  ASSERT_EQ(again.code, 0) << again.err;
  const nlohmann::json k = apptest::read_output_json(dir.path(), "again", "result.json");
  EXPECT_NEAR(k["altitude_gain_m"].get<double>(), j["altitude_gain_m"].get<double>(),
              1e-3 * std::abs(j["altitude_gain_m"].get<double>()));
  std::filesystem::remove_all(dir.path() / "param");
  std::filesystem::remove_all(dir.path() / "again");
  apptest::expect_usage_error(
      run_updraft({"solve", "S1", "--transcription", "radau", "--controls", "spline"}, dir.path()),
      "--controls: expected free or scenario, got 'spline'");
  apptest::expect_usage_error(run_updraft({"solve", "S1", "--transcription", "radau", "--controls",
                                           "scenario", "--scaling", "auto"},
                                          dir.path()),
                              "--scaling auto applies to --controls free only");
  EXPECT_TRUE(apptest::entries(dir.path()).empty());
}

// --hs-form compressed solves each Hermite-Simpson mesh with the midpoint states eliminated:
// result.json says so and its solution is the separated z (S1's states at all 41 points); a bad
// --hs-form text, another transcription, --scaling auto or no collocation at all is refused with
// exit 2 and one line.
TEST(SolveCollocationCommand, CompressedHermiteSimpson) {
  ScratchDir dir("solvecoll");
  const RunResult ok =
      run_updraft({"solve", "S1", "--transcription", "hermite-simpson", "--intervals", "20",
                   "--max-refinements", "0", "--solver", "ipopt", "--controls", "scenario",
                   "--hs-form", "compressed", "--out", "compressed"},
                  dir.path());
  ASSERT_EQ(ok.code, 0) << ok.err;
  const nlohmann::json j = apptest::read_output_json(dir.path(), "compressed", "result.json");
  EXPECT_EQ(j["mesh"]["form"], "compressed");
  EXPECT_TRUE(j["usable"].get<bool>());
  EXPECT_GT(j["collocated_altitude_gain_m"].get<double>(), 10.0);
  EXPECT_EQ(j["solution"].size(), 41u * 6u + 31u + 1u);
  EXPECT_EQ(j["mesh"]["history"][0]["variables"], 21 * 6 + 31 + 1);
  std::filesystem::remove_all(dir.path() / "compressed");
  apptest::expect_usage_error(
      run_updraft({"solve", "S1", "--transcription", "hermite-simpson", "--hs-form", "condensed"},
                  dir.path()),
      "--hs-form: expected separated or compressed, got 'condensed'");
  apptest::expect_usage_error(
      run_updraft({"solve", "S1", "--transcription", "radau", "--hs-form", "compressed"},
                  dir.path()),
      "--hs-form compressed applies to --transcription hermite-simpson, not radau");
  apptest::expect_usage_error(run_updraft({"solve", "S1", "--transcription", "hermite-simpson",
                                           "--hs-form", "compressed", "--scaling", "auto"},
                                          dir.path()),
                              "--scaling auto applies to --hs-form separated only");
  apptest::expect_usage_error(run_updraft({"solve", "S1", "--hs-form", "compressed"}, dir.path()),
                              "--hs-form applies to --transcription");
  EXPECT_TRUE(apptest::entries(dir.path()).empty());
}

}  // namespace
}  // namespace updraft
