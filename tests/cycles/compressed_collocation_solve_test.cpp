// The compressed Hermite-Simpson form (updraft/core/compressed_hermite_simpson.hpp) solved by the
// real Ipopt on S1 with its own controls: the same NLP as the separated form after elimination, so
// each form's optimum is the other's (started there, each stays), and the compressed optimum
// expanded meets the separated form's rows and bounds. From the same guess the two forms' iterates
// differ and may reach different local optima of S1 (at 20 intervals -15.37 m and -17.18 m).

#include <gtest/gtest.h>

#include <cmath>

#include "core/derivative_check.hpp"
#include "updraft/core/compressed_hermite_simpson.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/solvers/collocation_nlp.hpp"
#include "updraft/solvers/ipopt_solver.hpp"

namespace updraft {
namespace {

// S1's guess (the scenario's controls, simulated) on the separated form's mesh.
Vector scenario_guess_on(const ParameterizedCollocation& c, const ScenarioProblem& problem) {
  const SingleShooting ss(problem.ocp, problem.controls, problem.steps);
  return c.guess(ss.simulate(problem.guess),
                 problem.guess.segment(ss.layout().theta_offset(), ss.layout().num_theta()));
}

TEST(CompressedCollocationSolve, S1OptimumIsTheSeparatedForms) {
  const ScenarioProblem problem = build_problem(load_scenario("S1"));
  constexpr int kIntervals = 20;
  const ParameterizedCollocation separated(
      problem.ocp, problem.controls, CollocationMethod::kHermiteSimpson,
      CollocationMesh::uniform(kIntervals, CollocationMethod::kHermiteSimpson));
  const CompressedParameterizedCollocation compressed(separated);
  const Vector z0 = scenario_guess_on(separated, problem);

  IpoptSolver ipopt;
  const ParameterizedCollocationNlp separated_nlp(separated);
  const SolverResult rs = ipopt.solve(separated_nlp, z0);
  const BasicCollocationNlp<CompressedParameterizedCollocation> compressed_nlp(compressed);
  const SolverResult rc = ipopt.solve(compressed_nlp, compressed.compress(z0));
  ASSERT_EQ(rs.status, SolverStatus::kConverged) << rs.message;
  ASSERT_EQ(rc.status, SolverStatus::kConverged) << rc.message;
  // A MUMPS abort can end with a status and no solve: the values are what is checked.
  EXPECT_LT(rc.objective, -10.0);  // an altitude gain of over 10 m
  // Each optimum is the other form's: started there, each form stays.
  const SolverResult rc_at_rs = ipopt.solve(compressed_nlp, compressed.compress(rs.solution));
  const SolverResult rs_at_rc = ipopt.solve(separated_nlp, compressed.expand(rc.solution));
  ASSERT_EQ(rc_at_rs.status, SolverStatus::kConverged) << rc_at_rs.message;
  ASSERT_EQ(rs_at_rc.status, SolverStatus::kConverged) << rs_at_rc.message;
  EXPECT_NEAR(rc_at_rs.objective, rs.objective, 1e-8 * std::abs(rs.objective));
  EXPECT_NEAR(rs_at_rc.objective, rc.objective, 1e-8 * std::abs(rc.objective));
  // The compressed optimum expanded is a feasible point of the separated form.
  const Vector zs = compressed.expand(rc.solution);
  auto ws = separated.make_workspace();
  Vector g(separated.num_constraints());
  separated.constraints(zs, g, ws);
  const Bounds& gb = separated.constraint_bounds();
  for (int r = 0; r < g.size(); ++r) {
    EXPECT_GE(g(r), gb.lower(r) - 1e-7) << "row " << r;
    EXPECT_LE(g(r), gb.upper(r) + 1e-7) << "row " << r;
  }
  const Bounds& vb = separated.variable_bounds();
  for (int j = 0; j < zs.size(); ++j) {
    EXPECT_GE(zs(j), vb.lower(j) - 1e-7) << separated.variable_names()[j];
    EXPECT_LE(zs(j), vb.upper(j) + 1e-7) << separated.variable_names()[j];
  }
  EXPECT_NEAR(separated.objective(zs, ws), rc.objective, 1e-12 * std::abs(rc.objective));
}

// Mesh refinement in the compressed form: each mesh's solution is the separated z (its
// interpolation rows hold), the multipliers are recovered, the history counts the compressed
// unknowns; another method is refused.
TEST(CompressedCollocationSolve, MeshRefinementSolvesEachMeshCompressed) {
  const ScenarioProblem problem = build_problem(load_scenario("S1"));
  const ParameterizedCollocation first(
      problem.ocp, problem.controls, CollocationMethod::kHermiteSimpson,
      CollocationMesh::uniform(20, CollocationMethod::kHermiteSimpson));
  const Vector z0 = scenario_guess_on(first, problem);
  MeshRefinementOptions options;
  options.compressed = true;
  options.max_refinements = 1;
  options.tolerance = 1e-5;
  IpoptSolver ipopt;
  const MeshRefinementResult r = solve_with_mesh_refinement(first, z0, ipopt, options);
  ASSERT_TRUE(is_usable(r.result.status)) << r.result.message;
  ASSERT_EQ(r.history.size(), 2u) << r.message;
  const ParameterizedCollocation& last = *r.parameterized;
  EXPECT_GT(last.intervals(), 20);
  const int nx = last.ocp().dimensions().nx;
  EXPECT_EQ(r.history[0].variables, first.num_variables() - 20 * nx);
  EXPECT_EQ(r.history[1].variables, last.num_variables() - last.intervals() * nx);
  ASSERT_EQ(r.result.solution.size(), last.num_variables());
  auto ws = last.make_workspace();
  Vector g(last.num_constraints());
  last.constraints(r.result.solution, g, ws);
  const Bounds& gb = last.constraint_bounds();
  for (int row = 0; row < g.size(); ++row) {
    EXPECT_GE(g(row), gb.lower(row) - 1e-7) << "row " << row;
    EXPECT_LE(g(row), gb.upper(row) + 1e-7) << "row " << row;
  }
  EXPECT_NEAR(last.objective(r.result.solution, ws), r.result.objective,
              1e-10 * std::abs(r.result.objective));
  EXPECT_LT(r.result.objective, -10.0);
  EXPECT_EQ(r.multipliers.costate.rows(), last.num_points());
  EXPECT_TRUE(r.multipliers.costate.allFinite());

  const Collocation radau(problem.ocp, CollocationMethod::kRadau,
                          CollocationMesh::uniform(4, CollocationMethod::kRadau));
  EXPECT_THROW(
      solve_with_mesh_refinement(radau, Vector::Zero(radau.num_variables()), ipopt, options),
      std::invalid_argument);
}

}  // namespace
}  // namespace updraft

namespace updraft::testing {
namespace {

// S1's own model and controls (the glider, its path rows and state bounds) on a small mesh: the
// compressed form's derivatives against central differences at the scenario's guess.
TEST(CompressedCollocationSolve, S1DerivativesMatchCentralDifferences) {
  const ScenarioProblem problem = build_problem(load_scenario("S1"));
  const ParameterizedCollocation separated(
      problem.ocp, problem.controls, CollocationMethod::kHermiteSimpson,
      CollocationMesh::uniform(6, CollocationMethod::kHermiteSimpson));
  const CompressedParameterizedCollocation compressed(separated);
  Vector z0 = compressed.compress(scenario_guess_on(separated, problem));
  // Off the guess's exact values (its start at the origin, zeros), where the model is smooth.
  for (int i = 0; i < z0.size(); ++i) z0(i) += 0.01 * std::sin(1.3 * i + 0.4);
  expect_jacobian_and_gradient_match_differences(compressed, z0);
  Vector lambda(compressed.num_constraints());
  for (int i = 0; i < lambda.size(); ++i) lambda(i) = std::cos(0.7 * i + 0.2);
  expect_lagrangian_hessian_matches_differences(compressed, z0, 0.8, lambda);
}

}  // namespace
}  // namespace updraft::testing
