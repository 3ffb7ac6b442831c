// Direct collocation: the methods' schemes, the sparse Jacobian and the Hessian of the Lagrangian
// against central differences for every method, the continuous control-bound rows, and the mesh
// transfer and error estimate.

#include "updraft/core/collocation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/derivative_check.hpp"
#include "core/test_models.hpp"

namespace updraft::testing {
namespace {

// The coupled model with finite control and rate bounds, so that every row kind is present.
std::shared_ptr<const Ocp> bounded_coupled() {
  OcpInfo info = coupled_info(true);
  info.control_bounds = Bounds{Eigen::Vector2d(-1.0, -2.0), Eigen::Vector2d(1.5, 2.0)};
  info.control_rate_bounds = Bounds{Eigen::Vector2d(-3.0, -std::numeric_limits<double>::infinity()),
                                    Eigen::Vector2d(3.0, 4.0)};
  return std::make_shared<AutoDiffOcp<CoupledModel>>(CoupledModel{}, info);
}

CollocationMesh uneven_mesh(CollocationMethod method) {
  CollocationMesh mesh;
  mesh.breaks = {0.0, 0.15, 0.4, 0.7, 1.0};
  if (method == CollocationMethod::kRadau) mesh.points = {1, 2, 4, 3};
  return mesh;
}

Vector test_point(const Collocation& c) {
  Vector z(c.num_variables());
  for (int i = 0; i < z.size(); ++i) z(i) = 0.4 * std::sin(0.9 * i + 0.3);
  z(c.tf_index()) = 1.4;
  return z;
}

class CollocationDerivatives : public ::testing::TestWithParam<CollocationMethod> {};

TEST_P(CollocationDerivatives, JacobianAndGradientMatchCentralDifferences) {
  const Collocation c(bounded_coupled(), GetParam(), uneven_mesh(GetParam()));
  expect_jacobian_and_gradient_match_differences(c, test_point(c));
}

TEST_P(CollocationDerivatives, LagrangianHessianMatchesCentralDifferences) {
  const Collocation c(bounded_coupled(), GetParam(), uneven_mesh(GetParam()));
  Vector lambda(c.num_constraints());
  for (int i = 0; i < lambda.size(); ++i) lambda(i) = std::cos(0.7 * i + 0.2);
  expect_lagrangian_hessian_matches_differences(c, test_point(c), 0.8, lambda);
}

// The periodic-control rows are u(tf) - u(0) and tf (du/dt(tf) - du/dt(0)) of the control
// interpolant (its rate by central differences in time), and their Jacobian (the whole
// transcription's, with the rows) matches central differences; also on one interval, where the
// first and the last interval are the same.
TEST_P(CollocationDerivatives, PeriodicControlRowsAreTheRateDifferenceWithExactJacobian) {
  for (int intervals : {0, 1}) {
    const CollocationMesh mesh =
        intervals == 0 ? uneven_mesh(GetParam()) : CollocationMesh::uniform(1, GetParam(), 3);
    const CollocationOptions options{true};
    const Collocation c(bounded_coupled(), GetParam(), mesh, options);
    const Collocation plain(bounded_coupled(), GetParam(), mesh);
    ASSERT_EQ(c.num_constraints(), plain.num_constraints() + 4);
    ASSERT_EQ(c.periodic_row(), plain.num_constraints());
    const Vector z = test_point(c);
    auto ws = c.make_workspace();
    Vector g(c.num_constraints());
    c.constraints(z, g, ws);
    const double tf = z(c.tf_index()), ds = 1e-6;
    auto control = [&](double s) {
      Vector x(3), u(2);
      c.evaluate(z, s, x, u);
      return u;
    };
    const Vector rate0 = (control(ds) - control(0.0)) / (ds * tf);
    const Vector rate1 = (control(1.0) - control(1.0 - ds)) / (ds * tf);
    for (int ch = 0; ch < 2; ++ch) {
      EXPECT_NEAR(g(c.periodic_row() + ch), control(1.0)(ch) - control(0.0)(ch), 1e-12);
      EXPECT_NEAR(g(c.periodic_row() + 2 + ch), tf * (rate1(ch) - rate0(ch)), 1e-4);
      EXPECT_EQ(c.constraint_bounds().lower(c.periodic_row() + ch), 0.0);
      EXPECT_EQ(c.constraint_bounds().upper(c.periodic_row() + 2 + ch), 0.0);
    }
    Vector values(c.jacobian_rows().size());
    c.jacobian_values(z, values, ws);
    const Matrix jac = dense(c.num_constraints(), c.num_variables(), c.jacobian_rows(),
                             c.jacobian_cols(), values, false);
    auto constraints = [&](const Vector& zz) {
      auto w2 = c.make_workspace();
      Vector out(c.num_constraints());
      c.constraints(zz, out, w2);
      return out;
    };
    expect_matrix_near(jac, central_jacobian(constraints, z), 1e-6, 1e-8, "dg/dz periodic");
    Matrix pattern = Matrix::Zero(jac.rows(), jac.cols());
    for (size_t i = 0; i < c.jacobian_rows().size(); ++i) {
      EXPECT_EQ(pattern(c.jacobian_rows()[i], c.jacobian_cols()[i]), 0.0) << "duplicate entry";
      pattern(c.jacobian_rows()[i], c.jacobian_cols()[i]) = 1.0;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, CollocationDerivatives,
                         ::testing::Values(CollocationMethod::kTrapezoidal,
                                           CollocationMethod::kHermiteSimpson,
                                           CollocationMethod::kRadau),
                         [](const auto& info) {
                           std::string s = to_string(info.param);
                           for (char& ch : s)
                             if (ch == '-') ch = '_';
                           return s;
                         });

// The defect rows hold no structural zeros of the scheme: a point whose f does not enter a row
// (b(r, q) = 0) contributes its X_q's own state only, e.g. Hermite-Simpson's midpoint in the
// interpolation row and the other points of a Radau row.
TEST(Collocation, DefectRowsHoldOnlyTheSchemesEntries) {
  const auto ocp = bounded_coupled();
  const int nx = 3, nu = 2, np = 1;
  auto entries_of_row = [](const Collocation& c, int row) {
    int count = 0;
    for (int r : c.jacobian_rows()) count += r == row;
    return count;
  };
  const Collocation hs(ocp, CollocationMethod::kHermiteSimpson,
                       uneven_mesh(CollocationMethod::kHermiteSimpson));
  for (int i = 0; i < nx; ++i) {
    EXPECT_EQ(entries_of_row(hs, i), 2 * (nx + nu) + 1 + np + 1) << "interpolation row " << i;
    EXPECT_EQ(entries_of_row(hs, nx + i), 3 * (nx + nu) + np + 1) << "Simpson row " << i;
  }
  const Collocation radau(ocp, CollocationMethod::kRadau, uneven_mesh(CollocationMethod::kRadau));
  // Interval 2 has 4 points (5 with its start): row r holds f at its own point only.
  const int row = 3 * nx;  // the first row of interval 2 (intervals 0, 1 have 1 and 2 rows)
  EXPECT_EQ(entries_of_row(radau, row), (nx + nu) + 4 + np + 1);
}

TEST(Collocation, RadauPointsAndWeightsAreTheRadauIIAOnes) {
  CollocationMesh mesh;
  mesh.breaks = {0.0, 1.0};
  mesh.points = {3};
  const Collocation c(bounded_coupled(), CollocationMethod::kRadau, mesh);
  const auto& s = c.scheme(0);
  ASSERT_EQ(s.tau.size(), 4u);
  const double r6 = std::sqrt(6.0);
  EXPECT_NEAR(s.tau[1], (4.0 - r6) / 10.0, 1e-14);
  EXPECT_NEAR(s.tau[2], (4.0 + r6) / 10.0, 1e-14);
  EXPECT_EQ(s.tau[3], 1.0);
  EXPECT_NEAR(s.weights(1), (16.0 - r6) / 36.0, 1e-13);
  EXPECT_NEAR(s.weights(2), (16.0 + r6) / 36.0, 1e-13);
  EXPECT_NEAR(s.weights(3), 1.0 / 9.0, 1e-13);
  EXPECT_EQ(s.weights(0), 0.0);
}

TEST(Collocation, MeshValidationNamesTheField) {
  CollocationMesh mesh;
  mesh.breaks = {0.0, 0.5, 0.4, 1.0};
  EXPECT_THROW(Collocation(bounded_coupled(), CollocationMethod::kTrapezoidal, mesh),
               std::invalid_argument);
  try {
    mesh.validate(CollocationMethod::kTrapezoidal);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("CollocationMesh.breaks"), std::string::npos);
  }
  CollocationMesh radau = CollocationMesh::uniform(2, CollocationMethod::kRadau, 3);
  radau.points[1] = kMaxRadauPoints + 1;
  EXPECT_THROW(radau.validate(CollocationMethod::kRadau), std::invalid_argument);
  EXPECT_THROW(parse_collocation_method("simpson"), std::invalid_argument);
  EXPECT_EQ(parse_collocation_method("hermite-simpson"), CollocationMethod::kHermiteSimpson);
}

// A Hermite-Simpson control whose point values are inside the box while the quadratic between
// them rises above it is caught by the Bernstein row; a trapezoidal step faster than the rate
// bound by its rate row.
TEST(Collocation, ControlRowsBoundTheControlBetweenThePoints) {
  const auto ocp = bounded_coupled();  // u in [-1, 1.5], |du/dt| <= 3
  {
    const Collocation c(ocp, CollocationMethod::kHermiteSimpson,
                        CollocationMesh::uniform(1, CollocationMethod::kHermiteSimpson));
    Vector z = Vector::Zero(c.num_variables());
    z(c.tf_index()) = 10.0;  // slow enough for the rate rows
    // u(tau) through (0, 0), (0.5, 1.4), (1, 1.3): peaks near 1.53 > 1.5 inside the interval.
    z(c.control_index(0)) = 0.0;
    z(c.control_index(1)) = 1.4;
    z(c.control_index(2)) = 1.3;
    double peak = 0.0;
    for (int i = 0; i <= 1000; ++i) {
      Vector x(3), u(2);
      c.evaluate(z, i / 1000.0, x, u);
      peak = std::max(peak, u(0));
    }
    ASSERT_GT(peak, 1.5);
    auto ws = c.make_workspace();
    Vector g(c.num_constraints());
    c.constraints(z, g, ws);
    const int row = c.control_row();  // channel 0's interior Bernstein coefficient
    EXPECT_GT(g(row), c.constraint_bounds().upper(row));
    EXPECT_NEAR(g(row), 2.0 * 1.4 - 0.5 * (0.0 + 1.3), 1e-12);
  }
  {
    const Collocation c(ocp, CollocationMethod::kTrapezoidal,
                        CollocationMesh::uniform(2, CollocationMethod::kTrapezoidal));
    Vector z = Vector::Zero(c.num_variables());
    z(c.tf_index()) = 1.0;  // h = 0.5: a step of 1.0 is a rate of 2, one of 2.0 a rate of 4
    z(c.control_index(1)) = 1.0;
    z(c.control_index(2)) = -1.0;
    auto ws = c.make_workspace();
    Vector g(c.num_constraints());
    c.constraints(z, g, ws);
    const Bounds& b = c.constraint_bounds();
    int violated = 0;
    for (int r = c.control_row(); r < c.num_constraints(); ++r)
      if (g(r) > b.upper(r) + 1e-12 || g(r) < b.lower(r) - 1e-12) ++violated;
    EXPECT_EQ(violated, 1);  // only the second interval's fall of 2.0 in 0.5 s (rate -4 < -3)
  }
}

// A solution carried to a finer mesh keeps its states and controls, and the error estimate of a
// trajectory that solves the dynamics exactly is at the integrator's level.
TEST(Collocation, InterpolationAndErrorEstimate) {
  const auto ocp = bounded_coupled();
  const Collocation coarse(ocp, CollocationMethod::kHermiteSimpson,
                           CollocationMesh::uniform(3, CollocationMethod::kHermiteSimpson));
  const Vector z = test_point(coarse);
  const Collocation fine(ocp, CollocationMethod::kRadau,
                         CollocationMesh::uniform(6, CollocationMethod::kRadau, 3));
  const Vector zf = fine.interpolate_from(coarse, z);
  Vector x1(3), u1(2), x2(3), u2(2);
  for (double s : {0.0, 0.123, 0.5, 0.77, 1.0}) {
    coarse.evaluate(z, s, x1, u1);
    fine.evaluate(zf, s, x2, u2);
    EXPECT_LT((u1 - u2).norm(), 1e-9) << s;  // quadratic controls, cubic-capable Radau
  }
  EXPECT_EQ(zf(fine.tf_index()), z(coarse.tf_index()));
  const Collocation::ErrorEstimate est = coarse.estimate_error(z);
  EXPECT_TRUE(est.ok) << est.message;
  EXPECT_GT(est.max_error, 1e-3);  // an arbitrary point does not solve the dynamics
  const CollocationMesh refined = coarse.refined_mesh(est, 1e-6, 4);
  EXPECT_GT(refined.intervals(), coarse.intervals());
  EXPECT_LE(refined.intervals(), 4 * coarse.intervals());
  EXPECT_NO_THROW(refined.validate(CollocationMethod::kHermiteSimpson));
}

}  // namespace
}  // namespace updraft::testing
