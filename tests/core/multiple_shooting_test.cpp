// The multiple-shooting transcription: constraint values against single shooting, the sparse
// Jacobian and the Hessian of the Lagrangian against central differences.

#include "updraft/core/multiple_shooting.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "core/derivative_check.hpp"
#include "core/test_models.hpp"
#include "updraft/core/single_shooting.hpp"

namespace updraft::testing {
namespace {

struct Fixture {
  std::shared_ptr<const AutoDiffOcp<CoupledModel>> ocp = make_coupled();
  ControlParameterization controls{
      {{ControlKind::kCubicHermite, 4, true}, {ControlKind::kPiecewiseConstant, 3, false}},
      ocp->info().control_bounds,
      ocp->info().control_rate_bounds};
  int steps = 7;
  MultipleShooting ms{ocp, controls, steps};

  Vector point() const {
    Vector z(ms.num_variables());
    for (int i = 0; i < z.size(); ++i) z(i) = 0.4 * std::sin(0.9 * i + 0.3);
    z(ms.tf_index()) = 1.4;
    return z;
  }

  // A point of the single-shooting transcription ss on the same grid (tf = 1.2).
  static Vector single_shooting_point(const SingleShooting& ss) {
    Vector v(ss.num_variables());
    for (int i = 0; i < v.size(); ++i) v(i) = 0.3 * std::cos(1.3 * i);
    v(ss.layout().tf_index()) = 1.2;
    return v;
  }
};

TEST(MultipleShooting, DefectsVanishOnASimulatedTrajectory) {
  Fixture f;
  SingleShooting ss(f.ocp, f.controls, f.steps);
  const Vector v = Fixture::single_shooting_point(ss);
  const Vector z = f.ms.from_single_shooting(ss, v);
  auto ws = f.ms.make_workspace();
  Vector g(f.ms.num_constraints());
  f.ms.constraints(z, g, ws);
  EXPECT_LT(g.head(f.steps * 3).cwiseAbs().maxCoeff(), 1e-13);
  auto ss_ws = ss.make_workspace();
  const double j_single = ss.objective(v, ss_ws);
  EXPECT_NEAR(f.ms.objective(z, ws), j_single, 1e-12);
  EXPECT_LT((g.segment(f.ms.boundary_row(), 2) - ss_ws.b).norm(), 1e-12);
}

TEST(MultipleShooting, ToSingleShootingInvertsFromSingleShooting) {
  Fixture f;
  SingleShooting ss(f.ocp, f.controls, f.steps);
  const Vector v = Fixture::single_shooting_point(ss);
  const Vector back = f.ms.to_single_shooting(ss, f.ms.from_single_shooting(ss, v));
  ASSERT_EQ(back.size(), v.size());
  EXPECT_LT((back - v).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_THROW(f.ms.to_single_shooting(ss, Vector::Zero(3)), std::invalid_argument);
}

TEST(MultipleShooting, JacobianMatchesCentralDifferences) {
  Fixture f;
  const Vector z = f.point();
  auto ws = f.ms.make_workspace();
  Vector values(f.ms.jacobian_rows().size());
  f.ms.jacobian_values(z, values, ws);
  const Matrix jac = dense(f.ms.num_constraints(), f.ms.num_variables(), f.ms.jacobian_rows(),
                           f.ms.jacobian_cols(), values, false);
  auto g = [&](const Vector& zz) {
    auto w2 = f.ms.make_workspace();
    Vector out(f.ms.num_constraints());
    f.ms.constraints(zz, out, w2);
    return out;
  };
  const Matrix fd = central_jacobian(g, z);
  expect_matrix_near(jac, fd, 1e-6, 1e-8, "dg/dz");
  // The structure covers every non-zero.
  Matrix pattern = Matrix::Zero(jac.rows(), jac.cols());
  for (size_t i = 0; i < f.ms.jacobian_rows().size(); ++i)
    pattern(f.ms.jacobian_rows()[i], f.ms.jacobian_cols()[i]) = 1.0;
  EXPECT_EQ(((pattern.array() == 0.0) && (fd.array().abs() > 1e-9)).count(), 0);

  Vector grad(z.size());
  f.ms.objective_gradient(z, grad, ws);
  auto j = [&](const Vector& zz) {
    auto w2 = f.ms.make_workspace();
    return Vector::Constant(1, f.ms.objective(zz, w2));
  };
  expect_matrix_near(grad.transpose(), central_jacobian(j, z), 1e-6, 1e-8, "dJ/dz");
}

TEST(MultipleShooting, LagrangianHessianMatchesCentralDifferences) {
  Fixture f;
  const Vector z = f.point();
  const double sigma = 0.8;
  Vector lambda(f.ms.num_constraints());
  for (int i = 0; i < lambda.size(); ++i) lambda(i) = std::cos(0.7 * i + 0.2);
  auto ws = f.ms.make_workspace();
  Vector values(f.ms.hessian_rows().size());
  f.ms.hessian_values(z, sigma, lambda, values, ws);
  const Matrix hess = dense(f.ms.num_variables(), f.ms.num_variables(), f.ms.hessian_rows(),
                            f.ms.hessian_cols(), values, true);
  // Gradient of the Lagrangian from the exact first derivatives, then differenced.
  auto lagrangian_gradient = [&](const Vector& zz) {
    auto w2 = f.ms.make_workspace();
    Vector g(zz.size());
    f.ms.objective_gradient(zz, g, w2);
    Vector jv(f.ms.jacobian_rows().size());
    f.ms.jacobian_values(zz, jv, w2);
    Vector out = sigma * g;
    for (size_t i = 0; i < jv.size(); ++i)
      out(f.ms.jacobian_cols()[i]) += lambda(f.ms.jacobian_rows()[i]) * jv(i);
    return out;
  };
  expect_matrix_near(hess, central_jacobian(lagrangian_gradient, z), 1e-6, 1e-7,
                     "Hessian of the Lagrangian");
  for (size_t i = 0; i < f.ms.hessian_rows().size(); ++i)
    ASSERT_GE(f.ms.hessian_rows()[i], f.ms.hessian_cols()[i]) << "lower triangle only";
}

// The values in parts (any split of the steps, each part with its own workspace, in any order)
// are exactly the whole's: what MultipleShootingNlp relies on to spread them over threads.
TEST(MultipleShooting, DerivativeValuesInPartsEqualTheWhole) {
  Fixture f;
  const Vector z = f.point();
  Vector lambda(f.ms.num_constraints());
  for (int i = 0; i < lambda.size(); ++i) lambda(i) = std::cos(0.7 * i + 0.2);
  auto ws = f.ms.make_workspace();
  const int nj = static_cast<int>(f.ms.jacobian_rows().size());
  const int nh = static_cast<int>(f.ms.hessian_rows().size());
  Vector jac(nj), hess(nh);
  f.ms.jacobian_values(z, jac, ws);
  f.ms.hessian_values(z, 0.8, lambda, hess, ws);

  const double nan = std::numeric_limits<double>::quiet_NaN();
  Vector jac_parts = Vector::Constant(nj, nan), hess_parts = Vector::Constant(nh, nan);
  const int splits[][2] = {{3, 7}, {3, 3}, {0, 3}};  // out of order, one empty
  for (const auto& range : splits) {
    auto part_ws = f.ms.make_workspace();
    f.ms.step_jacobian_values(z, range[0], range[1], jac_parts, part_ws);
    f.ms.step_hessian_values(z, 0.8, lambda, range[0], range[1], hess_parts, part_ws);
  }
  auto rest_ws = f.ms.make_workspace();
  f.ms.rest_jacobian_values(z, jac_parts, rest_ws);
  f.ms.rest_hessian_values(z, 0.8, lambda, hess_parts, rest_ws);
  EXPECT_TRUE((jac_parts.array() == jac.array()).all()) << "every Jacobian entry, bit for bit";
  EXPECT_TRUE((hess_parts.array() == hess.array()).all()) << "every Hessian entry, bit for bit";

  // Both from one RK4 pass per step, whole and in parts: the same values again.
  Vector jac_both = Vector::Constant(nj, nan), hess_both = Vector::Constant(nh, nan);
  f.ms.jacobian_and_hessian_values(z, 0.8, lambda, jac_both, hess_both, ws);
  EXPECT_TRUE((jac_both.array() == jac.array()).all());
  EXPECT_TRUE((hess_both.array() == hess.array()).all());
  jac_both.setConstant(nan);
  hess_both.setConstant(nan);
  for (const auto& range : splits) {
    auto part_ws = f.ms.make_workspace();
    f.ms.step_jacobian_and_hessian_values(z, 0.8, lambda, range[0], range[1], jac_both, hess_both,
                                          part_ws);
  }
  f.ms.rest_jacobian_values(z, jac_both, rest_ws);
  f.ms.rest_hessian_values(z, 0.8, lambda, hess_both, rest_ws);
  EXPECT_TRUE((jac_both.array() == jac.array()).all());
  EXPECT_TRUE((hess_both.array() == hess.array()).all());

  EXPECT_THROW(f.ms.step_jacobian_values(z, 2, 8, jac_parts, ws), std::invalid_argument);
  EXPECT_THROW(f.ms.step_hessian_values(z, 0.8, lambda, 4, 3, hess_parts, ws),
               std::invalid_argument);
}

}  // namespace
}  // namespace updraft::testing
