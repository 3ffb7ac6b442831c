// Collocation with mesh refinement on problems of the reference catalogue with known optima,
// through Ipopt and the sparse SQP (the real backends), and the refinement's bookkeeping.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "updraft/core/mesh_error.hpp"
#include "updraft/problems/reference/catalogue.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/solvers/collocation_nlp.hpp"
#include "updraft/solvers/nlp_adapters.hpp"

namespace updraft {
namespace {

// A guess from the reference problem's linear state guess and a constant control.
Vector linear_guess(const Collocation& c, const reference::ReferenceProblem& p, double u0,
                    double tf) {
  const Matrix& xs = p.node_state_guess;
  const int n = static_cast<int>(xs.rows());
  Vector t(n);
  for (int i = 0; i < n; ++i) t(i) = tf * i / (n - 1.0);
  const Matrix u = Matrix::Constant(n, c.ocp().dimensions().nu, u0);
  return c.guess_from_samples(t, xs, u, Vector::Zero(c.ocp().dimensions().np), tf);
}

struct Case {
  const char* solver;
  CollocationMethod method;
};

// "ipopt_hermite_simpson": a test name of a backend and a method.
std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  std::string s = std::string(info.param.solver) + "_" + to_string(info.param.method);
  for (char& ch : s)
    if (ch == '-') ch = '_';
  return s;
}

class BrachistochroneRefinement : public ::testing::TestWithParam<Case> {};

TEST_P(BrachistochroneRefinement, ReachesTheCycloidAndItsErrorTolerance) {
  const reference::ReferenceProblem p = reference::brachistochrone(10);
  const CollocationMethod method = GetParam().method;
  const Collocation mesh0(p.ocp, method, CollocationMesh::uniform(8, method, 3));
  const auto solver = backends::make_nlp_solver(GetParam().solver);
  MeshRefinementOptions options;
  options.tolerance = 1e-7;
  const MeshRefinementResult r =
      solve_with_mesh_refinement(mesh0, linear_guess(mesh0, p, 0.8, 1.0), *solver, options);
  std::printf("[collocation] brachistochrone %-6s %s, relerr %.2e\n", GetParam().solver,
              r.brief_report().c_str(),
              std::abs(r.result.objective - p.reference_objective) / p.reference_objective);
  for (const MeshIteration& it : r.history)
    std::printf(
        "[collocation]   %4d intervals %5d variables  %-16s J = %.10f  error %.2e  %3d it\n",
        it.intervals, it.variables, to_string(it.status), it.objective, it.max_error,
        it.iterations);
  ASSERT_TRUE(is_usable(r.result.status)) << r.brief_report() << " " << r.result.message;
  EXPECT_TRUE(r.mesh_converged) << r.brief_report();
  EXPECT_LE(r.max_error, options.tolerance);
  ASSERT_FALSE(r.history.empty());
  EXPECT_EQ(r.history.back().intervals, r.collocation->intervals());
  for (std::size_t i = 1; i < r.history.size(); ++i)
    EXPECT_GT(r.history[i].intervals, r.history[i - 1].intervals);
  // The continuous optimum, to the accuracy the error tolerance buys.
  EXPECT_NEAR(r.result.objective, p.reference_objective, 1e-5 * p.reference_objective)
      << r.brief_report();
  // Independent check: the refined trajectory re-integrated by the adaptive integrator lands on
  // the terminal conditions (x, y) = (2, 2).
  const Collocation& c = *r.collocation;
  const Vector& z = r.result.solution;
  std::vector<double> breaks;
  const double tf = z(c.tf_index());
  for (double s : c.mesh().breaks) breaks.push_back(s * tf);
  const PieceControl control = [&](double t, int, VectorRef u) {
    Vector x(3);
    c.evaluate(z, t / tf, x, u);
  };
  const AdaptiveIntegrationResult sim =
      integrate_adaptive_pieces(c.ocp(), breaks, control, Vector(), z.segment(0, 3));
  ASSERT_TRUE(sim.ok) << sim.message;
  EXPECT_NEAR(sim.x_final(0), 2.0, 1e-4);
  EXPECT_NEAR(sim.x_final(1), 2.0, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Backends, BrachistochroneRefinement,
                         ::testing::Values(Case{"ipopt", CollocationMethod::kTrapezoidal},
                                           Case{"ipopt", CollocationMethod::kHermiteSimpson},
                                           Case{"ipopt", CollocationMethod::kRadau},
                                           Case{"sqp", CollocationMethod::kHermiteSimpson},
                                           Case{"sqp", CollocationMethod::kRadau}),
                         case_name);

// A state path bound holds at every collocation point: Bryson-Denham's x <= 1/9 with its
// boundary arc, J* = 4.
TEST(CollocationSolve, BrysonDenhamKeepsTheStateBoundAtEveryPoint) {
  const reference::ReferenceProblem p = reference::bryson_denham(10);
  const CollocationMethod method = CollocationMethod::kHermiteSimpson;
  const Collocation c(p.ocp, method, CollocationMesh::uniform(40, method));
  const auto solver = backends::make_nlp_solver("ipopt");
  const SolverResult r = solver->solve(CollocationNlp(c), linear_guess(c, p, 0.0, 1.0));
  ASSERT_TRUE(is_usable(r.status)) << r.message;
  EXPECT_NEAR(r.objective, p.reference_objective, 2e-3 * p.reference_objective);
  for (int j = 0; j < c.num_points(); ++j)
    EXPECT_LE(r.solution(c.state_index(j)), 1.0 / 9.0 + 1e-8) << "point " << j;
}

// The catalogue under mesh refinement from each problem's documented guess (its multiple-shooting
// guess carried to the mesh as a trajectory), with Ipopt and with the sparse SQP.
class CatalogueRefinement : public ::testing::TestWithParam<Case> {};

TEST_P(CatalogueRefinement, ReachesThePublishedOptima) {
  const std::vector<reference::ReferenceProblem> problems = {
      reference::brachistochrone(20), reference::bryson_denham(20),
      reference::particle_steering(20), reference::goddard(20), reference::moon_lander(20),
      reference::min_time_double_integrator(20), reference::path_constrained_lq(20),
      reference::periodic_tracking(20)};
  const CollocationMethod method = GetParam().method;
  const auto solver = backends::make_nlp_solver(GetParam().solver, 500);
  for (const reference::ReferenceProblem& p : problems) {
    MultipleShooting ms(p.ocp, p.controls, p.steps);
    const Trajectory guess = ms.trajectory(reference::multiple_shooting_guess(ms, p));
    const Collocation mesh0(p.ocp, method, CollocationMesh::uniform(p.steps, method, 3));
    MeshRefinementOptions options;
    options.tolerance = 1e-6;
    const MeshRefinementResult r =
        solve_with_mesh_refinement(mesh0, mesh0.guess_from_trajectory(guess), *solver, options);
    const double relerr = p.relative_error(r.result.objective);
    std::printf("[collocation] %-16s %-6s %s, relerr %.2e (tolerance %.0e)\n", p.name.c_str(),
                GetParam().solver, r.brief_report().c_str(), relerr, p.relative_tolerance);
    EXPECT_TRUE(is_usable(r.result.status)) << p.name << ": " << r.brief_report();
    EXPECT_TRUE(r.mesh_converged) << p.name << ": " << r.brief_report();
    // 1e-6 of an analytic optimum; the digits a published table gives (COPS: 6).
    const bool analytic = p.reference_kind.rfind("continuous optimum", 0) == 0;
    EXPECT_LE(relerr, analytic ? 1e-6 : p.relative_tolerance) << p.name << ": " << r.brief_report();
  }
}

// The derived optima are more than a value: the periodic problem's parameter and orbit, and the
// path-constrained problem's arc, are those of the analysis in their headers.
TEST(CollocationSolve, TheDerivedOptimaHaveTheirParameterOrbitAndArc) {
  const auto solver = backends::make_nlp_solver("ipopt");
  const CollocationMethod method = CollocationMethod::kHermiteSimpson;
  {
    const reference::ReferenceProblem p = reference::periodic_tracking(20);
    MultipleShooting ms(p.ocp, p.controls, p.steps);
    const Collocation mesh0(p.ocp, method, CollocationMesh::uniform(20, method));
    const MeshRefinementResult r = solve_with_mesh_refinement(
        mesh0, mesh0.guess_from_trajectory(ms.trajectory(reference::multiple_shooting_guess(ms, p))),
        *solver);
    ASSERT_TRUE(r.mesh_converged) << r.brief_report();
    const Trajectory traj = r.collocation->trajectory(r.result.solution);
    const double w = 2.0 * std::numbers::pi;
    EXPECT_NEAR(traj.p(0), 0.5, 1e-6);
    for (int k = 0; k < traj.t.size(); ++k) {
      EXPECT_NEAR(traj.x(k, 0), std::sin(w * traj.t(k)) / (1.0 + w * w), 1e-5) << traj.t(k);
      EXPECT_NEAR(traj.u(k, 0), w * std::cos(w * traj.t(k)) / (1.0 + w * w) - 0.5, 1e-3)
          << traj.t(k);
    }
  }
  {
    const reference::ReferenceProblem p = reference::path_constrained_lq(20);
    MultipleShooting ms(p.ocp, p.controls, p.steps);
    const Collocation mesh0(p.ocp, method, CollocationMesh::uniform(20, method));
    const MeshRefinementResult r = solve_with_mesh_refinement(
        mesh0, mesh0.guess_from_trajectory(ms.trajectory(reference::multiple_shooting_guess(ms, p))),
        *solver);
    ASSERT_TRUE(r.mesh_converged) << r.brief_report();
    const Trajectory traj = r.collocation->trajectory(r.result.solution);
    const double a = 0.7, t1 = std::acosh(1.0 / a);
    for (int k = 0; k < traj.t.size(); ++k) {
      const double t = traj.t(k);
      const double expected = t < t1 ? a * std::cosh(t - t1)
                              : t > 2.0 - t1 ? a * std::cosh(t - 2.0 + t1)
                                             : a;
      EXPECT_NEAR(traj.x(k, 0), expected, 1e-4) << t;
      EXPECT_GE(traj.x(k, 0), a - 1e-7) << t;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, CatalogueRefinement,
                         ::testing::Values(Case{"ipopt", CollocationMethod::kHermiteSimpson},
                                           Case{"sqp", CollocationMethod::kHermiteSimpson},
                                           Case{"ipopt", CollocationMethod::kRadau},
                                           Case{"sqp", CollocationMethod::kRadau}),
                         case_name);

// On a smooth problem the error estimate falls at the method's order: halving the intervals
// divides the local error by about 2^(order + 1).
TEST(CollocationSolve, TheErrorEstimateFallsAtTheMethodsOrder) {
  const reference::ReferenceProblem p = reference::brachistochrone(10);
  const auto solver = backends::make_nlp_solver("ipopt");
  MeshRefinementOptions once;
  once.max_refinements = 0;
  for (CollocationMethod method : {CollocationMethod::kTrapezoidal,
                                   CollocationMethod::kHermiteSimpson, CollocationMethod::kRadau}) {
    std::vector<double> errors;
    for (int n : {8, 16, 32}) {
      const Collocation c(p.ocp, method, CollocationMesh::uniform(n, method, 3));
      const MeshRefinementResult r =
          solve_with_mesh_refinement(c, linear_guess(c, p, 0.8, 1.0), *solver, once);
      ASSERT_TRUE(is_usable(r.result.status)) << r.brief_report();
      errors.push_back(r.max_error);
    }
    const int order = collocation_order(method, 3);
    const double expected = std::pow(2.0, order + 1);
    for (std::size_t i = 1; i < errors.size(); ++i) {
      const double ratio = errors[i - 1] / errors[i];
      std::printf("[collocation] %-16s error ratio %.1f (2^(order+1) = %.0f)\n",
                  to_string(method).c_str(), ratio, expected);
      EXPECT_GT(ratio, 0.5 * expected) << to_string(method);
      EXPECT_LT(ratio, 2.0 * expected) << to_string(method);
    }
  }
}

// The same estimate on a multiple-shooting solution tells how fine its RK4 grid is: it falls as
// h^5 per step when the grid is halved (on Goddard's rocket, whose drag and mass flow make RK4
// inexact; the brachistochrone's dynamics under a constant control are polynomials RK4
// integrates exactly).
TEST(CollocationSolve, TheShootingErrorEstimateFallsAtRk4sOrder) {
  const auto solver = backends::make_nlp_solver("ipopt");
  std::vector<double> errors;
  for (int steps : {40, 80}) {
    const reference::ReferenceProblem p = reference::goddard(steps);
    MultipleShooting ms(p.ocp, p.controls, p.steps);
    const SolverResult r =
        solver->solve(MultipleShootingNlp(ms), reference::multiple_shooting_guess(ms, p));
    ASSERT_TRUE(is_usable(r.status)) << r.message;
    const MeshErrorEstimate est = estimate_shooting_error(ms, r.solution);
    ASSERT_TRUE(est.ok) << est.message;
    EXPECT_EQ(est.interval_error.size(), steps);
    errors.push_back(est.max_error);
  }
  const double ratio = errors[0] / errors[1];
  std::printf("[collocation] RK4 shooting error %.2e -> %.2e, ratio %.1f (2^5 = 32)\n", errors[0],
              errors[1], ratio);
  EXPECT_GT(ratio, 16.0);
  EXPECT_LT(ratio, 64.0);
}

TEST(CollocationSolve, RefinementOptionsAreValidated) {
  MeshRefinementOptions o;
  o.tolerance = 0.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = MeshRefinementOptions{};
  o.max_split = 1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

// A limit on the mesh size ends the refinement with the mesh not converged, and says why.
TEST(CollocationSolve, AMeshLimitStopsTheRefinementAndSaysSo) {
  const reference::ReferenceProblem p = reference::brachistochrone(10);
  const CollocationMethod method = CollocationMethod::kTrapezoidal;
  const Collocation mesh0(p.ocp, method, CollocationMesh::uniform(4, method));
  const auto solver = backends::make_nlp_solver("ipopt");
  MeshRefinementOptions options;
  options.tolerance = 1e-10;
  options.max_intervals = 30;
  const MeshRefinementResult r =
      solve_with_mesh_refinement(mesh0, linear_guess(mesh0, p, 0.8, 1.0), *solver, options);
  ASSERT_TRUE(is_usable(r.result.status));
  EXPECT_FALSE(r.mesh_converged);
  EXPECT_GT(r.max_error, options.tolerance);
  EXPECT_NE(r.message.find("max_intervals"), std::string::npos) << r.message;
  EXPECT_NE(r.brief_report().find("NOT converged"), std::string::npos);
}

}  // namespace
}  // namespace updraft
