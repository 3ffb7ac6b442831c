// Closed cycles by collocation with mesh refinement (cycle_collocation.hpp): S1 from its guess
// with the real Ipopt, judged by the common verdict on the exact model.

#include "updraft/cycles/cycle_collocation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/solvers/ipopt_solver.hpp"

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

}  // namespace
}  // namespace updraft
