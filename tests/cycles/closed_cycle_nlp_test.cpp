// The closed-cycle NLP pipeline (solve_closed_cycle_nlp) with the real NLopt and Ipopt backends on
// S1 (MODELS.md section 4), and the progress callback of both closed-cycle pipelines.

#include "best_known.hpp"
#include "updraft/cycles/closed_cycle_nlp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <utility>

#include "cycles/cycle_setup.hpp"
#include "problems/glider_fixtures.hpp"
#include "updraft/solvers/ipopt_solver.hpp"
#include "updraft/solvers/nlopt_solver.hpp"
#include "updraft/solvers/nlp_adapters.hpp"
#include "updraft/sqp/sparse_sqp.hpp"

namespace updraft {
namespace {

using testing::CycleSetup;

constexpr int kSteps = 200;

// SLSQP on single shooting (36 unknowns, 5 periodicity constraints, the control-bound rows, the
// airspeed box as an integrated penalty) from the 20 deg soaring circle. Measured: 12.48 m at
// tf = 16.2 s, closure ratio 1e-8 (a local optimum; bounds at every instant); asserted: a
// feasible cycle above the seed's HS figure (Table 2-9, 8.6 m) and a consistent stage record.
TEST(SolveClosedCycleNlp, SlsqpOnS1ReachesAFeasibleHighCycle) {
  const CycleSetup s1(/*s2=*/false, kSteps);  // S1 from its 20-degree circle
  const auto& [ocp, controls, ss, guess] = s1;
  NloptSolver slsqp;
  ClosedCycleNlpOptions o;
  o.transcription = CycleTranscription::kSingleShooting;
  const ClosedCycleSolveResult r = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, slsqp, o);
  ASSERT_TRUE(is_usable(r.solve.status)) << r.solve.message;
  EXPECT_TRUE(r.cycle.feasible) << r.cycle.summary();
  EXPECT_GT(r.cycle.altitude_gain_m, 8.6) << r.cycle.summary();
  EXPECT_GE(r.cycle.min_airspeed_mps, 3.0);
  ASSERT_EQ(r.stages.size(), 2u);
  EXPECT_EQ(r.stages[0].name, "smooth");
  EXPECT_EQ(r.stages[1].name, "exact");
  EXPECT_EQ(r.stages[0].cost_evals + r.stages[1].cost_evals, r.solve.cost_evals);
  EXPECT_EQ(r.solve.solver_name, "nlopt:slsqp");
  const CycleAnalysis again = analyze_cycle(*ocp, controls, kSteps, r.solve.solution);
  EXPECT_EQ(again.altitude_gain_m, r.cycle.altitude_gain_m);
}

// Ipopt on multiple shooting with a 40-iteration budget per stage: the pipeline maps the node
// vector back to a shooting vector of the right size, analysed on the exact model.
TEST(SolveClosedCycleNlp, IpoptOnMultipleShootingReturnsAShootingVector) {
  const CycleSetup s1(/*s2=*/false, kSteps);  // S1 from its 20-degree circle
  const auto& [ocp, controls, ss, guess] = s1;
  IpoptOptions io;
  io.max_iterations = 40;
  IpoptSolver ipopt(io);
  ClosedCycleNlpOptions o;
  const ClosedCycleSolveResult r = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, ipopt, o);
  ASSERT_EQ(r.solve.solution.size(), ss.num_variables()) << r.solve.message;
  EXPECT_GT(r.solve.cost_evals, 0);
  const CycleAnalysis again = analyze_cycle(*ocp, controls, kSteps, r.solve.solution);
  EXPECT_EQ(again.altitude_gain_m, r.cycle.altitude_gain_m);
  EXPECT_EQ(again.feasible, r.cycle.feasible);
}

// The multiple-shooting derivatives on two threads are the one-thread values bit for bit, so
// the SQP's S1 solve from the soaring circle (stage 1 cut at 15 iterations) is identical too.
TEST(SolveClosedCycleNlp, TwoDerivativeThreadsGiveTheOneThreadResult) {
  const CycleSetup s1(/*s2=*/false, kSteps);  // S1 from its 20-degree circle
  const auto& [ocp, controls, ss, guess] = s1;
  const MultipleShooting ms(ocp, controls, kSteps);
  const Vector z = ms.from_single_shooting(ss, guess);
  const MultipleShootingNlp one(ms), two(ms, 2);
  EXPECT_EQ(one.num_threads(), 1);
  EXPECT_EQ(two.num_threads(), 2);
  Vector lambda(ms.num_constraints());
  for (int i = 0; i < lambda.size(); ++i) lambda(i) = std::sin(0.3 * i + 0.1);
  Vector j1(ms.jacobian_rows().size()), j2(j1.size());
  Vector h1(ms.hessian_rows().size()), h2(h1.size());
  one.jacobian_values(z, j1);
  two.jacobian_values(z, j2);
  one.hessian_values(z, 1.0, lambda, h1);
  two.hessian_values(z, 1.0, lambda, h2);
  EXPECT_TRUE((j1.array() == j2.array()).all());
  EXPECT_TRUE((h1.array() == h2.array()).all());
  // Both from one pass (what the SQP calls), on one and on two threads: the same values.
  for (const MultipleShootingNlp* nlp : {&one, &two}) {
    Vector j3 = Vector::Constant(j1.size(), std::nan("")), h3 = Vector::Constant(h1.size(), 0.5);
    nlp->jacobian_and_hessian_values(z, 1.0, lambda, j3, h3);
    EXPECT_TRUE((j3.array() == j1.array()).all()) << nlp->num_threads() << " thread(s)";
    EXPECT_TRUE((h3.array() == h1.array()).all()) << nlp->num_threads() << " thread(s)";
  }
  EXPECT_THROW(MultipleShootingNlp(ms, -1), std::invalid_argument);

  ClosedCycleSolveResult results[2];
  for (int threads : {1, 2}) {
    sqp::SparseSqpOptions so;
    so.max_iterations = 15;
    sqp::SparseSqpSolver solver(so);
    ClosedCycleNlpOptions o;
    o.exact_resolve = false;
    o.num_threads = threads;
    results[threads - 1] = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, solver, o);
  }
  ASSERT_EQ(results[0].solve.solution.size(), ss.num_variables()) << results[0].solve.message;
  EXPECT_GE(results[0].solve.iterations, 15) << results[0].solve.message;
  EXPECT_EQ(results[0].solve.iterations, results[1].solve.iterations);
  EXPECT_EQ(results[0].solve.message, results[1].solve.message);
  EXPECT_TRUE((results[0].solve.solution.array() == results[1].solve.solution.array()).all());
  EXPECT_EQ(results[0].cycle.altitude_gain_m, results[1].cycle.altitude_gain_m);
}

// The screened start on S2 (MODELS.md section 4) from the fixture's figure eight: the SQP's first
// local solve alone (3 m, 1 m continuation, no basin hops) ends more than 1 % below the best known
// cycle (docs/best_cycles.md); screening 30 random manoeuvres on the 3 m wind on 50 RK4 steps
// finds a start within 1 % of it. The screening runs its candidates on two threads with the
// one-thread result.
TEST(SolveClosedCycleNlp, ScreenedStartReachesTheBestKnownS2BandOnAnyThreadCount) {
  const CycleSetup setup(true, kSteps);
  const auto& [ocp, controls, ss, guess] = setup;
  ClosedCycleNlpOptions o;
  o.presmoothing_m = {3.0, 1.0};
  sqp::SparseSqpSolver plain_solver;
  const auto plain = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, plain_solver, o);
  ASSERT_TRUE(is_usable(plain.solve.status)) << plain.solve.message;
  EXPECT_LT(plain.cycle.altitude_gain_m, 0.99 * testing::kBestKnownS2GainM) << plain.cycle.summary();

  o.screening_starts = 30;
  o.screening_steps = 50;
  ClosedCycleSolveResult screened[2];
  for (int threads : {1, 2}) {
    sqp::SparseSqpSolver solver;
    o.num_threads = threads;
    screened[threads - 1] = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, solver, o);
  }
  const ClosedCycleSolveResult& r = screened[0];
  ASSERT_TRUE(is_usable(r.solve.status)) << r.solve.message;
  EXPECT_TRUE(r.cycle.feasible) << r.cycle.summary();
  EXPECT_GE(r.cycle.altitude_gain_m, 0.99 * testing::kBestKnownS2GainM) << r.cycle.summary();
  // Stages: screen0..screen30 on the 3 m wind, then the rest of the continuation from the winner
  // (on the problem's own steps: its 3 m stage again).
  ASSERT_GE(r.stages.size(), 31u + 3u);
  for (int k = 0; k <= 30; ++k) {
    EXPECT_EQ(r.stages[k].name, "screen" + std::to_string(k) + ":smooth3m");
    EXPECT_EQ(r.stages[k].smoothing_m, 3.0);
  }
  EXPECT_EQ(r.stages[31].name, "smooth3m");
  EXPECT_EQ(r.stages[32].name, "smooth1m");
  EXPECT_EQ(r.stages[33].name, "smooth");
  EXPECT_EQ(r.solve.cost_evals, screened[1].solve.cost_evals);
  EXPECT_TRUE((r.solve.solution.array() == screened[1].solve.solution.array()).all());
  EXPECT_EQ(r.cycle.altitude_gain_m, screened[1].cycle.altitude_gain_m);
}

// ClosedCycleNlpOptions::screening_max_iterations caps every screening solve (and only those): a
// cap of 5 leaves no screen converged, each stopped by its budget, and the continuation after them
// runs uncapped from the best of them.
TEST(SolveClosedCycleNlp, ScreeningIterationCapStopsEveryScreen) {
  const CycleSetup setup(false, kSteps);
  const auto& [ocp, controls, ss, guess] = setup;
  ClosedCycleNlpOptions o;
  o.presmoothing_m = {3.0, 1.0};
  o.screening_starts = 3;
  o.screening_steps = 50;
  o.screening_max_iterations = 5;
  sqp::SparseSqpSolver solver;
  const auto r = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, solver, o);
  ASSERT_GE(r.stages.size(), 4u);
  for (int k = 0; k <= 3; ++k) {
    const auto& stage = r.stages[k];
    EXPECT_EQ(stage.name, "screen" + std::to_string(k) + ":smooth3m");
    EXPECT_NE(stage.status, SolverStatus::kConverged) << stage.name;
    EXPECT_LE(stage.grad_evals, 5 + 2) << stage.name;  // one per iteration, the guess, the end
  }
  bool uncapped_stage_converged = false;
  for (std::size_t k = 4; k < r.stages.size(); ++k)
    uncapped_stage_converged |= r.stages[k].status == SolverStatus::kConverged;
  EXPECT_TRUE(uncapped_stage_converged);
}

// The screening's pruning rule (ClosedCycleNlpOptions::screening_prune_iteration) on S1 from the
// fixture's circle, 12 manoeuvres on 50 RK4 steps: the pruned screens run the same records as the
// unpruned ones up to the judged iteration and then stop; only screens from kScreeningPruneLag on
// are pruned, none of them converged; the whole screening costs less, and the result is the same
// on one and two threads.
TEST(SolveClosedCycleNlp, ScreeningPruningStopsScreensFarBelowTheBestConverged) {
  const CycleSetup setup(false, kSteps);
  const auto& [ocp, controls, ss, guess] = setup;
  ClosedCycleNlpOptions o;
  o.presmoothing_m = {10.0};
  o.screening_starts = 12;
  o.screening_steps = 50;
  o.screening_max_iterations = 40;
  o.exact_resolve = false;
  sqp::SparseSqpSolver unpruned_solver;
  const auto unpruned = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, unpruned_solver, o);
  o.screening_prune_iteration = 15;
  o.screening_prune_fraction = 0.8;
  ClosedCycleSolveResult pruned[2];
  for (int threads : {1, 2}) {
    sqp::SparseSqpSolver solver;
    o.num_threads = threads;
    pruned[threads - 1] = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, solver, o);
  }
  const ClosedCycleSolveResult& r = pruned[0];
  ASSERT_TRUE(is_usable(r.solve.status)) << r.solve.message;
  ASSERT_GE(r.stages.size(), 13u);
  ASSERT_GE(unpruned.stages.size(), 13u);
  int pruned_screens = 0;
  long screening_evals = 0, unpruned_screening_evals = 0;
  for (int k = 0; k <= 12; ++k) {
    const CycleSolveStage& a = r.stages[k];
    const CycleSolveStage& b = unpruned.stages[k];
    ASSERT_EQ(a.name, "screen" + std::to_string(k) + ":smooth10m");
    screening_evals += a.grad_evals;
    unpruned_screening_evals += b.grad_evals;
    if (a.grad_evals == b.grad_evals) {
      EXPECT_EQ(a.status, b.status) << a.name;
      EXPECT_EQ(a.objective, b.objective) << a.name;
      continue;
    }
    ++pruned_screens;
    EXPECT_GE(k, kScreeningPruneLag) << a.name;
    EXPECT_NE(a.status, SolverStatus::kConverged) << a.name;
    EXPECT_LE(a.grad_evals, o.screening_prune_iteration + 2) << a.name;
    EXPECT_LT(a.grad_evals, b.grad_evals) << a.name;
  }
  EXPECT_GE(pruned_screens, 1);
  EXPECT_LT(screening_evals, unpruned_screening_evals);
  EXPECT_EQ(r.solve.cost_evals, pruned[1].solve.cost_evals);
  EXPECT_TRUE((r.solve.solution.array() == pruned[1].solve.solution.array()).all());
  EXPECT_EQ(r.cycle.altitude_gain_m, pruned[1].cycle.altitude_gain_m);
}

// The warm continuation on S1 from the fixture's soaring circle (3 m, 1 m continuation, then the
// 0.1 m and exact stages): the stages after the first start warm from the converged stage before
// them (a warm stage that does not converge is repeated cold, "<stage>-cold"), and the pipeline
// takes fewer SQP iterations than the cold one. Its end point is a neighbouring local optimum,
// not always as high (measured: 16.03 m against 16.17 m cold). Asserted: both feasible, the warm
// one with fewer iterations and within 2 % of the cold one's gain.
TEST(SolveClosedCycleNlp, WarmContinuationTakesFewerIterationsForTheSameCycle) {
  const CycleSetup setup(false, kSteps);
  const auto& [ocp, controls, ss, guess] = setup;
  ClosedCycleNlpOptions o;
  o.presmoothing_m = {3.0, 1.0};
  ClosedCycleSolveResult results[2];
  for (bool warm : {false, true}) {
    sqp::SparseSqpSolver solver;
    o.warm_continuation = warm;
    results[warm ? 1 : 0] = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, solver, o);
  }
  const ClosedCycleSolveResult& cold = results[0];
  const ClosedCycleSolveResult& warm = results[1];
  ASSERT_TRUE(is_usable(cold.solve.status)) << cold.solve.message;
  ASSERT_TRUE(is_usable(warm.solve.status)) << warm.solve.message;
  EXPECT_TRUE(cold.cycle.feasible) << cold.cycle.summary();
  EXPECT_TRUE(warm.cycle.feasible) << warm.cycle.summary();
  EXPECT_GE(warm.cycle.altitude_gain_m, cold.cycle.altitude_gain_m * (1.0 - 2e-2))
      << warm.cycle.summary() << " vs " << cold.cycle.summary();
  EXPECT_LT(warm.solve.iterations, cold.solve.iterations)
      << warm.solve.iterations << " vs " << cold.solve.iterations;
  ASSERT_GE(warm.stages.size(), 4u);
  EXPECT_EQ(warm.stages[0].name, "smooth3m");
  for (const CycleSolveStage& st : warm.stages)
    EXPECT_TRUE(st.name == "smooth3m" || st.name == "smooth1m" || st.name == "smooth1m-cold" ||
                st.name == "smooth" || st.name == "smooth-cold" || st.name == "exact" ||
                st.name == "exact-cold")
        << st.name;
}

TEST(ClosedCycleNlpOptions, ValidationNamesFieldAndValue) {
  ClosedCycleNlpOptions o;
  const std::pair<std::function<void()>, std::string> bad_fields[] = {
      {[&o] { o.num_threads = -1; }, "ClosedCycleNlpOptions.num_threads"},
      {[&o] { o.smoothing_m = -1.0; }, "ClosedCycleNlpOptions.smoothing_m"},
      {[&o] { o.presmoothing_m = {0.05}; }, "ClosedCycleNlpOptions.presmoothing_m"},
      {[&o] {
         o.presmoothing_m = {1.0, 3.0};
       },
       "ClosedCycleNlpOptions.presmoothing_m"},
      {[&o] { o.presmoothing_m = {std::nan("")}; }, "ClosedCycleNlpOptions.presmoothing_m"},
      {[&o] {
         o.presmoothing_m = {3.0};
         o.screening_starts = -1;
       },
       "ClosedCycleNlpOptions.screening_starts"},
      {[&o] { o.screening_starts = 5; }, "ClosedCycleNlpOptions.screening_starts"},
      {[&o] {
         o.presmoothing_m = {3.0};
         o.screening_starts = 5;
         o.screening_steps = -1;
       },
       "ClosedCycleNlpOptions.screening_steps"},
      {[&o] { o.screening_max_iterations = -2; },
       "ClosedCycleNlpOptions.screening_max_iterations"},
      {[&o] { o.screening_prune_iteration = 0; },
       "ClosedCycleNlpOptions.screening_prune_iteration"},
      {[&o] { o.screening_prune_fraction = 1.5; },
       "ClosedCycleNlpOptions.screening_prune_fraction"},
      {[&o] { o.screening_prune_fraction = std::nan(""); },
       "ClosedCycleNlpOptions.screening_prune_fraction"},
  };
  for (const auto& [make_bad, field] : bad_fields) {
    o = ClosedCycleNlpOptions();
    make_bad();
    try {
      o.validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
  ClosedCycleNlpOptions continuation;
  continuation.presmoothing_m = {3.0, 1.0};
  EXPECT_NO_THROW(continuation.validate());
  const CycleSetup s1(/*s2=*/false, kSteps);  // S1 from its 20-degree circle
  const auto& [ocp, controls, ss, guess] = s1;
  NloptSolver slsqp;
  const auto r = solve_closed_cycle_nlp(ocp, controls, kSteps, guess, slsqp, o);
  EXPECT_EQ(r.solve.status, SolverStatus::kInvalidOptions);
}

// The box pipeline's callback sees every stage's records, renumbered and prefixed; returning
// false stops the whole pipeline with a usable kUserStopped and no further stage.
TEST(SolveClosedCycle, CallbackSeesPrefixedRecordsAndCanStop) {
  const CycleSetup s1(/*s2=*/false, kSteps);  // S1 from its 20-degree circle
  const auto& [ocp, controls, ss, guess] = s1;
  ClosedCycleSolveOptions o;
  o.solver = "ds";
  o.ds.max_iterations = 30;
  o.continuation_iterations = 10;
  std::vector<IterationRecord> seen;
  o.callback = [&seen](const IterationRecord& r) {
    seen.push_back(r);
    return true;
  };
  const auto full = solve_closed_cycle(ocp, controls, kSteps, guess, o);
  ASSERT_TRUE(is_usable(full.solve.status)) << full.solve.message;
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.front().phase.rfind("s1:", 0), 0u) << seen.front().phase;
  bool saw_s2 = false;
  for (std::size_t i = 1; i < seen.size(); ++i) {
    EXPECT_GE(seen[i].cost_evals, seen[i - 1].cost_evals);
    saw_s2 = saw_s2 || seen[i].phase.rfind("s2:", 0) == 0;
  }
  EXPECT_TRUE(saw_s2);

  int calls = 0;
  o.callback = [&calls](const IterationRecord&) { return ++calls < 5; };
  const auto stopped = solve_closed_cycle(ocp, controls, kSteps, guess, o);
  EXPECT_EQ(stopped.solve.status, SolverStatus::kUserStopped) << stopped.solve.message;
  EXPECT_EQ(calls, 5);
  EXPECT_EQ(stopped.stages.size(), 1u);
}

}  // namespace
}  // namespace updraft
