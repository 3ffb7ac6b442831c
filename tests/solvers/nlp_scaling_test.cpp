// The scaled view of an NLP (solvers/nlp_scaling.hpp): exact derivatives against central
// differences, and scaled and unscaled collocation solves reaching the same optimum and the same
// multipliers with Ipopt and the sparse SQP (the real backends).

#include "updraft/solvers/nlp_scaling.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "core/derivative_check.hpp"
#include "updraft/core/multiple_shooting.hpp"
#include "updraft/problems/reference/catalogue.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/solvers/collocation_nlp.hpp"

namespace updraft {
namespace {

using testing::central_jacobian;
using testing::dense;
using testing::expect_matrix_near;

// A catalogue problem by Hermite-Simpson, from its documented guess carried to the mesh. Default:
// the moon lander (h(0) = 1000 m, v(0) = -50 m/s fixed, free tf).
struct Lander {
  reference::ReferenceProblem p;
  Collocation c;
  Vector z0;
  explicit Lander(int intervals, ScalingMode mode = ScalingMode::kAutomatic,
                  reference::ReferenceProblem problem = reference::moon_lander(40))
      : p(std::move(problem)),
        c(p.ocp, CollocationMethod::kHermiteSimpson,
          CollocationMesh::uniform(intervals, CollocationMethod::kHermiteSimpson), options(mode)) {
    MultipleShooting ms(p.ocp, p.controls, p.steps);
    z0 = c.guess_from_trajectory(ms.trajectory(reference::multiple_shooting_guess(ms, p)));
    const Bounds& b = c.variable_bounds();
    z0 = z0.cwiseMax(b.lower).cwiseMin(b.upper);
  }
  static CollocationOptions options(ScalingMode mode) {
    CollocationOptions o;
    o.scaling.mode = mode;
    return o;
  }
};

TEST(ScaledNlp, DerivativesAreExactAgainstCentralDifferences) {
  const Lander lander(4, ScalingMode::kAutomatic);
  const CollocationNlp nlp(lander.c);
  NlpScaling scaling = lander.c.scaling();
  scaling.objective = 0.25;  // an objective scale too
  ASSERT_EQ(scaling.variables(lander.c.state_index(0)), 1.0 / 1024.0);
  const ScaledNlp scaled(nlp, scaling);
  const int n = scaled.num_variables(), m = scaled.num_constraints();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Vector z = lander.z0;
  for (int i = 0; i < n; ++i) z(i) += 0.01 * unit(rng) * (1.0 + std::abs(z(i)));
  const Vector y = scaled.scale_point(z);
  Vector lambda(m);
  for (int i = 0; i < m; ++i) lambda(i) = unit(rng);
  const double sigma = 0.7;

  // Values: the problem's, scaled.
  Vector g(m), gs(m);
  nlp.constraints(z, g);
  scaled.constraints(y, gs);
  expect_matrix_near(gs, g.cwiseProduct(scaling.constraints), 1e-15, 0.0, "constraints");
  EXPECT_NEAR(scaled.objective(y), 0.25 * nlp.objective(z), 1e-15 * std::abs(nlp.objective(z)));
  const Bounds& vb = scaled.variable_bounds();
  EXPECT_EQ(vb.lower(lander.c.state_index(0)), 1000.0 / 1024.0);
  EXPECT_EQ(vb.upper(lander.c.state_index(0)), 1000.0 / 1024.0);

  // Gradient and Jacobian against central differences in y.
  Vector grad(n);
  scaled.objective_gradient(y, grad);
  const Matrix fd_grad = central_jacobian(
      [&](const Vector& v) { return Vector::Constant(1, scaled.objective(v)); }, y);
  expect_matrix_near(grad.transpose(), fd_grad, 1e-6, 1e-8, "gradient");
  Vector jac(scaled.jacobian_rows().size());
  scaled.jacobian_values(y, jac);
  const Matrix fd_jac = central_jacobian(
      [&](const Vector& v) {
        Vector out(m);
        scaled.constraints(v, out);
        return out;
      },
      y);
  expect_matrix_near(dense(m, n, scaled.jacobian_rows(), scaled.jacobian_cols(), jac, false),
                     fd_jac, 1e-6, 1e-8, "jacobian");

  // Hessian of sigma f + lambda' g against central differences of its gradient.
  ASSERT_TRUE(scaled.has_hessian());
  Vector hess(scaled.hessian_rows().size());
  scaled.hessian_values(y, sigma, lambda, hess);
  const Matrix fd_hess = central_jacobian(
      [&](const Vector& v) {
        Vector gr(n), jv(scaled.jacobian_rows().size());
        scaled.objective_gradient(v, gr);
        scaled.jacobian_values(v, jv);
        const Matrix J = dense(m, n, scaled.jacobian_rows(), scaled.jacobian_cols(), jv, false);
        return Vector(sigma * gr + J.transpose() * lambda);
      },
      y);
  expect_matrix_near(dense(n, n, scaled.hessian_rows(), scaled.hessian_cols(), hess, true), fd_hess,
                     1e-5, 1e-7, "hessian");

  // The combined call gives the same values.
  Vector jac2(jac.size()), hess2(hess.size());
  scaled.jacobian_and_hessian_values(y, sigma, lambda, jac2, hess2);
  EXPECT_EQ(jac2, jac);
  EXPECT_EQ(hess2, hess);

  // Multipliers: the view's Lagrangian's stationarity maps to the problem's.
  const Vector lz = scaled.unscale_multipliers(lambda);
  for (int i = 0; i < m; ++i) EXPECT_DOUBLE_EQ(lz(i), lambda(i) * scaling.constraints(i) / 0.25);
}

TEST(ScaledNlp, RefusesBadScales) {
  const Lander lander(2, ScalingMode::kAutomatic);
  const CollocationNlp nlp(lander.c);
  NlpScaling s = lander.c.scaling();
  s.variables(3) = 0.0;
  EXPECT_THROW(ScaledNlp(nlp, s), std::invalid_argument);
  s = lander.c.scaling();
  s.constraints.resize(2);
  EXPECT_THROW(ScaledNlp(nlp, s), std::invalid_argument);
}

struct SolveCase {
  const char* problem;
  const char* solver;
};

class ScaledSolve : public ::testing::TestWithParam<SolveCase> {};

// Scaled (automatic: h or x by 1/1024, tf by 1/128 or 1/256, ...) and unscaled solves of one mesh
// land on the same point and multipliers. The moon lander's h(tf) = 0 is both a boundary row and
// the active bound h >= 0 (its multiplier is not unique: only v(tf)'s is compared), and the sparse
// SQP stalls on its scaled NLP (docs/collocation.md), so the SQP case is the double integrator
// (x(0) = 1000 m, no state bounds).
TEST_P(ScaledSolve, ReachesTheSameOptimumAndMultipliersAsTheUnscaledSolve) {
  const bool lander = std::string(GetParam().problem) == "moon-lander";
  auto problem = [&] {
    return lander ? reference::moon_lander(40) : reference::min_time_double_integrator(40);
  };
  const Lander scaled(30, ScalingMode::kAutomatic, problem());
  const Lander plain(30, ScalingMode::kNone, problem());
  ASSERT_FALSE(scaled.c.scaling().identity());
  ASSERT_TRUE(plain.c.scaling().identity());
  const auto solver = backends::make_nlp_solver(GetParam().solver);
  MeshRefinementOptions one_mesh;
  one_mesh.max_refinements = 0;
  const MeshRefinementResult a = solve_with_mesh_refinement(scaled.c, scaled.z0, *solver, one_mesh);
  const MeshRefinementResult b = solve_with_mesh_refinement(plain.c, plain.z0, *solver, one_mesh);
  std::printf("[scaling] %s %-5s scaled:   %3d iterations, J = %.12f\n", GetParam().problem,
              GetParam().solver, a.result.iterations, a.result.objective);
  std::printf("[scaling] %s %-5s unscaled: %3d iterations, J = %.12f\n", GetParam().problem,
              GetParam().solver, b.result.iterations, b.result.objective);
  ASSERT_TRUE(is_usable(a.result.status)) << a.result.message;
  ASSERT_TRUE(is_usable(b.result.status)) << b.result.message;
  // The solution in the OCP's units: the fixed initial states exactly, the optimum to 1e-6.
  const Vector& za = a.result.solution;
  const Vector& zb = b.result.solution;
  EXPECT_EQ(za(scaled.c.state_index(0)), 1000.0);
  EXPECT_EQ(za(scaled.c.state_index(0) + 1), lander ? -50.0 : 0.0);
  EXPECT_NEAR(a.result.objective, b.result.objective, 1e-6 * std::abs(b.result.objective));
  EXPECT_NEAR(za(scaled.c.tf_index()), zb(plain.c.tf_index()), 1e-5 * zb(plain.c.tf_index()));
  for (int j = 0; j < scaled.c.num_points(); ++j)
    for (int i = 0; i < 2; ++i)
      EXPECT_NEAR(za(scaled.c.state_index(j) + i), zb(plain.c.state_index(j) + i),
                  1e-5 * (1.0 + std::abs(zb(plain.c.state_index(j) + i))))
          << "point " << j << " state " << i;
  // The multipliers in the OCP's units: costates, v(tf)'s boundary multiplier, H.
  ASSERT_TRUE(a.multipliers.available);
  ASSERT_TRUE(b.multipliers.available);
  const double pscale = b.multipliers.costate.cwiseAbs().maxCoeff();
  ASSERT_GT(pscale, 0.0);
  expect_matrix_near(a.multipliers.costate, b.multipliers.costate, 1e-4, 1e-5 * pscale, "costates");
  EXPECT_NEAR(a.multipliers.boundary(1), b.multipliers.boundary(1),
              1e-4 * std::abs(b.multipliers.boundary(1)) + 1e-5 * pscale);
  if (!lander)
    EXPECT_NEAR(a.multipliers.boundary(0), b.multipliers.boundary(0),
                1e-4 * std::abs(b.multipliers.boundary(0)) + 1e-5 * pscale);
  expect_matrix_near(a.multipliers.hamiltonian, b.multipliers.hamiltonian, 1e-4, 1e-6,
                     "hamiltonian");
}

std::string solve_case_name(const ::testing::TestParamInfo<SolveCase>& info) {
  std::string s = std::string(info.param.problem) + "_" + info.param.solver;
  for (char& ch : s)
    if (ch == '-') ch = '_';
  return s;
}

INSTANTIATE_TEST_SUITE_P(Catalogue, ScaledSolve,
                         ::testing::Values(SolveCase{"moon-lander", "ipopt"},
                                           SolveCase{"min-time-double-integrator", "ipopt"},
                                           SolveCase{"min-time-double-integrator", "sqp"}),
                         solve_case_name);

}  // namespace
}  // namespace updraft
