// Exact derivatives of the OCP adapter, the RK4 step and the single-shooting adjoint against
// central differences (relative 1e-6).

#include <gtest/gtest.h>

#include "core/derivative_check.hpp"
#include "core/test_models.hpp"
#include "updraft/core/rk4.hpp"
#include "updraft/core/single_shooting.hpp"

namespace updraft::testing {
namespace {

constexpr double kRel = 1e-6;
constexpr double kAbs = 1e-8;

Vector sample_stage_point() {
  Vector z(7);
  z << 0.7, 0.3, -0.8, 1.1, 0.45, -0.6, 0.9;  // t, x(3), u(2), p
  return z;
}

TEST(AutoDiffOcp, DynamicsJacobianMatchesCentralDifferences) {
  auto ocp = make_coupled();
  const Vector z = sample_stage_point();
  Vector f(3);
  Matrix jac(3, 7);
  ocp->dynamics_jacobian(z(0), z.segment(1, 3), z.segment(4, 2), z.segment(6, 1), f, jac);
  auto fun = [&](const Vector& zz) {
    Vector out(3);
    ocp->dynamics(zz(0), zz.segment(1, 3), zz.segment(4, 2), zz.segment(6, 1), out);
    return out;
  };
  EXPECT_NEAR((f - fun(z)).norm(), 0.0, 1e-14);
  expect_matrix_near(jac, central_jacobian(fun, z), kRel, kAbs, "df/dz");
}

TEST(AutoDiffOcp, DynamicsHessianMatchesDifferencedJacobian) {
  auto ocp = make_coupled();
  const Vector z = sample_stage_point();
  const Vector mu = (Vector(3) << 0.4, -1.3, 0.8).finished();
  Matrix hess(7, 7);
  ocp->dynamics_hessian(z(0), z.segment(1, 3), z.segment(4, 2), z.segment(6, 1), mu, hess);
  auto grad = [&](const Vector& zz) {
    Vector f(3);
    Matrix jac(3, 7);
    ocp->dynamics_jacobian(zz(0), zz.segment(1, 3), zz.segment(4, 2), zz.segment(6, 1), f, jac);
    return Vector(jac.transpose() * mu);
  };
  expect_matrix_near(hess, central_jacobian(grad, z), kRel, kAbs, "d2(mu'f)/dz2");
  EXPECT_LT((hess - hess.transpose()).norm(), 1e-12);
}

TEST(AutoDiffOcp, CostAndConstraintDerivatives) {
  auto ocp = make_coupled();
  const Vector z = sample_stage_point();
  Vector g(7);
  ocp->running_cost_gradient(z, g);
  auto l = [&](const Vector& zz) { return Vector::Constant(1, ocp->running_cost(zz)); };
  expect_matrix_near(g.transpose(), central_jacobian(l, z), kRel, kAbs, "dL/dz");
  Matrix hl(7, 7);
  ocp->running_cost_hessian(z, hl);
  auto lg = [&](const Vector& zz) {
    Vector gg(7);
    ocp->running_cost_gradient(zz, gg);
    return gg;
  };
  expect_matrix_near(hl, central_jacobian(lg, z), kRel, kAbs, "d2L/dz2");

  Vector c(1);
  Matrix jc(1, 7);
  ocp->path_constraints_jacobian(z, c, jc);
  auto cf = [&](const Vector& zz) {
    Vector out(1);
    ocp->path_constraints(zz, out);
    return out;
  };
  expect_matrix_near(jc, central_jacobian(cf, z), kRel, kAbs, "dc/dz");

  Vector zb(2 * 3 + 2 * 2 + 1 + 1);
  zb << 0.2, 0.4, -0.3, 0.5, 0.9, 1.2, 0.1, -0.7, 0.3, 0.6, 0.8, 1.9;
  Vector gb(zb.size());
  ocp->boundary_cost_gradient(zb, gb);
  auto phi = [&](const Vector& zz) { return Vector::Constant(1, ocp->boundary_cost(zz)); };
  expect_matrix_near(gb.transpose(), central_jacobian(phi, zb), kRel, kAbs, "dPhi/dzb");
  Vector b(2);
  Matrix jb(2, zb.size());
  ocp->boundary_constraints_jacobian(zb, b, jb);
  auto bf = [&](const Vector& zz) {
    Vector out(2);
    ocp->boundary_constraints(zz, out);
    return out;
  };
  expect_matrix_near(jb, central_jacobian(bf, zb), kRel, kAbs, "db/dzb");
  const Vector mu = (Vector(2) << 0.7, -1.1).finished();
  Matrix hb(zb.size(), zb.size());
  ocp->boundary_constraints_hessian(zb, mu, hb);
  auto bg = [&](const Vector& zz) {
    Vector out(2);
    Matrix j(2, zz.size());
    ocp->boundary_constraints_jacobian(zz, out, j);
    return Vector(j.transpose() * mu);
  };
  expect_matrix_near(hb, central_jacobian(bg, zb), kRel, kAbs, "d2(mu'b)/dzb2");
}

// Step variables w = [x, ua, ub, uc, p, tf].
Vector sample_step_variables() {
  Vector w(3 + 6 + 1 + 1);
  w << 0.3, -0.8, 1.1, 0.45, -0.6, 0.5, -0.5, 0.55, -0.4, 0.9, 1.7;
  return w;
}

TEST(Rk4, StepJacobianMatchesCentralDifferences) {
  auto ocp = make_coupled();
  const int steps = 10, k = 3;
  Rk4Integrator rk4(ocp.get(), steps);
  const StepLayout& l = rk4.layout();
  Rk4Scratch scratch;
  auto step = [&](const Vector& w) {
    Vector out(4);
    double q = 0.0;
    rk4.step(k, w(l.tf), w.segment(l.x, 3), w.segment(l.ua, 2), w.segment(l.ub, 2),
             w.segment(l.uc, 2), w.segment(l.p, 1), out.head(3), &q, scratch);
    out(3) = q;
    return out;
  };
  const Vector w = sample_step_variables();
  Rk4StepJacobian sj;
  rk4.step_jacobian(k, w(l.tf), w.segment(l.x, 3), w.segment(l.ua, 2), w.segment(l.ub, 2),
                    w.segment(l.uc, 2), w.segment(l.p, 1), sj, scratch);
  const Vector plain = step(w);
  EXPECT_NEAR((sj.x_next - plain.head(3)).norm(), 0.0, 1e-14);
  EXPECT_NEAR(sj.quadrature, plain(3), 1e-14);
  expect_matrix_near(sj.jacobian, central_jacobian(step, w), kRel, kAbs, "dF/dw");
}

TEST(Rk4, StepHessianMatchesDifferencedJacobian) {
  auto ocp = make_coupled();
  const int steps = 10, k = 6;
  Rk4Integrator rk4(ocp.get(), steps);
  const StepLayout& l = rk4.layout();
  Rk4Scratch scratch;
  const Vector lambda = (Vector(3) << 0.9, -0.4, 1.3).finished();
  const double lambda_q = 0.7;
  auto weighted_gradient = [&](const Vector& w) {
    Rk4StepJacobian sj;
    rk4.step_jacobian(k, w(l.tf), w.segment(l.x, 3), w.segment(l.ua, 2), w.segment(l.ub, 2),
                      w.segment(l.uc, 2), w.segment(l.p, 1), sj, scratch);
    return Vector(sj.jacobian.topRows(3).transpose() * lambda +
                  lambda_q * sj.jacobian.row(3).transpose());
  };
  const Vector w = sample_step_variables();
  Matrix hess(l.size, l.size);
  rk4.step_hessian(k, w(l.tf), w.segment(l.x, 3), w.segment(l.ua, 2), w.segment(l.ub, 2),
                   w.segment(l.uc, 2), w.segment(l.p, 1), lambda, lambda_q, hess, scratch);
  expect_matrix_near(hess, central_jacobian(weighted_gradient, w), kRel, kAbs,
                     "d2(lambda'F + lambda_q q)/dw2");
  EXPECT_LT((hess - hess.transpose()).norm(), 1e-10);

  // The step Jacobian handed back by the same forward pass is step_jacobian()'s.
  Rk4StepJacobian from_hessian, alone;
  Matrix hess2(l.size, l.size);
  rk4.step_hessian(k, w(l.tf), w.segment(l.x, 3), w.segment(l.ua, 2), w.segment(l.ub, 2),
                   w.segment(l.uc, 2), w.segment(l.p, 1), lambda, lambda_q, hess2, scratch,
                   &from_hessian);
  rk4.step_jacobian(k, w(l.tf), w.segment(l.x, 3), w.segment(l.ua, 2), w.segment(l.ub, 2),
                    w.segment(l.uc, 2), w.segment(l.p, 1), alone, scratch);
  EXPECT_LT((hess2 - hess).norm(), 1e-14);
  EXPECT_LT((from_hessian.jacobian - alone.jacobian).norm(), 1e-14);
  EXPECT_LT((from_hessian.x_next - alone.x_next).norm(), 1e-14);
  EXPECT_EQ(from_hessian.quadrature, alone.quadrature);
}

// Single shooting with each control parameterization: the adjoint gradient of the objective and of
// weighted boundary functions equals the differenced one.
struct ShootingCase {
  const char* name;
  ControlChannelSpec u;
  ControlChannelSpec v;
  bool free_tf;
};

class SingleShootingGradient : public ::testing::TestWithParam<ShootingCase> {};

TEST_P(SingleShootingGradient, AdjointMatchesCentralDifferences) {
  const ShootingCase& c = GetParam();
  auto ocp = make_coupled(c.free_tf);
  ControlParameterization controls({c.u, c.v}, ocp->info().control_bounds,
                                   ocp->info().control_rate_bounds);
  const int steps = 23;  // not a multiple of the segment counts: steps straddle segment ends
  SingleShooting ss(ocp, controls, steps);
  auto ws = ss.make_workspace();
  Vector v(ss.num_variables());
  for (int i = 0; i < v.size(); ++i) v(i) = 0.3 * std::sin(1.7 * i + 0.4);
  if (c.free_tf) v(ss.layout().tf_index()) = 1.3;

  Vector grad(v.size());
  const double j = ss.objective_gradient(v, grad, ws);
  EXPECT_NEAR(j, ss.objective(v, ws), 1e-12 * std::max(1.0, std::abs(j)));
  auto obj = [&](const Vector& vv) {
    auto w2 = ss.make_workspace();
    return Vector::Constant(1, ss.objective(vv, w2));
  };
  expect_matrix_near(grad.transpose(), central_jacobian(obj, v), kRel, kAbs, "dJ/dv");

  Vector b(2);
  Matrix jb(2, v.size());
  ss.boundary_jacobian(v, b, jb, ws);
  auto bf = [&](const Vector& vv) {
    auto w2 = ss.make_workspace();
    ss.objective(vv, w2);
    return Vector(w2.b);
  };
  expect_matrix_near(jb, central_jacobian(bf, v), kRel, kAbs, "db/dv");

  const Vector mu = (Vector(2) << 0.6, -1.4).finished();
  Vector wg(v.size());
  const double wv = ss.weighted_gradient(v, 0.5, mu, wg, ws);
  EXPECT_NEAR(wv, 0.5 * j + mu.dot(b), 1e-10);
  expect_matrix_near(wg, 0.5 * grad + jb.transpose() * mu, 1e-10, 1e-12, "weighted gradient");
}

INSTANTIATE_TEST_SUITE_P(
    Parameterizations, SingleShootingGradient,
    ::testing::Values(
        ShootingCase{"hermite_periodic",
                     {ControlKind::kCubicHermite, 5, true},
                     {ControlKind::kCubicHermite, 3, true},
                     true},
        ShootingCase{"hermite_open_constant",
                     {ControlKind::kCubicHermite, 4, false},
                     {ControlKind::kConstant, 1, false},
                     true},
        ShootingCase{"piecewise_constant",
                     {ControlKind::kPiecewiseConstant, 23, false},
                     {ControlKind::kPiecewiseConstant, 7, false},
                     true},
        ShootingCase{"fixed_tf",
                     {ControlKind::kCubicHermite, 5, true},
                     {ControlKind::kPiecewiseConstant, 4, false},
                     false}),
    [](const ::testing::TestParamInfo<ShootingCase>& info) { return info.param.name; });

}  // namespace
}  // namespace updraft::testing
