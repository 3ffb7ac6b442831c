// Closed cycles by collocation with mesh refinement (cycle_collocation.hpp): S1 from its guess
// with the real Ipopt, judged by the common verdict on the exact model.

#include "updraft/cycles/cycle_collocation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "updraft/core/adaptive_integration.hpp"
#include "updraft/core/multiple_shooting.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/solvers/ipopt_solver.hpp"
#include "updraft/solvers/nlp_adapters.hpp"

namespace updraft {
namespace {

// Hermite-Simpson on 30 intervals plus one refinement from S1's guess: a usable solve whose
// cycle, re-integrated by the adaptive integrator under the control polynomial, closes and holds
// every bound; the controls and their rates are periodic; the mesh history is kept.
TEST(CycleCollocation, HermiteSimpsonOnS1EndsFeasibleUnderTheCommonVerdict) {
  const Scenario scenario = load_scenario("S1");
  const ScenarioProblem problem = build_problem(scenario);
  const auto ocp = std::dynamic_pointer_cast<const ClosedCycleOcp>(problem.ocp);
  ASSERT_TRUE(ocp);
  const Trajectory guess =
      SingleShooting(ocp, problem.controls, problem.steps).simulate(problem.guess);
  CycleCollocationOptions o;
  o.intervals = 30;
  o.refinement.max_refinements = 1;
  IpoptSolver ipopt;
  const CycleCollocationResult r = solve_cycle_collocation(ocp, guess, ipopt, o);
  ASSERT_TRUE(is_usable(r.refinement.result.status)) << r.refinement.result.message;
  EXPECT_TRUE(r.cycle.feasible) << r.cycle.violation;
  EXPECT_TRUE(r.cycle.bounds_held);
  EXPECT_TRUE(r.reintegrated.ok);
  EXPECT_LE(r.cycle.max_closure_ratio, 1.0);
  EXPECT_GT(r.cycle.altitude_gain_m, 15.0);  // S1's best known 36-parameter cycle: 19.67 m
  EXPECT_NEAR(r.cycle.altitude_gain_m, r.collocated_gain_m, 0.05);
  EXPECT_GE(r.cycle.tf_s, 2.0);
  EXPECT_LE(r.cycle.tf_s, 20.0);
  ASSERT_GE(r.refinement.history.size(), 1u);
  EXPECT_EQ(r.refinement.history.front().intervals, 30);
  EXPECT_EQ(r.refinement.history.back().intervals, r.refinement.collocation->intervals());

  const Collocation& c = *r.refinement.collocation;
  EXPECT_TRUE(c.options().periodic_controls);
  const Vector& z = r.solution;
  auto ws = c.make_workspace();
  Vector g(c.num_constraints());
  c.constraints(z, g, ws);
  for (int i = c.periodic_row(); i < c.num_constraints(); ++i) EXPECT_NEAR(g(i), 0.0, 1e-6);
  for (int ch = 0; ch < 2; ++ch)
    EXPECT_NEAR(z(c.control_index(0) + ch), z(c.control_index(c.num_points() - 1) + ch), 1e-6);

  // The verdict is a function of the solution: the same again, and its trajectory is the
  // re-integration (first sample the first point, last at tf).
  Trajectory tr;
  const Collocation verdict(ocp, c.method(), c.mesh(), c.options());
  const CycleAnalysis again = analyze_collocated_cycle(verdict, z, {}, o.samples_per_interval, &tr);
  EXPECT_EQ(again.altitude_gain_m, r.cycle.altitude_gain_m);
  EXPECT_EQ(tr.t(tr.t.size() - 1), r.cycle.tf_s);
  EXPECT_NEAR(tr.x(tr.x.rows() - 1, kH) - tr.x(0, kH), r.cycle.altitude_gain_m, 1e-12);
}

// S1 posed with its own controls (15 periodic Hermite bank segments, a constant CL): started
// from the multiple-shooting optimum of the same problem, Hermite-Simpson collocation finds the
// same cycle, and the re-integrated trajectory flies exactly the parameterization's controls.
// Without the airspeed margin the two gains (both re-integrated) agree within 0.05 %; the margin
// (0.05 m/s, which keeps V above its bound between the points) costs about 0.1 %.
TEST(CycleCollocation, ScenarioControlsGiveTheMultipleShootingCycle) {
  const ScenarioProblem problem = build_problem(load_scenario("S1"));
  const auto ocp = std::dynamic_pointer_cast<const ClosedCycleOcp>(problem.ocp);
  ASSERT_TRUE(ocp);
  const SingleShooting ss(ocp, problem.controls, problem.steps);
  const MultipleShooting ms(ocp, problem.controls, problem.steps);
  IpoptSolver ipopt;
  const MultipleShootingNlp ms_nlp(ms, 1);
  const SolverResult shot = ipopt.solve(ms_nlp, ms.from_single_shooting(ss, problem.guess));
  ASSERT_TRUE(is_usable(shot.status)) << shot.message;
  const Vector theta = shot.solution.segment(ms.theta_offset(), problem.controls.num_parameters());
  const AdaptiveIntegrationResult flown =
      integrate_adaptive(*ocp, problem.controls, theta, Vector(0),
                         shot.solution(ms.num_variables() - 1), shot.solution.head(6));
  ASSERT_TRUE(flown.ok);
  const double shot_gain = flown.x_final(kH) - shot.solution(kH);

  CycleCollocationOptions o;
  o.intervals = 60;
  o.refinement.max_refinements = 1;
  o.airspeed_margin_mps = 0.0;
  const CycleCollocationResult r =
      solve_cycle_collocation(ocp, problem.controls, ms.trajectory(shot.solution), theta, ipopt, o);
  ASSERT_TRUE(is_usable(r.refinement.result.status)) << r.refinement.result.message;
  ASSERT_TRUE(r.refinement.parameterized);
  EXPECT_EQ(&r.refinement.parameterized->base(), r.refinement.collocation.get());
  EXPECT_NEAR(r.cycle.altitude_gain_m, shot_gain, 5e-4 * shot_gain);
  EXPECT_NEAR(r.cycle.altitude_gain_m, r.collocated_gain_m, 1e-3);
  EXPECT_TRUE(r.reintegrated.ok);
  EXPECT_LE(r.cycle.max_closure_ratio, 1.0);

  const ParameterizedCollocation& c = *r.refinement.parameterized;
  const Vector solved = r.solution.segment(c.theta_offset(), problem.controls.num_parameters());
  Vector u(2);
  for (int i = 0; i < r.trajectory.t.size(); i += 7) {
    problem.controls.evaluate(solved, r.cycle.tf_s, r.trajectory.t(i) / r.cycle.tf_s, -1.0, u);
    EXPECT_NEAR(r.trajectory.u(i, 0), u(0), 1e-12) << "sample " << i;
    EXPECT_NEAR(r.trajectory.u(i, 1), u(1), 1e-12) << "sample " << i;
  }

  // With the margin and parameters fitted to the trajectory's controls (no theta0): feasible
  // under the common verdict, a little below.
  o.airspeed_margin_mps = CycleCollocationOptions{}.airspeed_margin_mps;
  const CycleCollocationResult fitted = solve_cycle_collocation(
      ocp, problem.controls, ms.trajectory(shot.solution), Vector(0), ipopt, o);
  ASSERT_TRUE(is_usable(fitted.refinement.result.status));
  EXPECT_TRUE(fitted.cycle.feasible) << fitted.cycle.violation;
  EXPECT_TRUE(fitted.cycle.bounds_held);
  EXPECT_LT(fitted.cycle.altitude_gain_m, r.cycle.altitude_gain_m);
  EXPECT_GT(fitted.cycle.altitude_gain_m, (1.0 - 3e-3) * shot_gain);
}

}  // namespace
}  // namespace updraft
