// integrate_adaptive: Dormand-Prince 5(4) under the continuous control history, against closed
// forms.

#include "updraft/core/adaptive_integration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "updraft/core/autodiff_ocp.hpp"

namespace updraft {
namespace {

// xdot = [u, -x1 + u]: x0 integrates the control, x1 is a first-order lag of it.
struct LagModel {
  static constexpr int kNx = 2, kNu = 1, kNp = 0, kNb = 0, kNc = 0;
  template <class T>
  void dynamics(const T&, const Vec<T, 2>& x, const Vec<T, 1>& u, const Vec<T, 0>&,
                Vec<T, 2>& xdot) const {
    xdot(0) = u(0);
    xdot(1) = -x(1) + u(0);
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, LagModel>&) const {
    return T(0.0);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, LagModel>&, Vec<T, 0>&) const {}
  template <class T>
  void path_constraints(const T&, const Vec<T, 2>&, const Vec<T, 1>&, const Vec<T, 0>&,
                        Vec<T, 0>&) const {}
};

// An OCP description without bounds: the given states, one control u, tf in [0.1, 10].
OcpInfo unbounded_info(const std::string& name, const std::vector<std::string>& states) {
  const int nx = static_cast<int>(states.size());
  OcpInfo info;
  info.name = name;
  info.state_names = states;
  info.control_names = {"u"};
  info.state_bounds = Bounds::unbounded(nx);
  info.initial_state_bounds = Bounds::unbounded(nx);
  info.control_bounds = Bounds::unbounded(1);
  info.control_rate_bounds = Bounds::unbounded(1);
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = Bounds::unbounded(0);
  info.path_bounds = Bounds::unbounded(0);
  info.tf_lower = 0.1;
  info.tf_upper = 10.0;
  return info;
}

std::shared_ptr<const Ocp> make_lag() {
  return std::make_shared<AutoDiffOcp<LagModel>>(LagModel{}, unbounded_info("lag", {"a", "b"}));
}

TEST(AdaptiveIntegration, PiecewiseConstantControlMatchesTheClosedForm) {
  auto ocp = make_lag();
  const ControlParameterization c({{ControlKind::kPiecewiseConstant, 2, false}},
                                  Bounds::unbounded(1), Bounds::unbounded(1));
  Vector theta(2);
  theta << 1.0, -2.0;  // u = 1 on [0, 1), -2 on [1, 2]
  const Vector x0 = Vector::Zero(2);
  const AdaptiveIntegrationResult r = integrate_adaptive(*ocp, c, theta, Vector(0), 2.0, x0);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.x_final(0), -1.0, 1e-12);
  // b(1) = 1 - e^-1; then b(2) = -2 + (b(1) + 2) e^-1.
  const double b1 = 1.0 - std::exp(-1.0);
  EXPECT_NEAR(r.x_final(1), -2.0 + (b1 + 2.0) * std::exp(-1.0), 1e-9);
  EXPECT_GT(r.accepted_steps, 2);
}

TEST(AdaptiveIntegration, HermiteControlIntegralIsExact) {
  auto ocp = make_lag();
  const ControlParameterization c({{ControlKind::kCubicHermite, 3, false}}, Bounds::unbounded(1),
                                  Bounds::unbounded(1));
  Vector theta(8);
  theta << 0.2, 1.0, -0.5, 0.3, 0.8, -1.2, 0.1, 0.4;
  const double tf = 2.4;
  // The integral of the cubic by Simpson's rule on each segment (exact for cubics).
  double integral = 0.0;
  Vector u(1);
  for (int j = 0; j < 3; ++j) {
    double s = 0.0;
    const double w[3] = {1, 4, 1};
    for (int i = 0; i < 3; ++i) {
      c.evaluate(theta, tf, (j + 0.5 * i) / 3.0, -1.0, u);
      s += w[i] * u(0);
    }
    integral += s / 6.0 * (tf / 3.0);
  }
  const AdaptiveIntegrationResult r =
      integrate_adaptive(*ocp, c, theta, Vector(0), tf, Vector::Zero(2));
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.x_final(0), integral, 1e-11);
}

// xdot = -1 / (2 x): x = sqrt(1 - t) from x(0) = 1, whose slope is infinite at t = 1 (and
// beyond, -1 / (2 x) pushes x back to 0 from either side).
struct SquareRootModel {
  static constexpr int kNx = 1, kNu = 1, kNp = 0, kNb = 0, kNc = 0;
  template <class T>
  void dynamics(const T&, const Vec<T, 1>& x, const Vec<T, 1>&, const Vec<T, 0>&,
                Vec<T, 1>& xdot) const {
    xdot(0) = -0.5 / x(0);
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, SquareRootModel>&) const {
    return T(0.0);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, SquareRootModel>&, Vec<T, 0>&) const {}
  template <class T>
  void path_constraints(const T&, const Vec<T, 1>&, const Vec<T, 1>&, const Vec<T, 0>&,
                        Vec<T, 0>&) const {}
};

TEST(AdaptiveIntegration, StopsAtASingularityInsteadOfSpendingTheStepBudgetThere) {
  const AutoDiffOcp<SquareRootModel> ocp(SquareRootModel{}, unbounded_info("sqrt", {"x"}));
  const ControlParameterization c({{ControlKind::kConstant, 1, false}}, Bounds::unbounded(1),
                                  Bounds::unbounded(1));
  const AdaptiveIntegrationResult before =
      integrate_adaptive(ocp, c, Vector::Zero(1), Vector(0), 0.99, Vector::Ones(1));
  ASSERT_TRUE(before.ok) << before.message;
  EXPECT_NEAR(before.x_final(0), 0.1, 1e-7);  // sqrt(1 - 0.99)
  const AdaptiveIntegrationResult r =
      integrate_adaptive(ocp, c, Vector::Zero(1), Vector(0), 2.0, Vector::Ones(1));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("step size underflow at t = 1"), std::string::npos) << r.message;
  EXPECT_LT(r.accepted_steps + r.rejected_steps, 100000);
}

TEST(AdaptiveIntegration, RefusesBadOptions) {
  auto ocp = make_lag();
  const ControlParameterization c({{ControlKind::kConstant, 1, false}}, Bounds::unbounded(1),
                                  Bounds::unbounded(1));
  AdaptiveIntegrationOptions o;
  o.relative_tolerance = 0.0;
  EXPECT_THROW(integrate_adaptive(*ocp, c, Vector::Zero(1), Vector(0), 1.0, Vector::Zero(2), o),
               std::invalid_argument);
  EXPECT_THROW(integrate_adaptive(*ocp, c, Vector::Zero(1), Vector(0), -1.0, Vector::Zero(2)),
               std::invalid_argument);
}

}  // namespace
}  // namespace updraft
