// RK4 accuracy, control parameterizations, the stagewise view and the penalty form.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/derivative_check.hpp"
#include "core/test_models.hpp"
#include "updraft/core/penalty.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/core/stagewise.hpp"

namespace updraft::testing {
namespace {

// xdot = A(t) x with a known solution: a rotating oscillator with time-dependent forcing,
//   x1' = x2, x2' = -x1 + cos t  -> with x(0) = (0, 0): x1 = t sin(t) / 2, x2 = (sin t + t cos t)/2.
struct ResonantModel {
  static constexpr int kNx = 2, kNu = 1, kNp = 0, kNb = 0, kNc = 0;
  template <class T>
  void dynamics(const T& t, const Vec<T, 2>& x, const Vec<T, 1>& u, const Vec<T, 0>&,
                Vec<T, 2>& xdot) const {
    using std::cos;
    xdot(0) = x(1);
    xdot(1) = -x(0) + cos(t) + u(0);
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, ResonantModel>& z) const {
    return z.xf(0);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, ResonantModel>&, Vec<T, 0>&) const {}
  template <class T>
  void path_constraints(const T&, const Vec<T, 2>&, const Vec<T, 1>&, const Vec<T, 0>&,
                        Vec<T, 0>&) const {}
};

std::shared_ptr<const Ocp> make_resonant(double tf) {
  OcpInfo info;
  info.state_bounds = Bounds::unbounded(2);
  info.initial_state_bounds = Bounds::fixed(Vector::Zero(2));
  info.control_bounds = Bounds::unbounded(1);
  info.control_rate_bounds = Bounds::unbounded(1);
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = Bounds::unbounded(0);
  info.path_bounds = Bounds::unbounded(0);
  info.tf_lower = info.tf_upper = tf;
  return std::make_shared<AutoDiffOcp<ResonantModel>>(ResonantModel{}, info);
}

TEST(Rk4, GlobalErrorFallsSixteenfoldWhenTheStepHalves) {
  const double tf = 6.0;
  auto ocp = make_resonant(tf);
  ControlParameterization controls({{ControlKind::kConstant, 1, false}}, Bounds::unbounded(1),
                                   Bounds::unbounded(1));
  const Eigen::Vector2d exact(tf * std::sin(tf) / 2, (std::sin(tf) + tf * std::cos(tf)) / 2);
  double previous = 0.0;
  for (int steps : {25, 50, 100, 200}) {
    SingleShooting ss(ocp, controls, steps);
    const Trajectory tr = ss.simulate(Vector::Zero(1));
    const double err = (tr.x.row(steps).transpose() - exact).norm();
    if (previous > 0.0) {
      const double ratio = previous / err;
      EXPECT_NEAR(ratio, 16.0, 1.0) << "steps " << steps;
    }
    previous = err;
  }
}

TEST(ControlParameterization, HermiteIsC1PeriodicAndReproducesNodes) {
  const Bounds b{Vector::Constant(1, -2.0), Vector::Constant(1, 2.0)};
  const Bounds r{Vector::Constant(1, -0.5), Vector::Constant(1, 0.5)};
  ControlParameterization cp({{ControlKind::kCubicHermite, 5, true}}, b, r);
  ASSERT_EQ(cp.num_parameters(), 10);
  EXPECT_EQ(cp.parameter_bounds().lower(0), -2.0);
  EXPECT_EQ(cp.parameter_bounds().upper(1), 0.5);
  Vector theta(10);
  for (int i = 0; i < 10; ++i) theta(i) = std::sin(1.1 * i + 0.2);
  const double tf = 7.0;
  Vector u(1), ud(1), up(1), um(1);
  for (int j = 0; j < 5; ++j) {
    const double tau = j / 5.0;
    cp.evaluate(theta, tf, tau, -1.0, u);
    EXPECT_NEAR(u(0), theta(2 * j), 1e-14) << "node value " << j;
    cp.evaluate_rate(theta, tf, tau, ud);
    EXPECT_NEAR(ud(0), theta(2 * j + 1), 1e-12) << "node rate " << j;
    // C1 across the node: one-sided differences agree with the node rate.
    const double e = 1e-7;
    if (j > 0) {
      cp.evaluate(theta, tf, tau + e, -1.0, up);
      cp.evaluate(theta, tf, tau - e, -1.0, um);
      EXPECT_NEAR((up(0) - um(0)) / (2 * e * tf), theta(2 * j + 1), 1e-6);
    }
  }
  Vector u1(1);
  cp.evaluate(theta, tf, 1.0, -1.0, u1);
  cp.evaluate(theta, tf, 0.0, -1.0, u);
  EXPECT_NEAR(u1(0), u(0), 1e-14) << "periodic end value";
  Vector r0(1), r1(1);
  cp.evaluate_rate(theta, tf, 0.0, r0);
  cp.evaluate_rate(theta, tf, 1.0, r1);
  EXPECT_NEAR(r0(0), r1(0), 1e-12) << "periodic end rate";
}

TEST(ControlParameterization, HermiteReproducesACubicExactly) {
  // u(t) = 1 + 2 t - t^2 / 3 + t^3 / 20 on [0, 4] with one open segment.
  ControlParameterization cp({{ControlKind::kCubicHermite, 1, false}}, Bounds::unbounded(1),
                             Bounds::unbounded(1));
  auto f = [](double t) { return 1 + 2 * t - t * t / 3 + t * t * t / 20; };
  auto df = [](double t) { return 2 - 2 * t / 3 + 3 * t * t / 20; };
  const double tf = 4.0;
  Vector theta(4);
  theta << f(0), df(0), f(tf), df(tf);
  Vector u(1);
  for (double tau : {0.1, 0.37, 0.5, 0.81}) {
    cp.evaluate(theta, tf, tau, -1.0, u);
    EXPECT_NEAR(u(0), f(tau * tf), 1e-12);
  }
}

TEST(ControlParameterization, PiecewiseConstantUsesTheStepMidpoint) {
  ControlParameterization cp({{ControlKind::kPiecewiseConstant, 4, false}}, Bounds::unbounded(1),
                             Bounds::unbounded(1));
  Vector theta(4);
  theta << 1, 2, 3, 4;
  Vector u(1);
  cp.evaluate(theta, 1.0, 0.5, 0.45, u);  // end of a step whose midpoint lies in interval 1
  EXPECT_EQ(u(0), 2.0);
  cp.evaluate(theta, 1.0, 1.0, -1.0, u);
  EXPECT_EQ(u(0), 4.0);
  EXPECT_THROW(parse_control_kind("spline"), std::invalid_argument);
}

// set_sine samples u = mean + A sin(2 pi k tau + phase) as each channel kind represents it. The
// periodic Hermite interpolant of 15 nodes per period of a sine is within the cubic Hermite error
// bound h^4 max|d4u| / 384 = (1/15)^4 (2 pi)^4 A / 384 = 8.0e-5 A (k = 1) of the sine itself.
TEST(ControlParameterization, SetSineSamplesTheSineForEveryChannelKind) {
  ControlParameterization cp({{ControlKind::kCubicHermite, 15, true},
                              {ControlKind::kPiecewiseConstant, 4, false},
                              {ControlKind::kConstant, 1, false}},
                             Bounds::unbounded(3), Bounds::unbounded(3));
  const double tf = 12.0, mean = 0.3, amplitude = 0.5, phase = 0.7;
  const double w = 2.0 * std::numbers::pi;
  Vector theta = Vector::Constant(cp.num_parameters(), -9.0);
  cp.set_sine(0, mean, amplitude, 1, phase, tf, theta);
  cp.set_sine(1, mean, amplitude, 2, phase, tf, theta);
  EXPECT_EQ(theta(cp.offset(2)), -9.0) << "other channels untouched";
  cp.set_sine(2, mean, amplitude, 1, phase, tf, theta);
  EXPECT_EQ(theta(cp.offset(2)), mean);
  const auto u_of = [&](double tau) { return mean + amplitude * std::sin(w * tau + phase); };
  Vector u(3), udot(3);
  for (int j = 0; j < 15; ++j) {
    const double tau = j / 15.0;
    cp.evaluate(theta, tf, tau, -1.0, u);
    cp.evaluate_rate(theta, tf, tau, udot);
    EXPECT_NEAR(u(0), u_of(tau), 1e-14) << "node " << j;
    EXPECT_NEAR(udot(0), amplitude * w / tf * std::cos(w * tau + phase), 1e-13) << "node " << j;
  }
  double worst = 0.0;
  for (int i = 0; i <= 1000; ++i) {
    const double tau = i / 1000.0;
    cp.evaluate(theta, tf, tau, -1.0, u);
    worst = std::max(worst, std::abs(u(0) - u_of(tau)));
  }
  EXPECT_LT(worst, 8.0e-5 * amplitude);
  EXPECT_GT(worst, 1e-7) << "a cubic does not reproduce a sine exactly";
  for (int j = 0; j < 4; ++j) {
    const double tau_mid = (j + 0.5) / 4.0;
    EXPECT_NEAR(theta(cp.offset(1) + j), mean + amplitude * std::sin(2.0 * w * tau_mid + phase),
                1e-15);
  }
}

TEST(StagewiseDynamics, JacobiansAndHessiansMatchDifferences) {
  auto ocp = make_coupled();
  StagewiseDynamics sd(ocp, 12, 1.8, Vector::Constant(1, 0.7));
  auto ws = sd.make_workspace();
  const int k = 5;
  Vector xu(5);
  xu << 0.3, -0.5, 0.8, 0.4, -0.2;
  auto f = [&](const Vector& v) {
    auto w2 = sd.make_workspace();
    Vector out(4);
    double c = 0.0;
    sd.step(k, v.head(3), v.tail(2), out.head(3), &c, w2);
    out(3) = c;
    return out;
  };
  StageDerivatives d;
  sd.linearize(k, xu.head(3), xu.tail(2), d, ws);
  Matrix jac(4, 5);
  jac << d.a, d.b, d.cost_x.transpose(), d.cost_u.transpose();
  expect_matrix_near(jac, central_jacobian(f, xu), 1e-6, 1e-8, "stage Jacobian");

  const Vector lambda = (Vector(3) << 0.5, -1.2, 0.9).finished();
  const double sigma = 1.3;
  StageHessian h;
  sd.hessian(k, xu.head(3), xu.tail(2), lambda, sigma, h, ws);
  Matrix full(5, 5);
  full << h.xx, h.ux.transpose(), h.ux, h.uu;
  auto g = [&](const Vector& v) {
    auto w2 = sd.make_workspace();
    StageDerivatives dd;
    sd.linearize(k, v.head(3), v.tail(2), dd, w2);
    Vector out(5);
    out << dd.a.transpose() * lambda + sigma * dd.cost_x, dd.b.transpose() * lambda + sigma * dd.cost_u;
    return out;
  };
  expect_matrix_near(full, central_jacobian(g, xu), 1e-6, 1e-8, "stage Hessian");
}

TEST(PenaltyOcp, PenalizedObjectiveGradientMatchesDifferences) {
  auto base = make_coupled();
  PenaltyWeights w;
  w.boundary = (Vector(2) << 10.0, 3.0).finished();
  w.state = (Vector(3) << 0.0, 2.0, 0.0).finished();
  w.path = Vector::Constant(1, 5.0);
  auto info = base->info();
  auto pen = std::make_shared<PenaltyOcp>(base, w);
  EXPECT_EQ(pen->dimensions().nb, 0);
  EXPECT_EQ(pen->dimensions().nc, 0);
  ControlParameterization controls(
      {{ControlKind::kCubicHermite, 3, true}, {ControlKind::kConstant, 1, false}},
      info.control_bounds, info.control_rate_bounds);
  SingleShooting ss(pen, controls, 17);
  auto ws = ss.make_workspace();
  Vector v(ss.num_variables());
  for (int i = 0; i < v.size(); ++i) v(i) = 0.9 * std::sin(2.1 * i + 0.5);
  v(ss.layout().tf_index()) = 1.5;
  Vector grad(v.size());
  const double j = ss.objective_gradient(v, grad, ws);
  auto obj = [&](const Vector& vv) {
    auto w2 = ss.make_workspace();
    return Vector::Constant(1, ss.objective(vv, w2));
  };
  expect_matrix_near(grad.transpose(), central_jacobian(obj, v), 1e-6, 1e-8, "penalized dJ/dv");
  // The penalty is active: the penalized objective exceeds the plain one.
  SingleShooting plain(base, controls, 17);
  auto pws = plain.make_workspace();
  EXPECT_GT(j, plain.objective(v, pws) + 1e-6);

  PenaltyWeights bad = w;
  bad.state(1) = -1.0;
  try {
    PenaltyOcp p(base, bad);
    FAIL() << "negative weight accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("PenaltyWeights.state[1]"), std::string::npos);
  }
}

// kKeepConstraints: the boundary rows stay constraints (same values, Jacobian, bounds), the cost
// carries only the integrated state/path penalties, whatever the boundary weights.
TEST(PenaltyOcp, KeepConstraintsLeavesTheBoundaryRowsToTheSolver) {
  auto base = make_coupled();
  PenaltyWeights w;
  w.boundary = (Vector(2) << 10.0, 3.0).finished();
  w.state = (Vector(3) << 0.0, 2.0, 0.0).finished();
  w.path = Vector::Constant(1, 5.0);
  PenaltyWeights no_boundary = w;
  no_boundary.boundary.setZero();
  const PenaltyOcp kept(base, w, PenaltyBoundary::kKeepConstraints);
  const PenaltyOcp penalized_without(base, no_boundary);
  EXPECT_EQ(kept.dimensions().nb, base->dimensions().nb);
  EXPECT_EQ(kept.dimensions().nc, 0);
  EXPECT_EQ(kept.info().boundary_bounds.lower, base->info().boundary_bounds.lower);
  EXPECT_EQ(kept.info().boundary_names, base->info().boundary_names);
  const int nzb = base->dimensions().nzb();
  Vector zb(nzb);
  for (int i = 0; i < nzb; ++i) zb(i) = 0.7 * std::cos(1.7 * i + 0.2);
  Vector b_kept(2), b_base(2);
  Matrix j_kept(2, nzb), j_base(2, nzb);
  kept.boundary_constraints_jacobian(zb, b_kept, j_kept);
  base->boundary_constraints_jacobian(zb, b_base, j_base);
  EXPECT_EQ(b_kept, b_base);
  EXPECT_EQ(j_kept, j_base);
  EXPECT_DOUBLE_EQ(kept.boundary_cost(zb), penalized_without.boundary_cost(zb));
  EXPECT_DOUBLE_EQ(kept.boundary_cost(zb), base->boundary_cost(zb));
}

TEST(OcpInfo, ValidationNamesTheField) {
  auto info = coupled_info();
  info.control_bounds.lower(1) = 3.0;
  info.control_bounds.upper(1) = 2.0;
  try {
    AutoDiffOcp<CoupledModel> ocp(CoupledModel{}, info);
    FAIL() << "inconsistent bounds accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("control_bounds[1 v]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace updraft::testing
