// Global + local compositions (solve_closed_cycle_composed, "hybrid+sqp") and the basin hopping of
// the NLP pipeline (ClosedCycleNlpOptions::basin_hops), with the real SQP backend on S1.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "best_known.hpp"
#include "cycles/cycle_setup.hpp"
#include "updraft/cycles/composition.hpp"
#include "updraft/cycles/scenario_solve.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/cycles/closed_cycle_nlp.hpp"
#include "updraft/sqp/sparse_sqp.hpp"

namespace updraft {
namespace {

using testing::CycleSetup;

constexpr int kSteps = 200;

bool has_stage(const ClosedCycleSolveResult& r, const std::string& name) {
  return std::any_of(r.stages.begin(), r.stages.end(),
                     [&](const CycleSolveStage& st) { return st.name == name; });
}

TEST(ComposedSolverName, SplitsAGlobalBoxSolverAndALocalNlpBackend) {
  const auto a = parse_composed_solver("hybrid+sqp");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->global, "hybrid");
  EXPECT_EQ(a->local, "sqp");
  const auto b = parse_composed_solver("pso+nlopt:slsqp");
  ASSERT_TRUE(b);
  EXPECT_EQ(b->local, "nlopt:slsqp");
  EXPECT_EQ(cycle_transcription_for("pso+nlopt:slsqp"),
            CycleTranscription::kSingleShooting);
  EXPECT_EQ(cycle_transcription_for("ds+ipopt"), CycleTranscription::kMultipleShooting);
  for (const char* bad : {"hybrid", "sqp+hybrid", "hybrid+", "+sqp", "hybrid+hybrid",
                          "hybrid+nlopt:nope", "hybrid+sqp+ipopt"}) {
    EXPECT_FALSE(parse_composed_solver(bad)) << bad;
  }
}

TEST(ClosedCycleNlpOptions, BasinHopOptionsAreValidatedByName) {
  struct Case {
    void (*set)(ClosedCycleNlpOptions&);
    const char* field;
  };
  const Case cases[] = {
      {[](ClosedCycleNlpOptions& o) { o.basin_hops = -1; }, "ClosedCycleNlpOptions.basin_hops"},
      {[](ClosedCycleNlpOptions& o) { o.hop_size = 0.0; }, "ClosedCycleNlpOptions.hop_size"},
      {[](ClosedCycleNlpOptions& o) { o.hop_size = 1.5; }, "ClosedCycleNlpOptions.hop_size"},
      {[](ClosedCycleNlpOptions& o) { o.hop_size = std::nan(""); },
       "ClosedCycleNlpOptions.hop_size"},
      {[](ClosedCycleNlpOptions& o) { o.hop_min_gain_m = -1e-3; },
       "ClosedCycleNlpOptions.hop_min_gain_m"},
      {[](ClosedCycleNlpOptions& o) { o.hop_batch = 0; }, "ClosedCycleNlpOptions.hop_batch"},
      {[](ClosedCycleNlpOptions& o) { o.warm_continuation_iterations = 0; },
       "ClosedCycleNlpOptions.warm_continuation_iterations"},
  };
  for (const Case& c : cases) {
    ClosedCycleNlpOptions o;
    c.set(o);
    try {
      o.validate();
      ADD_FAILURE() << c.field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    }
  }
}

// HS with its default budget from S1.toml's guess (a 20 deg soaring circle), then the SQP with 2
// basin hops. Which local optimum the SQP reaches from HS's cycle turns on rounding (the CPU's
// vector width, the RK4 kernels); the hops make the composition keep a feasible cycle either way.
// Asserted: feasible and within 5 % of the best known S1 cycle (docs/best_cycles.md), both phases
// recorded, counts summed, the exact-wind re-solve of the kept cycle warm-started, and the
// reported gain that of the returned vector on the exact model.
TEST(SolveClosedCycleComposed, HybridThenSqpReachesTheBestKnownS1Cycle) {
  const ScenarioProblem p = build_problem(load_scenario("S1"));
  auto ocp = std::dynamic_pointer_cast<const ClosedCycleOcp>(p.ocp);
  ASSERT_TRUE(ocp);
  // hybrid+sqp's global phase: the tuned HS (composition_global_method("hybrid")).
  ClosedCycleSolveOptions global(composition_global_method("hybrid"));
  ClosedCycleNlpOptions local;
  local.transcription = cycle_transcription_for("sqp");
  local.basin_hops = 2;
  auto sqp = backends::make_nlp_solver("sqp");
  const ClosedCycleSolveResult r =
      solve_closed_cycle_composed(ocp, p.controls, p.steps, p.guess, global, *sqp, local);
  std::printf("[composed] %s: gain %.4f m, %.2f s\n", r.solve.message.c_str(),
              r.cycle.altitude_gain_m, r.solve.wall_time_s);
  ASSERT_TRUE(is_usable(r.solve.status)) << r.solve.message;
  EXPECT_EQ(r.solve.solver_name, "hybrid-lbfgs+sqp");
  EXPECT_TRUE(r.cycle.feasible) << r.cycle.summary();
  // Measured 18.79 m: a local optimum 4.4 % below the best known cycle (which 10 of 40 random
  // manoeuvres with 10 hops reach); asserted within 5 %.
  EXPECT_GT(r.cycle.altitude_gain_m, 0.95 * testing::kBestKnownS1GainM) << r.cycle.summary();
  long cost = 0;
  bool global_stage = false, local_stage = false;
  const CycleSolveStage* exact = nullptr;
  for (const CycleSolveStage& st : r.stages) {
    cost += st.cost_evals;
    global_stage = global_stage || st.name == "s1";
    local_stage = local_stage || st.name == "local:smooth";
    // The last exact-wind stage is the re-solve of the cycle kept (a first local solve that
    // ends infeasible gets a cold exact stage as a repair; the hops' exact stages come later).
    if (st.name.ends_with(":exact")) exact = &st;
  }
  EXPECT_TRUE(global_stage);
  EXPECT_TRUE(local_stage);
  // The exact-wind re-solve starts from the converged smoothed-wind cycle with
  // CommonOptions::warm_start, a few dozen evaluations at most (its budget is 10 iterations; a
  // re-solve that ends infeasible keeps the smoothed-wind cycle).
  ASSERT_NE(exact, nullptr);
  EXPECT_LE(exact->cost_evals, 60);
  EXPECT_EQ(cost, r.solve.cost_evals);
  EXPECT_EQ(r.guess, p.guess);
  const CycleAnalysis again = analyze_cycle(*ocp, p.controls, p.steps, r.solve.solution);
  EXPECT_EQ(again.altitude_gain_m, r.cycle.altitude_gain_m);
}

// With a screened start, the global phase runs in screen 0's task, alongside the screens of the
// random manoeuvres: on two threads the result is the one-thread result to the bit, the global
// phase's stages come first, then the screens in order, and the result reads as started from the
// scenario's guess (S1, the screened budget with 6 manoeuvres).
TEST(SolveClosedCycleComposed, ScreenedStartAlongsideTheGlobalPhaseGivesTheOneThreadResult) {
  const Scenario scenario = load_scenario("S1");
  CycleSolveSettings s;
  s.solver = "hybrid+sqp";
  s.budget = SolveBudget::kScreened;
  s.screening_starts = 6;
  CycleSolveRun runs[2];
  for (int threads : {1, 2}) {
    s.threads = threads;
    runs[threads - 1] = solve_scenario_cycle(scenario, s);
  }
  const ClosedCycleSolveResult& r = runs[0].result;
  ASSERT_TRUE(is_usable(r.solve.status)) << r.solve.message;
  EXPECT_TRUE(r.cycle.feasible) << r.cycle.summary();
  ASSERT_GE(r.stages.size(), 1u + 7u);
  EXPECT_EQ(r.stages[0].name, "s1");
  for (int k = 0; k <= 6; ++k)
    EXPECT_EQ(r.stages[1 + k].name, "local:screen" + std::to_string(k) + ":smooth10m");
  EXPECT_EQ(r.guess, runs[0].problem.guess);
  const ClosedCycleSolveResult& r2 = runs[1].result;
  ASSERT_EQ(r.stages.size(), r2.stages.size());
  for (std::size_t k = 0; k < r.stages.size(); ++k) {
    EXPECT_EQ(r.stages[k].name, r2.stages[k].name);
    EXPECT_EQ(r.stages[k].objective, r2.stages[k].objective) << r.stages[k].name;
  }
  EXPECT_EQ(r.solve.cost_evals, r2.solve.cost_evals);
  EXPECT_TRUE((r.solve.solution.array() == r2.solve.solution.array()).all());
  EXPECT_EQ(r.cycle.altitude_gain_m, r2.cycle.altitude_gain_m);
}

// When the global phase ends far from a closed cycle and the local solve cannot close it, the local
// solver runs once more from the global phase's start. Forced here by one DS iteration as the
// global phase and an SQP held to one iteration per stage: both local phases are recorded, and the
// result closes no worse than the global phase's cycle.
TEST(SolveClosedCycleComposed, UnclosedGlobalResultAlsoStartsTheLocalSolverFromTheGuess) {
  const ScenarioProblem p = build_problem(load_scenario("S1"));
  auto ocp = std::dynamic_pointer_cast<const ClosedCycleOcp>(p.ocp);
  ASSERT_TRUE(ocp);
  ClosedCycleSolveOptions global("ds-lbfgs");
  global.penalty_scales = {1.0};
  global.ds.max_iterations = 1;
  global.exact_polish_iterations = 0;
  global.restore_feasibility = false;
  global.rescue_attempts = 0;
  const ClosedCycleSolveResult g = solve_closed_cycle(ocp, p.controls, p.steps, p.guess, global);
  ASSERT_FALSE(g.cycle.feasible) << g.cycle.summary();
  auto sqp = backends::make_nlp_solver("sqp", 1);
  ClosedCycleNlpOptions local;
  const ClosedCycleSolveResult r =
      solve_closed_cycle_composed(ocp, p.controls, p.steps, p.guess, global, *sqp, local);
  EXPECT_TRUE(has_stage(r, "local:smooth"));
  EXPECT_TRUE(has_stage(r, "local-from-guess:smooth")) << r.solve.message;
  EXPECT_LE(r.cycle.max_closure_ratio, g.cycle.max_closure_ratio);
  EXPECT_EQ(r.solve.solver_name, "ds-lbfgs+sqp");
}

// When the local solve cannot improve a feasible global cycle, the local solver also runs from the
// global phase's start; the global cycle stays if that does not improve it either. Forced by an
// SQP held to zero iterations after a DS phase.
TEST(SolveClosedCycleComposed, UnimprovedGlobalCycleAlsoStartsTheLocalSolverFromTheGuess) {
  const ScenarioProblem p = build_problem(load_scenario("S1"));
  auto ocp = std::dynamic_pointer_cast<const ClosedCycleOcp>(p.ocp);
  ASSERT_TRUE(ocp);
  ClosedCycleSolveOptions global("ds-lbfgs");
  const ClosedCycleSolveResult g = solve_closed_cycle(ocp, p.controls, p.steps, p.guess, global);
  ASSERT_TRUE(g.cycle.feasible) << g.cycle.summary();
  sqp::SparseSqpOptions held;
  held.max_iterations = 0;  // returns its start
  sqp::SparseSqpSolver sqp(held);
  const ClosedCycleSolveResult r = solve_closed_cycle_composed(
      ocp, p.controls, p.steps, p.guess, global, sqp, ClosedCycleNlpOptions{});
  EXPECT_TRUE(has_stage(r, "local:smooth"));
  EXPECT_TRUE(has_stage(r, "local-from-guess:smooth")) << r.solve.message;
  ASSERT_TRUE(r.cycle.feasible);
  EXPECT_GE(r.cycle.altitude_gain_m, g.cycle.altitude_gain_m);
}

// Basin hopping never returns a worse cycle than the first local solve, repeats exactly for a seed,
// and records its hops as stages "hopK:...".
TEST(SolveClosedCycleNlp, BasinHopsRepeatForASeedAndNeverLoseGain) {
  const CycleSetup f(/*s2=*/false, kSteps);  // S1 from its 20-degree circle
  const auto& [ocp, controls, ss, guess] = f;
  auto sqp = backends::make_nlp_solver("sqp");
  ClosedCycleNlpOptions o;
  const ClosedCycleSolveResult plain =
      solve_closed_cycle_nlp(ocp, controls, kSteps, guess, *sqp, o);
  ASSERT_TRUE(is_usable(plain.solve.status)) << plain.solve.message;
  ASSERT_TRUE(plain.cycle.feasible) << plain.cycle.summary();
  o.basin_hops = 1;
  o.hop_size = 0.01;
  o.seed = 3;
  const ClosedCycleSolveResult a = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, *sqp, o);
  const ClosedCycleSolveResult b = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, *sqp, o);
  std::printf("[hops] plain %.4f m, with hops %.4f m (%s)\n", plain.cycle.altitude_gain_m,
              a.cycle.altitude_gain_m, a.solve.message.substr(a.solve.message.rfind(';')).c_str());
  ASSERT_TRUE(is_usable(a.solve.status)) << a.solve.message;
  EXPECT_TRUE(a.cycle.feasible);
  EXPECT_GE(a.cycle.altitude_gain_m, plain.cycle.altitude_gain_m);
  EXPECT_NE(a.solve.message.find("basin hopping"), std::string::npos) << a.solve.message;
  EXPECT_TRUE(has_stage(a, "hop1:smooth"));
  EXPECT_EQ(a.solve.solution, b.solve.solution);
  EXPECT_EQ(a.stages.size(), b.stages.size());
}

// Rounds of two basin-hop candidates: on two threads the SQP's copies solve them concurrently, and
// the result is that of one thread, stage for stage. The progress callback sees every candidate's
// records (under a lock), and a callback that asks to stop stops the round.
TEST(SolveClosedCycleNlp, BasinHopRoundsGiveTheOneThreadResultOnTwoThreads) {
  const CycleSetup f(/*s2=*/false, kSteps);  // S1 from its 20-degree circle
  const auto& [ocp, controls, ss, guess] = f;
  auto sqp = backends::make_nlp_solver("sqp");
  ASSERT_NE(sqp->concurrent_copy(), nullptr);
  ASSERT_EQ(backends::make_nlp_solver("ipopt")->concurrent_copy(), nullptr);
  ClosedCycleNlpOptions o;
  o.basin_hops = 2;
  o.hop_batch = 2;
  o.seed = 3;
  o.num_threads = 1;
  const ClosedCycleSolveResult one = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, *sqp, o);
  o.num_threads = 2;
  long records = 0;
  o.callback = [&records](const IterationRecord&) {
    ++records;
    return true;
  };
  const ClosedCycleSolveResult two = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, *sqp, o);
  std::printf(
      "[hop rounds] %.4f m (%s), %zu stages, %ld callback records\n", two.cycle.altitude_gain_m,
      two.solve.message.substr(two.solve.message.rfind(';')).c_str(), two.stages.size(), records);
  ASSERT_TRUE(is_usable(two.solve.status)) << two.solve.message;
  EXPECT_TRUE(two.cycle.feasible);
  EXPECT_EQ(one.solve.solution, two.solve.solution);
  EXPECT_EQ(one.solve.message, two.solve.message);
  EXPECT_EQ(one.solve.cost_evals, two.solve.cost_evals);
  ASSERT_EQ(one.stages.size(), two.stages.size());
  for (std::size_t i = 0; i < one.stages.size(); ++i) {
    EXPECT_EQ(one.stages[i].name, two.stages[i].name);
    EXPECT_EQ(one.stages[i].objective, two.stages[i].objective) << one.stages[i].name;
  }
  EXPECT_TRUE(has_stage(two, "hop1:smooth"));
  EXPECT_TRUE(has_stage(two, "hop2:smooth"));
  EXPECT_EQ(records, static_cast<long>(two.solve.history.size()));

  // A callback that asks to stop a few records into the first round stops both candidates: it is
  // not called again, and the incumbent (the first local solve's cycle) is returned.
  const auto first_hop =
      std::find_if(two.solve.history.begin(), two.solve.history.end(),
                   [](const IterationRecord& r) { return r.phase.rfind("hop1:", 0) == 0; });
  ASSERT_NE(first_hop, two.solve.history.end());
  const long stop_after = static_cast<long>(first_hop - two.solve.history.begin()) + 3;
  long seen = 0;
  o.callback = [&seen, stop_after](const IterationRecord&) { return ++seen < stop_after; };
  const ClosedCycleSolveResult stopped =
      solve_closed_cycle_nlp(ocp, controls, kSteps, guess, *sqp, o);
  EXPECT_EQ(seen, stop_after);
  EXPECT_TRUE(is_usable(stopped.solve.status)) << stopped.solve.message;
  EXPECT_LT(stopped.solve.history.size(), two.solve.history.size());
  EXPECT_GE(stopped.cycle.altitude_gain_m, 0.0);
}

// With basin hopping on, a solve from a feasible cycle never ends below it, even when the local
// solve from it does worse: here an SQP held to 2 iterations per stage, started from the SQP's own
// converged S1 cycle (its barrier first pushes the point off its active bounds).
TEST(SolveClosedCycleNlp, BasinHopsNeverEndBelowAFeasibleStart) {
  const CycleSetup f(/*s2=*/false, kSteps);  // S1 from its 20-degree circle
  const auto& [ocp, controls, ss, guess] = f;
  auto sqp = backends::make_nlp_solver("sqp");
  ClosedCycleNlpOptions o;
  const ClosedCycleSolveResult converged =
      solve_closed_cycle_nlp(ocp, controls, kSteps, guess, *sqp, o);
  ASSERT_TRUE(converged.cycle.feasible) << converged.cycle.summary();
  auto short_sqp = backends::make_nlp_solver("sqp", 2);
  const ClosedCycleSolveResult plain =
      solve_closed_cycle_nlp(ocp, controls, kSteps, converged.solve.solution, *short_sqp, o);
  o.basin_hops = 1;
  const ClosedCycleSolveResult hops =
      solve_closed_cycle_nlp(ocp, controls, kSteps, converged.solve.solution, *short_sqp, o);
  std::printf("[hops] start %.4f m; 2-iteration SQP: %s %.4f m; with a hop: %s %.4f m\n",
              converged.cycle.altitude_gain_m, plain.cycle.feasible ? "feasible" : "infeasible",
              plain.cycle.altitude_gain_m, to_string(hops.solve.status),
              hops.cycle.altitude_gain_m);
  ASSERT_TRUE(is_usable(hops.solve.status)) << hops.solve.message;
  EXPECT_TRUE(hops.cycle.feasible);
  EXPECT_GE(hops.cycle.altitude_gain_m, converged.cycle.altitude_gain_m);
}

}  // namespace
}  // namespace updraft
