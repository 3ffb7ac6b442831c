// ParameterizedCollocation: its controls are the parameterization's at the points, its rows the
// base collocation's and the control bound rows, its Jacobian, gradient and Hessian match central
// differences for every method and channel kind, its error estimate integrates under the
// parameterization's own control, and bad set-ups are refused.

#include "updraft/core/parameterized_collocation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/derivative_check.hpp"
#include "core/test_models.hpp"

namespace updraft::testing {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::shared_ptr<const Ocp> coupled() {
  return std::make_shared<AutoDiffOcp<CoupledModel>>(CoupledModel{}, coupled_info(true));
}

// Channel u: a non-periodic cubic Hermite on 3 segments (finite value and rate bounds: hull
// rows); channel v: constant, or a periodic Hermite on one segment (its nodes coincide).
ControlParameterization parameterization(bool periodic_v) {
  const Bounds values{Eigen::Vector2d(-1.0, -2.0), Eigen::Vector2d(1.5, 2.0)};
  const Bounds rates{Eigen::Vector2d(-3.0, -kInf), Eigen::Vector2d(3.0, 4.0)};
  ControlChannelSpec u{ControlKind::kCubicHermite, 3, false};
  ControlChannelSpec v = periodic_v ? ControlChannelSpec{ControlKind::kCubicHermite, 1, true}
                                    : ControlChannelSpec{ControlKind::kConstant, 1, false};
  return ControlParameterization({u, v}, values, rates);
}

CollocationMesh uneven_mesh(CollocationMethod method) {
  CollocationMesh mesh;
  mesh.breaks = {0.0, 0.15, 0.4, 0.7, 1.0};
  if (method == CollocationMethod::kRadau) mesh.points = {1, 2, 4, 3};
  return mesh;
}

Vector test_point(const ParameterizedCollocation& c) {
  Vector z(c.num_variables());
  for (int i = 0; i < z.size(); ++i) z(i) = 0.4 * std::sin(0.9 * i + 0.3);
  z(c.tf_index()) = 1.4;
  return z;
}

struct Case {
  CollocationMethod method;
  bool periodic_v;
};
void PrintTo(const Case& c, std::ostream* os) {
  *os << to_string(c.method) << (c.periodic_v ? ", periodic v" : ", constant v");
}

class ParameterizedCollocationDerivatives : public ::testing::TestWithParam<Case> {
 protected:
  ParameterizedCollocation make() const {
    return ParameterizedCollocation(coupled(), parameterization(GetParam().periodic_v),
                                    GetParam().method, uneven_mesh(GetParam().method));
  }
};

TEST_P(ParameterizedCollocationDerivatives, ControlsAndRowsAreTheBasesAtTheMappedPoint) {
  const ParameterizedCollocation c = make();
  const Vector z = test_point(c);
  const Vector zb = c.to_base(z);
  const ControlParameterization& controls = c.controls();
  const Vector theta = z.segment(c.theta_offset(), controls.num_parameters());
  Vector u(2);
  for (int j = 0; j < c.num_points(); ++j) {
    controls.evaluate(theta, z(c.tf_index()), c.base().point_fraction(j), -1.0, u);
    EXPECT_NEAR(zb(c.base().control_index(j)), u(0), 1e-14) << "point " << j;
    EXPECT_NEAR(zb(c.base().control_index(j) + 1), u(1), 1e-14) << "point " << j;
    for (int i = 0; i < 3; ++i) EXPECT_EQ(zb(c.base().state_index(j) + i), z(c.state_index(j) + i));
  }
  auto ws = c.make_workspace();
  auto wb = c.base().make_workspace();
  Vector g(c.num_constraints()), gb(c.base().num_constraints());
  c.constraints(z, g, ws);
  c.base().constraints(zb, gb, wb);
  const int n = c.control_bound_row();
  EXPECT_EQ(n, c.base().control_row());
  EXPECT_EQ((g.head(n) - gb.head(n)).cwiseAbs().maxCoeff(), 0.0);
  Vector rows(c.control_bounds().size());
  c.control_bounds().values(theta, z(c.tf_index()), rows);
  EXPECT_EQ((g.tail(rows.size()) - rows).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(rows.size(), 0);
  EXPECT_EQ(c.objective(z, ws), c.base().objective(zb, wb));
}

TEST_P(ParameterizedCollocationDerivatives, JacobianAndGradientMatchCentralDifferences) {
  const ParameterizedCollocation c = make();
  expect_jacobian_and_gradient_match_differences(c, test_point(c));
}

TEST_P(ParameterizedCollocationDerivatives, LagrangianHessianMatchesCentralDifferences) {
  const ParameterizedCollocation c = make();
  Vector lambda(c.num_constraints());
  for (int i = 0; i < lambda.size(); ++i) lambda(i) = std::cos(0.7 * i + 0.2);
  expect_lagrangian_hessian_matches_differences(c, test_point(c), 0.8, lambda);
  Matrix seen = Matrix::Zero(c.num_variables(), c.num_variables());
  for (size_t i = 0; i < c.hessian_rows().size(); ++i) {
    EXPECT_EQ(seen(c.hessian_rows()[i], c.hessian_cols()[i]), 0.0) << "duplicate entry";
    seen(c.hessian_rows()[i], c.hessian_cols()[i]) = 1.0;
  }
}

INSTANTIATE_TEST_SUITE_P(MethodsAndChannels, ParameterizedCollocationDerivatives,
                         ::testing::Values(Case{CollocationMethod::kTrapezoidal, false},
                                           Case{CollocationMethod::kHermiteSimpson, false},
                                           Case{CollocationMethod::kHermiteSimpson, true},
                                           Case{CollocationMethod::kRadau, true}),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           std::string name = to_string(info.param.method);
                           for (char& ch : name)
                             if (ch == '-') ch = '_';
                           return name + (info.param.periodic_v ? "_periodic" : "_constant");
                         });

// States integrated exactly under the Hermite control: the estimate under the parameterization
// is at the integrator's level, while the trapezoidal method's own linear control polynomial
// through the same point values is not the control those states were flown with.
TEST(ParameterizedCollocation, ErrorEstimateIntegratesUnderTheParameterizedControl) {
  const std::shared_ptr<const Ocp> ocp = coupled();
  const ParameterizedCollocation c(ocp, parameterization(false), CollocationMethod::kTrapezoidal,
                                   CollocationMesh::uniform(6, CollocationMethod::kTrapezoidal));
  Vector z = test_point(c);
  const Vector theta = z.segment(c.theta_offset(), c.controls().num_parameters());
  const double tf = z(c.tf_index());
  const Vector p = z.segment(c.p_offset(), 1);
  const PieceControl control = [&](double t, int, VectorRef u) {
    c.controls().evaluate(theta, tf, std::clamp(t / tf, 0.0, 1.0), -1.0, u);
  };
  AdaptiveIntegrationOptions tight;
  tight.relative_tolerance = 1e-12;
  tight.absolute_tolerance = 1e-12;
  for (int j = 1; j < c.num_points(); ++j) {
    const AdaptiveIntegrationResult r = integrate_adaptive_pieces(
        *ocp, {c.base().point_fraction(j - 1) * tf, c.base().point_fraction(j) * tf}, control, p,
        z.segment(c.state_index(j - 1), 3), tight);
    ASSERT_TRUE(r.ok) << r.message;
    z.segment(c.state_index(j), 3) = r.x_final;
  }
  const ParameterizedCollocation::ErrorEstimate e = c.estimate_error(z, tight);
  ASSERT_TRUE(e.ok) << e.message;
  EXPECT_LT(e.max_error, 1e-9);
  const Collocation::ErrorEstimate polynomial = c.base().estimate_error(c.to_base(z), tight);
  EXPECT_GT(polynomial.max_error, 1e3 * std::max(e.max_error, 1e-12));
}

TEST(ParameterizedCollocation, RefusesWhatItCannotRepresent) {
  const Bounds values = Bounds::unbounded(2), rates = Bounds::unbounded(2);
  const CollocationMesh mesh = CollocationMesh::uniform(4, CollocationMethod::kHermiteSimpson);
  const ControlParameterization piecewise(
      {{ControlKind::kPiecewiseConstant, 4, false}, {ControlKind::kConstant, 1, false}}, values,
      rates);
  EXPECT_THROW(
      {
        try {
          ParameterizedCollocation(coupled(), piecewise, CollocationMethod::kHermiteSimpson, mesh);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("piecewise_constant"), std::string::npos);
          throw;
        }
      },
      std::invalid_argument);
  const ControlParameterization one({{ControlKind::kConstant, 1, false}}, Bounds::unbounded(1),
                                    Bounds::unbounded(1));
  EXPECT_THROW(ParameterizedCollocation(coupled(), one, CollocationMethod::kHermiteSimpson, mesh),
               std::invalid_argument);
  CollocationOptions scaled;
  scaled.scaling.mode = ScalingMode::kAutomatic;
  EXPECT_THROW(ParameterizedCollocation(coupled(), parameterization(false),
                                        CollocationMethod::kHermiteSimpson, mesh, scaled),
               std::invalid_argument);
}

// Samples of a parameterization's own control history give back its parameters: node values
// exactly (the samples include the nodes), node rates to O(dt) (u'' jumps at a Hermite node, and
// the ends take one-sided slopes), the constant as the mean; and what falls outside the parameter
// bounds is clipped.
TEST(ParameterizedCollocation, FittedParametersFollowTheSampledControl) {
  const ControlParameterization controls = parameterization(true);
  Vector theta(controls.num_parameters());
  for (int i = 0; i < theta.size(); ++i) theta(i) = 0.5 * std::sin(1.3 * i + 0.4);
  const double tf = 2.0;
  const int n = 601;
  Vector t(n);
  Matrix u(n, 2);
  Vector ui(2);
  for (int i = 0; i < n; ++i) {
    t(i) = tf * i / (n - 1);
    controls.evaluate(theta, tf, static_cast<double>(i) / (n - 1), -1.0, ui);
    u.row(i) = ui.transpose();
  }
  const Vector fit = fit_control_parameters(controls, t, u);
  ASSERT_EQ(fit.size(), theta.size());
  for (int j = 0; j < 4; ++j) {  // channel u: 3 segments, 4 nodes
    EXPECT_NEAR(fit(2 * j), theta(2 * j), 1e-12) << "value " << j;
    EXPECT_NEAR(fit(2 * j + 1), theta(2 * j + 1), 2e-2) << "rate " << j;
  }
  EXPECT_NEAR(fit(controls.offset(1)), u.col(1).head(n - 1).mean(), 1e-2);
  u.col(0).setConstant(10.0);  // above the value bound 1.5
  EXPECT_EQ(fit_control_parameters(controls, t, u)(0), 1.5);
  EXPECT_THROW(fit_control_parameters(controls, t.head(1), u.topRows(1)), std::invalid_argument);
}

}  // namespace
}  // namespace updraft::testing
