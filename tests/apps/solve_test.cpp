// `updraft solve` end to end (small budget): result.json against the written trajectory.csv and an
// independent re-simulation of the reported solution; exit code 2 and one line for bad flags.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "best_known.hpp"
#include "apps/app_run.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/closed_cycle.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft {
namespace {

namespace fs = std::filesystem;
using apptest::expect_usage_error;

nlohmann::json result_json(const ScratchDir& dir, const std::string& out) {
  return apptest::read_output_json(dir.path(), out, "result.json");
}

// The names of a result's stages, in order.
std::vector<std::string> stage_names(const nlohmann::json& result) {
  std::vector<std::string> names;
  for (const auto& st : result["stages"]) names.push_back(st["name"]);
  return names;
}

bool has_stage(const nlohmann::json& result, const std::string& name) {
  const std::vector<std::string> names = stage_names(result);
  return std::find(names.begin(), names.end(), name) != names.end();
}

TEST(SolveCommand, S1HybridSmallBudgetResultMatchesTrajectory) {
  ScratchDir dir("solve");
  const RunResult r = run_updraft(
      {"solve", "S1", "--solver", "hybrid", "--seed", "1", "--budget", "small", "--out", "res"},
      dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("altitude gain"), std::string::npos) << r.out;
  const fs::path out = dir.path() / "res";
  EXPECT_EQ(apptest::entries(out),
            (std::vector<std::string>{".updraft-output", "result.json", "trajectory.csv"}));

  const auto j = nlohmann::json::parse(read_text(out / "result.json"));
  for (const char* key : {"scenario", "solver", "seed", "status", "feasible", "altitude_gain_m",
                          "tf_s", "closure", "objective", "iterations", "cost_evals", "grad_evals",
                          "wall_time_s", "usable", "message", "history", "stages", "solution"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["scenario"], "S1");
  EXPECT_EQ(j["solver"], "hybrid");
  EXPECT_EQ(j["seed"], 1);
  EXPECT_TRUE(j["usable"].get<bool>());
  EXPECT_GT(j["cost_evals"].get<long>(), 0);
  EXPECT_GT(j["grad_evals"].get<long>(), 0);
  EXPECT_GT(j["iterations"].get<int>(), 0);
  EXPECT_GT(j["wall_time_s"].get<double>(), 0.0);
  EXPECT_GT(j["history"]["records"].get<int>(), 0);
  // (No assertion on the gain itself: a small budget's cycle depends on the pipeline's tuning.)
  EXPECT_TRUE(j["altitude_gain_m"].is_number());

  // trajectory.csv: h(tf) - h(0) is the reported gain, the last-minus-first states are the
  // reported closure residuals (psi net of the heading change), t(N) is tf.
  const auto csv = read_csv_table(out / "trajectory.csv");
  ASSERT_EQ(csv.header, (std::vector<std::string>{"t", "x", "y", "h", "V", "gamma", "psi", "phi",
                                                  "CL", "Wx", "Wy", "Wz"}));
  const Scenario s1 = load_scenario("S1");
  ASSERT_EQ(csv.rows.size(), static_cast<std::size_t>(s1.closed_cycle.steps + 1));
  const std::size_t n = csv.rows.size() - 1;
  auto delta = [&](const char* c) { return csv.number(n, c) - csv.number(0, c); };
  EXPECT_NEAR(delta("h"), j["altitude_gain_m"].get<double>(), 1e-9);
  EXPECT_NEAR(csv.number(n, "t"), j["tf_s"].get<double>(), 1e-12);
  const auto& c = j["closure"];
  EXPECT_NEAR(delta("x"), c["x_m"].get<double>(), 1e-9);
  EXPECT_NEAR(delta("y"), c["y_m"].get<double>(), 1e-9);
  EXPECT_NEAR(delta("V"), c["V_mps"].get<double>(), 1e-9);
  EXPECT_NEAR(delta("gamma"), c["gamma_rad"].get<double>(), 1e-9);
  EXPECT_NEAR(delta("psi") - s1.closed_cycle.heading_change_rad, c["psi_rad"].get<double>(), 1e-9);
  // Feasibility as reported follows from the residuals and the tolerances.
  const CycleTolerances tol;
  const bool closed =
      std::abs(delta("x")) <= tol.position_m && std::abs(delta("y")) <= tol.position_m &&
      std::abs(delta("V")) <= tol.airspeed_mps && std::abs(delta("gamma")) <= tol.angle_rad &&
      std::abs(c["psi_rad"].get<double>()) <= tol.angle_rad;
  double vmin = 1e9, vmax = -1e9;
  for (std::size_t k = 0; k <= n; ++k) {
    vmin = std::min(vmin, csv.number(k, "V"));
    vmax = std::max(vmax, csv.number(k, "V"));
  }
  EXPECT_EQ(j["feasible"].get<bool>(),
            closed && vmin >= s1.airspeed_min_mps && vmax <= s1.airspeed_max_mps);

  // Re-simulate the reported solution on the exact model here: the CSV is that trajectory.
  const ScenarioProblem p = build_problem(s1);
  auto ocp = std::dynamic_pointer_cast<const ClosedCycleOcp>(p.ocp);
  ASSERT_TRUE(ocp);
  const std::vector<double> sol = j["solution"].get<std::vector<double>>();
  ASSERT_EQ(static_cast<int>(sol.size()), p.guess.size());
  const Vector v = Eigen::Map<const Vector>(sol.data(), static_cast<Eigen::Index>(sol.size()));
  const SingleShooting ss(with_wind_smoothing(*ocp, 0.0), p.controls, p.steps);
  const Trajectory tr = ss.simulate(v);
  for (std::size_t k = 0; k <= n; k += 20) {
    EXPECT_NEAR(tr.t(k), csv.number(k, "t"), 1e-9);
    EXPECT_NEAR(tr.x(k, kH), csv.number(k, "h"), 1e-9) << "row " << k;
    EXPECT_NEAR(tr.x(k, kV), csv.number(k, "V"), 1e-9) << "row " << k;
  }
  const CycleAnalysis a = analyze_cycle(*ocp, p.controls, p.steps, v);
  EXPECT_NEAR(a.altitude_gain_m, j["altitude_gain_m"].get<double>(), 1e-9);
  EXPECT_EQ(a.feasible, j["feasible"].get<bool>());
}

TEST(SolveCommand, SameSeedSameResult) {
  ScratchDir dir("solve");
  for (const char* out : {"a", "b"}) {
    const RunResult r = run_updraft({"solve", "S1", "--solver", "pso", "--seed", "7", "--guess",
                                     "random", "--budget", "small", "--out", out},
                                    dir.path());
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const auto a = result_json(dir, "a");
  const auto b = result_json(dir, "b");
  EXPECT_EQ(a["guess"], "random");
  EXPECT_EQ(a["solution"], b["solution"]);
  EXPECT_EQ(a["altitude_gain_m"], b["altitude_gain_m"]);
  EXPECT_EQ(a["cost_evals"], b["cost_evals"]);
}

// The NLP backends through the same command: Ipopt and the SQP on multiple shooting, NLopt SLSQP on
// single shooting, each with a small iteration budget; the reported gain and closure are those of
// the reported solution re-simulated on the exact model.
TEST(SolveCommand, IpoptAndSlsqpSmallBudgetReportTheirSolution) {
  ScratchDir dir("solve");
  const Scenario s1 = load_scenario("S1");
  const ScenarioProblem p = build_problem(s1);
  auto ocp = std::dynamic_pointer_cast<const ClosedCycleOcp>(p.ocp);
  ASSERT_TRUE(ocp);
  for (const auto& [solver, transcription] :
       std::vector<std::pair<std::string, std::string>>{{"ipopt", "multiple-shooting"},
                                                        {"sqp", "multiple-shooting"},
                                                        {"nlopt:slsqp", "single-shooting"}}) {
    SCOPED_TRACE(solver);
    const RunResult r = run_updraft(
        {"solve", "S1", "--solver", solver, "--budget", "small", "--out", "res-" + solver},
        dir.path());
    ASSERT_TRUE(r.code == 0 || r.code == 1) << r.err;  // 1: the backend's budget ran out unclosed
    const auto j = result_json(dir, "res-" + solver);
    EXPECT_EQ(j["solver"], solver);
    EXPECT_EQ(j["transcription"], transcription);
    EXPECT_GT(j["cost_evals"].get<long>(), 0);
    EXPECT_GT(j["iterations"].get<int>(), 0);
    ASSERT_GE(j["stages"].size(), 1u);
    EXPECT_EQ(j["stages"][0]["name"], "smooth");
    const std::vector<double> sol = j["solution"].get<std::vector<double>>();
    ASSERT_EQ(static_cast<int>(sol.size()), p.guess.size());
    const Vector v = Eigen::Map<const Vector>(sol.data(), static_cast<Eigen::Index>(sol.size()));
    const CycleAnalysis a = analyze_cycle(*ocp, p.controls, p.steps, v);
    EXPECT_NEAR(a.altitude_gain_m, j["altitude_gain_m"].get<double>(), 1e-9);
    EXPECT_NEAR(a.closure[0], j["closure"]["x_m"].get<double>(), 1e-9);
    EXPECT_EQ(a.feasible, j["feasible"].get<bool>());
  }
}

// A composition: the hybrid's closed-cycle result starts the SQP (solve_closed_cycle_composed),
// with one basin hop; every stage is in result.json, the local ones prefixed "local:".
TEST(SolveCommand, CompositionRunsTheLocalSolverFromTheGlobalResult) {
  ScratchDir dir("solve");
  const RunResult r = run_updraft(
      {"solve", "S1", "--solver", "hybrid+sqp", "--budget", "small", "--hops", "1", "--out", "res"},
      dir.path());
  ASSERT_TRUE(r.code == 0 || r.code == 1) << r.err;
  const auto j = result_json(dir, "res");
  EXPECT_EQ(j["solver"], "hybrid+sqp");
  EXPECT_EQ(j["global_method"], "hybrid-lbfgs");  // the tuned HS, not the seed's
  EXPECT_EQ(j["transcription"], "multiple-shooting");
  EXPECT_EQ(j["hops"], 1);
  EXPECT_TRUE(has_stage(j, "s1")) << j["stages"].dump();
  EXPECT_TRUE(has_stage(j, "local:smooth")) << j["stages"].dump();
}

// The seed's methods and the project's variants by name: ds and ds-lbfgs run different
// directions from the same guess (different cycles), hybrid starts with its swarm (the small
// budget's 4 first PSO moves: 5 records), an unknown name is refused with the list, and --help
// names them (their methods are described in docs/closed_cycle_solvers.md).
TEST(SolveCommand, SeedMethodsAndTheirVariantsByName) {
  ScratchDir dir("solve");
  std::map<std::string, nlohmann::json> results;
  for (const char* solver : {"ds", "ds-lbfgs", "hybrid"}) {
    SCOPED_TRACE(solver);
    const RunResult r = run_updraft(
        {"solve", "S1", "--solver", solver, "--budget", "small", "--out", solver}, dir.path());
    ASSERT_EQ(r.code, 0) << r.err;
    results[solver] = result_json(dir, solver);
    EXPECT_EQ(results[solver]["solver"], solver);
    EXPECT_FALSE(results[solver].contains("global_method"));
  }
  EXPECT_EQ(results["ds"]["history"]["phases"][0]["phase"], "s1:ds");
  EXPECT_EQ(results["ds-lbfgs"]["history"]["phases"][0]["phase"], "s1:ds");
  EXPECT_NE(results["ds"]["solution"], results["ds-lbfgs"]["solution"]);
  const auto& first = results["hybrid"]["history"]["phases"][0];
  EXPECT_EQ(first["phase"], "s1:hybrid/pso");
  EXPECT_EQ(first["records"], 5);
  const RunResult help = run_updraft({"solve", "--help"}, dir.path());
  ASSERT_EQ(help.code, 0) << help.err;
  for (const char* name : {"ds-lbfgs", "hybrid-lbfgs", "nlopt:<algorithm>", "hybrid+sqp"}) {
    EXPECT_NE(help.out.find(name), std::string::npos) << name << "\n" << help.out;
  }
  const RunResult bad =
      run_updraft({"solve", "S1", "--solver", "hybrid-cg", "--out", "x"}, dir.path());
  EXPECT_EQ(bad.code, 2) << bad.err;
  EXPECT_NE(bad.err.find("ds-lbfgs, hybrid, hybrid-lbfgs"), std::string::npos) << bad.err;
}

// --budget fast: the global phase is one short HS stage (no continuation or exact stage; the
// rescue only if that stage ends infeasible); the SQP and its two basin hops then end on a local
// optimum near S1's best known cycle (docs/best_cycles.md): measured 18.80 m, 4.3 % below it,
// asserted within 5 %.
// `updraft solve S1` with no flags runs the best composition (hybrid+sqp, screened budget) and
// ends converged and feasible within 1 % of the best known S1 cycle (seed 1 measures 19.594 m,
// 0.39 % below 19.6702 m; docs/usage.md), in the folder its settings name.
TEST(SolveCommand, NoFlagsGiveTheBestKnownS1Band) {
  ScratchDir dir("solve");
  const RunResult r = run_updraft({"solve", "S1"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("S1: hybrid+sqp seed 1 (default guess, screened budget): CONVERGED, "
                       "feasible"),
            std::string::npos)
      << r.out;
  const auto j = result_json(dir, "out/S1-hybrid_sqp-screened-seed1");
  EXPECT_EQ(j["solver"], "hybrid+sqp");
  EXPECT_EQ(j["budget"], "screened");
  EXPECT_EQ(j["status"], "CONVERGED");
  EXPECT_TRUE(j["feasible"].get<bool>());
  EXPECT_GE(j["altitude_gain_m"].get<double>(), 0.99 * testing::kBestKnownS1GainM);
  EXPECT_LE(j["altitude_gain_m"].get<double>(), 1.0001 * testing::kBestKnownS1GainM);
}

TEST(SolveCommand, FastBudgetCompositionReachesTheBestKnownS1Band) {
  ScratchDir dir("solve");
  const RunResult r = run_updraft(
      {"solve", "S1", "--solver", "hybrid+sqp", "--budget", "fast", "--out", "res"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = result_json(dir, "res");
  EXPECT_EQ(j["budget"], "fast");
  EXPECT_EQ(j["hops"], 2);  // the budget's basin hops, --hops not given
  // ... and its smoothing continuation, --presmooth not given: 3 m, 1 m, then the 0.1 m stage.
  EXPECT_EQ(j["presmoothing_m"], nlohmann::json::parse("[3.0, 1.0]"));
  EXPECT_TRUE(j["feasible"].get<bool>());
  EXPECT_GE(j["altitude_gain_m"].get<double>(), 0.95 * testing::kBestKnownS1GainM);
  const std::vector<std::string> names = stage_names(j);
  const auto at = std::find(names.begin(), names.end(), "local:smooth3m");
  ASSERT_NE(at, names.end());
  ASSERT_GE(names.end() - at, 3);
  EXPECT_EQ(at[1], "local:smooth1m");
  EXPECT_EQ(at[2], "local:smooth");
  // --presmooth none turns it off.
  const RunResult off = run_updraft({"solve", "S1", "--solver", "hybrid+sqp", "--budget", "fast",
                                     "--presmooth", "none", "--out", "off"},
                                    dir.path());
  ASSERT_EQ(off.code, 0) << off.err;
  const auto j_off = result_json(dir, "off");
  EXPECT_EQ(j_off["presmoothing_m"], nlohmann::json::array());
  for (const std::string& n : stage_names(j_off)) EXPECT_EQ(n.find("smooth3m"), std::string::npos);
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.front(), "s1");
  for (const std::string& n : names) {
    EXPECT_TRUE(n == "s1" || n == "rescue:s1" || n.rfind("local:", 0) == 0)
        << "unexpected stage " << n;
  }
}

// --budget fast from a random S2 guess: the composition ends on a feasible long cycle (the short
// global phase can end in the tf = 2 s trap, an infeasible short cycle the SQP cannot close; the
// rescue, a re-solve from the cycle stretched to tf = 20 s, then runs).
TEST(SolveCommand, FastBudgetEndsFeasibleFromARandomS2Guess) {
  ScratchDir dir("solve");
  const RunResult r = run_updraft({"solve", "S2", "--solver", "hybrid+sqp", "--budget", "fast",
                                   "--guess", "random", "--seed", "2", "--out", "res"},
                                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = result_json(dir, "res");
  EXPECT_TRUE(j["feasible"].get<bool>()) << j["message"];
  EXPECT_GE(j["altitude_gain_m"].get<double>(), 20.0);
  EXPECT_GT(j["tf_s"].get<double>(), 10.0);
}

// An explicit --hops overrides the fast budget's two hops: with --hops 0 no hop stage runs.
TEST(SolveCommand, ExplicitHopsOverrideTheFastBudgetsHops) {
  ScratchDir dir("solve");
  const RunResult r = run_updraft(
      {"solve", "S1", "--solver", "hybrid+sqp", "--budget", "fast", "--hops", "0", "--out", "res"},
      dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = result_json(dir, "res");
  EXPECT_EQ(j["hops"], 0);
  for (const std::string& name : stage_names(j))
    EXPECT_EQ(name.find("hop"), std::string::npos) << "unexpected stage " << name;
  EXPECT_TRUE(has_stage(j, "local:smooth")) << j["stages"].dump();
}

// --hop-batch 2: each basin-hopping round solves two perturbed cycles, concurrently on two
// threads. The cycle, the stages and the counts are those of one thread; the composition still
// reaches the band of the fast budget (within 5 % of S1's best known cycle).
TEST(SolveCommand, HopBatchGivesTheOneThreadResultOnTwoThreads) {
  ScratchDir dir("solve");
  for (const char* threads : {"1", "2"}) {
    const RunResult r =
        run_updraft({"solve", "S1", "--solver", "hybrid+sqp", "--budget", "fast", "--hop-batch",
                     "2", "--threads", threads, "--out", std::string("res") + threads},
                    dir.path());
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const auto one = result_json(dir, "res1");
  const auto two = result_json(dir, "res2");
  EXPECT_EQ(two["hop_batch"], 2);
  EXPECT_TRUE(two["feasible"].get<bool>());
  EXPECT_GE(two["altitude_gain_m"].get<double>(), 0.95 * testing::kBestKnownS1GainM);
  EXPECT_EQ(one["solution"], two["solution"]);
  EXPECT_EQ(one["cost_evals"], two["cost_evals"]);
  EXPECT_EQ(stage_names(one), stage_names(two));
  EXPECT_TRUE(has_stage(two, "local:hop2:smooth")) << two["stages"].dump();
  std::printf("[hop batch] %.4f m; stages:", two["altitude_gain_m"].get<double>());
  for (const std::string& n : stage_names(two)) std::printf(" %s", n.c_str());
  std::printf("\n");
}

// --starts 3: three starts (seeds 5, 6, 7; the first from the scenario's guess), each reported;
// the kept one is the best feasible start (or, if none is feasible, the best closed), and the
// counts are summed over the starts.
TEST(SolveCommand, MultiStartKeepsTheBestStart) {
  ScratchDir dir("solve");
  const RunResult r = run_updraft({"solve", "S1", "--solver", "ds", "--seed", "5", "--starts", "3",
                                   "--budget", "small", "--out", "res"},
                                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("multi-start: 3 starts"), std::string::npos) << r.out;
  const auto j = result_json(dir, "res");
  const auto& starts = j["start_outcomes"];
  ASSERT_EQ(starts.size(), 3u);
  EXPECT_EQ(starts[0]["guess"], "default");
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(starts[k]["seed"], 5 + k);
    if (k > 0) {
      EXPECT_EQ(starts[k]["guess"], "random");
    }
  }
  const int kept = j["best_start"].get<int>() - 1;
  ASSERT_GE(kept, 0);
  ASSERT_LT(kept, 3);
  EXPECT_EQ(starts[kept]["altitude_gain_m"], j["altitude_gain_m"]);
  EXPECT_EQ(starts[kept]["feasible"], j["feasible"]);
  double time_sum = 0.0;
  for (int k = 0; k < 3; ++k) {
    time_sum += starts[k]["wall_time_s"].get<double>();
    if (starts[k]["feasible"].get<bool>()) {
      EXPECT_TRUE(j["feasible"].get<bool>());
      EXPECT_LE(starts[k]["altitude_gain_m"].get<double>(), j["altitude_gain_m"].get<double>());
    }
  }
  EXPECT_NEAR(j["wall_time_s"].get<double>(), time_sum, 1e-9);
}

// --guess manoeuvre: every start (seeds 3 and 4 here) draws a random manoeuvre
// (draw_manoeuvre_guess), recorded as such; the first start is the single solve of seed 3. With
// --threads 2 the two starts run side by side (sqp) and give the same result.
TEST(SolveCommand, ManoeuvreGuessesStartEveryStart) {
  ScratchDir dir("solve");
  const RunResult multi = run_updraft({"solve", "S2", "--solver", "sqp", "--guess", "manoeuvre",
                                       "--seed", "3", "--starts", "2", "--out", "multi"},
                                      dir.path());
  ASSERT_EQ(multi.code, 0) << multi.err;
  const RunResult single = run_updraft(
      {"solve", "S2", "--solver", "sqp", "--guess", "manoeuvre", "--seed", "3", "--out", "single"},
      dir.path());
  ASSERT_EQ(single.code, 0) << single.err;
  const auto m = result_json(dir, "multi");
  const auto s = result_json(dir, "single");
  EXPECT_EQ(m["guess"], "manoeuvre");
  ASSERT_EQ(m["start_outcomes"].size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(m["start_outcomes"][k]["guess"], "manoeuvre");
    EXPECT_EQ(m["start_outcomes"][k]["seed"], 3 + k);
  }
  EXPECT_EQ(m["start_outcomes"][0]["altitude_gain_m"], s["altitude_gain_m"]);
  // (Seed 3's cycle is the smoothed-wind stage's, its exact re-solve having failed: on the exact
  // wind its airspeed dips 2 mm/s below 3 m/s at an RK4 stage point, so it is not feasible.)
  EXPECT_GT(s["altitude_gain_m"].get<double>(), 25.0);
  const RunResult side_by_side =
      run_updraft({"solve", "S2", "--solver", "sqp", "--guess", "manoeuvre", "--seed", "3",
                   "--starts", "2", "--threads", "2", "--out", "threads2"},
                  dir.path());
  ASSERT_EQ(side_by_side.code, 0) << side_by_side.err;
  const auto t = result_json(dir, "threads2");
  EXPECT_EQ(t["solution"], m["solution"]);
  EXPECT_EQ(t["best_start"], m["best_start"]);
  EXPECT_EQ(t["cost_evals"], m["cost_evals"]);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(t["start_outcomes"][k]["altitude_gain_m"], m["start_outcomes"][k]["altitude_gain_m"]);
  }
}

// --presmooth: the first local solve runs the listed smoothing widths before stage 1; the hops do
// not; result.json records the widths.
TEST(SolveCommand, PresmoothStagesRunBeforeTheFirstLocalSolveOnly) {
  ScratchDir dir("solve");
  const RunResult r = run_updraft(
      {"solve", "S1", "--solver", "sqp", "--presmooth", "2,0.5", "--hops", "1", "--out", "ps"},
      dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = result_json(dir, "ps");
  EXPECT_EQ(j["presmoothing_m"], nlohmann::json::parse("[2.0, 0.5]"));
  const std::vector<std::string> names = stage_names(j);
  ASSERT_GE(names.size(), 4u);
  EXPECT_EQ(names[0], "smooth2m");
  EXPECT_EQ(names[1], "smooth0.5m");
  EXPECT_EQ(names[2], "smooth");
  EXPECT_EQ(names[3], "exact");
  bool hopped = false;
  for (std::size_t k = 3; k < names.size(); ++k) {
    hopped = hopped || names[k].rfind("hop1:", 0) == 0;
    EXPECT_NE(names[k].back(), 'm') << names[k];  // no "hopK:smooth<W>m" stage
  }
  EXPECT_TRUE(hopped);
  EXPECT_TRUE(j["feasible"].get<bool>()) << j["violation"];
}

// --screen N --screen-steps M: the start and N random manoeuvres are each solved on the first
// --presmooth width on M RK4 steps, then the rest of the first local solve runs from the best;
// result.json records the settings (the screening solves may restore: only --budget screened's
// drop such starts).
TEST(SolveCommand, ScreenedStartRunsBeforeTheContinuation) {
  ScratchDir dir("solve");
  const RunResult r = run_updraft({"solve", "S2", "--solver", "sqp", "--presmooth", "3,1",
                                   "--screen", "4", "--screen-steps", "50", "--out", "sc"},
                                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = result_json(dir, "sc");
  EXPECT_EQ(j["screening_starts"], 4);
  EXPECT_EQ(j["screening_steps"], 50);
  EXPECT_TRUE(j["screening_restoration"].get<bool>());
  EXPECT_FALSE(j["warm_continuation"].get<bool>());
  const std::vector<std::string> names = stage_names(j);
  ASSERT_GE(names.size(), 8u);
  for (int k = 0; k <= 4; ++k) EXPECT_EQ(names[k], "screen" + std::to_string(k) + ":smooth3m");
  EXPECT_EQ(names[5], "smooth3m");
  EXPECT_EQ(names[6], "smooth1m");
  EXPECT_EQ(names[7], "smooth");
  EXPECT_TRUE(j["feasible"].get<bool>()) << j["violation"];
}

// --budget screened: the fast global phase, then the best of its cycle and 40 random manoeuvres
// screened on the 10 m wind on 50 RK4 steps goes on through the 10 m, 3 m, 1 m continuation
// (warm after the first converged stage), with no basin hops; on S2 that reaches the band within 1 % of the best known 31.3011 m
// (docs/best_cycles.md), which the fast budget reaches on 1 seed of 10 (seed 1: 30.81 m). A
// manoeuvre whose screening solve would need the SQP's restoration phase drops out (with it, 3
// of seed 1's screens restore).
TEST(SolveCommand, ScreenedBudgetReachesTheBestKnownS2Band) {
  ScratchDir dir("solve");
  const RunResult r = run_updraft({"solve", "S2", "--solver", "hybrid+sqp", "--budget", "screened",
                                   "--threads", "2", "--out", "res"},
                                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = result_json(dir, "res");
  EXPECT_EQ(j["budget"], "screened");
  EXPECT_EQ(j["hops"], 0);
  EXPECT_EQ(j["presmoothing_m"], nlohmann::json::parse("[10.0, 3.0, 1.0]"));
  EXPECT_EQ(j["screening_starts"], 40);
  EXPECT_EQ(j["screening_steps"], 50);
  EXPECT_FALSE(j["screening_restoration"].get<bool>());
  EXPECT_TRUE(j["warm_continuation"].get<bool>());
  EXPECT_TRUE(j["feasible"].get<bool>()) << j["violation"];
  EXPECT_GE(j["altitude_gain_m"].get<double>(), 0.99 * testing::kBestKnownS2GainM);
  int screen_phases = 0;
  for (const auto& phase : j["history"]["phases"]) {
    const std::string name = phase["phase"].get<std::string>();
    if (name.find(":screen") == std::string::npos) continue;
    ++screen_phases;
    EXPECT_EQ(name.find("restoration"), std::string::npos) << name;
  }
  EXPECT_GE(screen_phases, 41);
  const std::vector<std::string> names = stage_names(j);
  const auto last_screen = std::find(names.begin(), names.end(), "local:screen40:smooth10m");
  ASSERT_NE(last_screen, names.end());
  ASSERT_GE(names.end() - last_screen, 4);
  EXPECT_EQ(last_screen[1], "local:smooth10m");
  EXPECT_EQ(last_screen[2], "local:smooth3m");
  EXPECT_EQ(last_screen[3], "local:smooth1m");
  for (const std::string& n : names) EXPECT_EQ(n.find("hop"), std::string::npos) << n;
}

// --guess FILE: a warm start from the result.json of an earlier solve of the same scenario keeps
// its cycle (feasible, no lower gain) and records the file as the guess; with --starts the other
// starts are random.
TEST(SolveCommand, GuessFileWarmStartKeepsTheCycle) {
  ScratchDir dir("solve");
  const RunResult first =
      run_updraft({"solve", "S2", "--solver", "nlopt:slsqp", "--out", "first"}, dir.path());
  ASSERT_EQ(first.code, 0) << first.err;
  const auto a = result_json(dir, "first");
  ASSERT_TRUE(a["feasible"].get<bool>()) << a["violation"];
  const std::string guess = (dir.path() / "first" / "result.json").string();
  for (const char* solver : {"nlopt:slsqp", "ipopt"}) {
    SCOPED_TRACE(solver);
    const std::string out = std::string("warm-") + (solver[0] == 'i' ? "ipopt" : "slsqp");
    const RunResult r = run_updraft(
        {"solve", "S2", "--solver", solver, "--guess", guess, "--budget", "small", "--out", out},
        dir.path());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find(guess + " guess"), std::string::npos) << r.out;
    const auto b = result_json(dir, out);
    EXPECT_EQ(b["scenario"], "S2");
    EXPECT_EQ(b["guess"], guess);
    EXPECT_TRUE(b["feasible"].get<bool>()) << b["violation"];
    EXPECT_GE(b["altitude_gain_m"].get<double>(), a["altitude_gain_m"].get<double>() - 1e-6);
  }
  const RunResult multi = run_updraft({"solve", "S2", "--solver", "ds", "--guess", guess,
                                       "--starts", "2", "--budget", "small", "--out", "multi"},
                                      dir.path());
  ASSERT_EQ(multi.code, 0) << multi.err;
  const auto m = result_json(dir, "multi");
  ASSERT_EQ(m["start_outcomes"].size(), 2u);
  EXPECT_EQ(m["start_outcomes"][0]["guess"], guess);
  EXPECT_EQ(m["start_outcomes"][1]["guess"], "random");
}

// A --guess start never ends below a feasible guess: from S2's best known cycle
// (docs/s2_best_cycle.json) the sparse SQP ends on it or above it (a solve that ends unusable or
// lower keeps the guess, reported STALLED), with exit code 0.
TEST(SolveCommand, GuessFileStartNeverEndsBelowItsFeasibleGuess) {
  ScratchDir dir("solve");
  const auto stored =
      nlohmann::json::parse(read_text(fs::path(UPDRAFT_SOURCE_DIR) / "docs" / "s2_best_cycle.json"));
  const std::vector<double> guess = stored["solution"].get<std::vector<double>>();
  const ScenarioProblem p = build_problem(load_scenario("S2"));
  const auto ocp = std::dynamic_pointer_cast<const ClosedCycleOcp>(p.ocp);
  ASSERT_TRUE(ocp);
  ASSERT_EQ(static_cast<Eigen::Index>(guess.size()), p.guess.size());
  const Vector v = Eigen::Map<const Vector>(guess.data(), static_cast<Eigen::Index>(guess.size()));
  const CycleAnalysis g = analyze_cycle(*ocp, p.controls, p.steps, v);
  ASSERT_TRUE(g.feasible) << g.summary();
  std::ofstream(dir.path() / "guess.json")
      << nlohmann::json{{"scenario", "S2"}, {"solution", guess}}.dump();
  const RunResult r = run_updraft({"solve", "S2", "--solver", "sqp", "--guess",
                                   (dir.path() / "guess.json").string(), "--out", "out"},
                                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = result_json(dir, "out");
  EXPECT_TRUE(j["usable"].get<bool>()) << j["message"];
  EXPECT_TRUE(j["feasible"].get<bool>()) << j["message"];
  EXPECT_GE(j["altitude_gain_m"].get<double>(), g.altitude_gain_m - 1e-6) << j["message"];
}

// A warm start that keeps its guess says so: from the fast composition's S1 cycle, SLSQP's small
// budget ends on a cycle that gains less (its exact stage INFEASIBLE), so the guess is kept,
// reported STALLED with the reason in the message and on the printed line. Ipopt converges to the
// same cycle again (within 1e-6 m): its own CONVERGED result stands.
TEST(SolveCommand, GuessFileKeptOverALowerResultIsReportedStalledWithTheReason) {
  ScratchDir dir("solve");
  const RunResult first = run_updraft(
      {"solve", "S1", "--solver", "hybrid+sqp", "--budget", "fast", "--out", "first"}, dir.path());
  ASSERT_EQ(first.code, 0) << first.err;
  const auto a = result_json(dir, "first");
  ASSERT_TRUE(a["feasible"].get<bool>()) << a["violation"];
  const std::string guess = (dir.path() / "first" / "result.json").string();
  struct Case {
    const char* solver;
    const char* budget;
    const char* out;
  };
  {
    const RunResult r = run_updraft(
        {"solve", "S1", "--solver", "ipopt", "--guess", guess, "--out", "warm-ipopt"}, dir.path());
    ASSERT_EQ(r.code, 0) << r.err;
    const auto b = result_json(dir, "warm-ipopt");
    EXPECT_EQ(b["status"], "CONVERGED") << b["message"];
    EXPECT_EQ(b["message"].get<std::string>().find("kept the --guess"), std::string::npos);
    EXPECT_NEAR(b["altitude_gain_m"].get<double>(), a["altitude_gain_m"].get<double>(), 1e-3);
  }
  for (const Case& c : {Case{"nlopt:slsqp", "small", "warm-slsqp"}}) {
    SCOPED_TRACE(c.solver);
    const RunResult r = run_updraft({"solve", "S1", "--solver", c.solver, "--budget", c.budget,
                                     "--guess", guess, "--out", c.out},
                                    dir.path());
    ASSERT_EQ(r.code, 0) << r.err;
    const auto b = result_json(dir, c.out);
    const std::string message = b["message"];
    ASSERT_EQ(message.rfind("kept the --guess cycle: the solve ended ", 0), 0u) << message;
    EXPECT_EQ(b["status"], "STALLED") << message;
    EXPECT_TRUE(b["feasible"].get<bool>());
    EXPECT_NEAR(b["altitude_gain_m"].get<double>(), a["altitude_gain_m"].get<double>(), 1e-9);
    EXPECT_NE(r.out.find("): STALLED, feasible\n  kept the --guess cycle: the solve ended "),
              std::string::npos)
        << r.out;
    EXPECT_NE(message.find("gains less"), std::string::npos) << message;
  }
}

// A bad guess file: one line naming the file and what is wrong, exit 2, nothing written.
TEST(SolveCommand, BadGuessFileExitsTwoNamingTheFile) {
  ScratchDir dir("solve");
  const ScenarioProblem p = build_problem(load_scenario("S2"));
  auto numbers = [](const Vector& v) {
    std::string s;
    for (int i = 0; i < v.size(); ++i) s += (i ? ", " : "") + nlohmann::json(v[i]).dump();
    return s;
  };
  Vector too_fast = p.guess;
  too_fast[1] = 100.0;  // V0 above its 30 m/s bound
  std::string with_null = numbers(p.guess);
  with_null.replace(0, with_null.find(','), "null");
  struct Case {
    std::string name;
    std::string text;  // file contents; empty: no file
    std::string fragment;
  };
  const std::vector<Case> cases = {
      {"missing.json", "", "no such file"},
      {"short.json", R"({"scenario": "S2", "solution": [1.0, 2.0, 3.0]})",
       "\"solution\" has 3 numbers, this scenario has " + std::to_string(p.guess.size())},
      {"s1.json", "{\"solution\": [" + numbers(build_problem(load_scenario("S1")).guess) + "]}",
       "decision variables"},
      {"null.json", "{\"solution\": [" + with_null + "]}", "is null, not a finite number"},
      {"inf.json",
       "{\"solution\": [1e999" + numbers(p.guess).substr(numbers(p.guess).find(',')) + "]}",
       "not finite"},
      {"string.json", "{\"solution\": \"31.12\"}", "not an array"},
      {"nosolution.json", R"({"scenario": "S2"})", "has no \"solution\""},
      {"bounds.json", "{\"solution\": [" + numbers(too_fast) + "]}", "outside its bounds"},
      {"trajectory.csv", "t,x,y,h\n0,0,0,50\n", "not a JSON result file"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    if (!c.text.empty()) std::ofstream(dir.path() / c.name) << c.text;
    const RunResult r = run_updraft(
        {"solve", "S2", "--solver", "ds", "--budget", "small", "--guess", c.name, "--out", "res"},
        dir.path());
    expect_usage_error(r, "--guess " + c.name + ": ");
    EXPECT_NE(r.err.find(c.fragment), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir.path() / "res"));
  }
}

TEST(SolveCommand, BadFlagsExitTwoWithOneLineAndWriteNothing) {
  ScratchDir dir("solve");
  const std::vector<std::string> base = {"solve", "S1", "--out", "res"};  // all fail before solving
  struct Case {
    std::vector<std::string> extra;
    std::string fragment;
  };
  const std::vector<Case> cases = {
      {{"--solver", "foo"}, "unknown solver 'foo'"},
      {{"--solver", "nlopt:nope"}, "unknown solver 'nlopt:nope'"},
      {{"--solver", "ds", "--starts", "0"}, "--starts must be >= 1, got 0"},
      {{"--solver", "ds", "--seed", "-1"}, "--seed must be a non-negative"},
      {{"--solver", "ds", "--seed=-3"}, "--seed must be a non-negative"},
      {{"--solver", "ds", "--seed", "1.5"}, "got '1.5'"},
      {{"--solver", "ds", "--seed", "abc"}, "got 'abc'"},
      {{"--solver", "ds", "--seed", "18446744073709551616"}, "below 2^64"},
      {{"--solver", "ds", "--guess", "best"}, "--guess best: no such file"},
      {{"--solver", "ds", "--guess", ""},
       "--guess must be default, random, manoeuvre or a result.json"},
      {{"--solver", "ds", "--budget", "huge"},
       "--budget must be default, thorough, small, fast or screened"},
      {{"--solver", "hybrid", "--budget", "fast"},
       "--budget fast applies to compositions (global+local, e.g. hybrid+sqp), but --solver has "
       "'hybrid'"},
      {{"--solver", "sqp", "--budget", "fast"}, "--budget fast applies to compositions"},
      {{"--solver", "sqp", "--budget", "screened"}, "--budget screened applies to compositions"},
      {{"--solver", "ds", "--threads", "-1"}, "--threads must be >= 0"},
      {{"--solver", "ds", "--max-time", "nan"}, "max-time"},
      {{"--solver", "ds", "--max-time", "0"}, "--max-time must be"},
      {{"--solver", "sqp+hybrid"}, "unknown solver 'sqp+hybrid'"},
      {{"--solver", "hybrid+nlopt:nope"}, "unknown solver 'hybrid+nlopt:nope'"},
      {{"--solver", "hybrid", "--hops", "2"}, "--hops applies to NLP solvers and compositions"},
      {{"--solver", "sqp", "--hops", "-1"}, "--hops must be >= 0, got -1"},
      {{"--solver", "sqp", "--hop-size", "0"}, "--hop-size must be in (0, 1], got 0"},
      {{"--solver", "sqp", "--hop-size", "nan"}, "--hop-size must be in (0, 1]"},
      {{"--solver", "sqp", "--hop-batch", "0"}, "--hop-batch must be >= 1, got 0"},
      {{"--solver", "hybrid", "--hop-batch", "2"},
       "--hop-batch applies to NLP solvers and compositions, not to 'hybrid'"},
      {{"--solver", "sqp", "--presmooth", "0.05"},
       "--presmooth must list finite widths in metres, strictly decreasing and > 0.1, got 0.05"},
      {{"--solver", "sqp", "--presmooth", "1,3"}, "strictly decreasing and > 0.1, got 1"},
      {{"--solver", "sqp", "--presmooth", "inf"}, "--presmooth must list finite widths"},
      {{"--solver", "sqp", "--presmooth", "1m"}, "--presmooth must list numbers (m), got '1m'"},
      {{"--solver", "sqp", "--presmooth", "3,,1"}, "--presmooth must be a comma-separated list"},
      {{"--solver", "hybrid", "--presmooth", "1"},
       "--presmooth applies to NLP solvers and compositions, not to 'hybrid'"},
      {{"--solver", "sqp", "--presmooth", "3", "--screen", "-1"}, "--screen must be >= 0, got -1"},
      {{"--solver", "sqp", "--presmooth", "3", "--screen", "2", "--screen-steps", "-5"},
       "--screen-steps must be >= 0 (0 = the scenario's), got -5"},
      {{"--solver", "sqp", "--screen", "3"},
       "--screen 3 needs a smoothing continuation (--presmooth W1,...)"},
      {{"--solver", "hybrid+sqp", "--budget", "fast", "--presmooth", "none", "--screen", "3"},
       "--screen 3 needs a smoothing continuation"},
      {{"--solver", "hybrid+sqp", "--budget", "screened", "--presmooth", "none"},
       "--budget screened's screened start needs a smoothing continuation"},
      {{"--solver", "pso", "--screen", "2"},
       "--screen applies to NLP solvers and compositions, not to 'pso'"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = base;
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    SCOPED_TRACE(c.extra.back());
    expect_usage_error(run_updraft(args, dir.path()), c.fragment);
    EXPECT_FALSE(fs::exists(dir.path() / "res"));
  }
  expect_usage_error(run_updraft({"solve", "S1", "--solver", "nosuch", "--out", "res"}, dir.path()),
                     "--solver: unknown solver 'nosuch'");
  expect_usage_error(run_updraft({"solve", "M1", "--solver", "ds", "--out", "res"}, dir.path()),
                     "closed-cycle");
  expect_usage_error(
      run_updraft({"solve", "nosuch.toml", "--solver", "ds", "--out", "res"}, dir.path()),
      "nosuch.toml");
  EXPECT_FALSE(fs::exists(dir.path() / "res"));
  // --out naming a file: refused before solving.
  std::ofstream(dir.path() / "file") << "x";
  expect_usage_error(
      run_updraft({"solve", "S1", "--solver", "ds", "--budget", "small", "--out", "file"},
                  dir.path()),
      "not a directory");
}

// --option reaches the NLP backend of a solve: Ipopt's max_iter = 2 ends each stage of the
// pipeline after 2 iterations, and result.json keeps every iteration in "iteration_log".
TEST(SolveCommand, BackendOptionsReachIpoptAndResultJsonKeepsTheIterations) {
  ScratchDir dir("solve");
  const RunResult r = run_updraft({"solve", "S1", "--solver", "ipopt", "--budget", "small",
                                   "--option", "ipopt.max_iter=2", "--out", "res"},
                                  dir.path());
  ASSERT_NE(r.code, 2) << r.err;
  const nlohmann::json j = result_json(dir, "res");
  const auto& log = j["iteration_log"];
  ASSERT_TRUE(log.is_array());
  ASSERT_FALSE(log.empty());
  // The pipeline numbers the records over all its stages; each stage (phase) holds Ipopt's
  // iterations 0, 1 and 2.
  std::map<std::string, int> records;
  int previous = -1;
  for (const auto& rec : log) {
    const std::string phase = rec["phase"];
    EXPECT_NE(phase.find("ipopt"), std::string::npos) << phase;
    EXPECT_EQ(rec["iteration"].get<int>(), previous + 1) << rec.dump();
    previous = rec["iteration"].get<int>();
    EXPECT_GE(rec["inf_du"].get<double>(), 0.0) << rec.dump();
    EXPECT_GE(rec["inf_pr"].get<double>(), 0.0) << rec.dump();
    ++records[phase];
  }
  for (const auto& [phase, n] : records) EXPECT_EQ(n, 3) << phase;
  EXPECT_EQ(j["iterations"].get<int>(), 2 * static_cast<int>(records.size())) << j["iterations"];

  const RunResult bad = run_updraft(
      {"solve", "S1", "--solver", "ipopt", "--option", "ipopt.max_iters=2", "--out", "bad"},
      dir.path());
  EXPECT_EQ(bad.code, 2) << bad.err;
  EXPECT_NE(bad.err.find("unknown ipopt option 'max_iters'"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace updraft
