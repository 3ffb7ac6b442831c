// CompressedHermiteSimpson: the separated Hermite-Simpson form with its midpoint states
// eliminated. Its expansion solves the interpolation rows, its rows are the separated form's at the
// expansion, its Jacobian, gradient and Hessian of the Lagrangian match central differences (free
// controls and a control parameterization, with midpoint state bounds), the separated multipliers
// it reconstructs make the separated Lagrangian stationary in the midpoint states, and other
// methods are refused.

#include "updraft/core/compressed_hermite_simpson.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "core/derivative_check.hpp"
#include "core/test_models.hpp"

namespace updraft::testing {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The coupled model with bounds on two of its three states (midpoint bound rows for those).
std::shared_ptr<const Ocp> bounded_coupled() {
  OcpInfo info = coupled_info(true);
  info.state_bounds.lower(0) = -3.0;
  info.state_bounds.upper(2) = 4.0;
  return std::make_shared<AutoDiffOcp<CoupledModel>>(CoupledModel{}, info);
}

ControlParameterization parameterization() {
  const Bounds values{Eigen::Vector2d(-1.0, -2.0), Eigen::Vector2d(1.5, 2.0)};
  const Bounds rates{Eigen::Vector2d(-3.0, -kInf), Eigen::Vector2d(3.0, 4.0)};
  ControlChannelSpec u{ControlKind::kCubicHermite, 3, false};
  ControlChannelSpec v{ControlKind::kCubicHermite, 1, true};
  return ControlParameterization({u, v}, values, rates);
}

CollocationMesh uneven_mesh() {
  CollocationMesh mesh;
  mesh.breaks = {0.0, 0.15, 0.4, 0.7, 1.0};
  return mesh;
}

template <class T>
Vector test_point(const CompressedHermiteSimpson<T>& c, int tf_index) {
  Vector z(c.num_variables());
  for (int i = 0; i < z.size(); ++i) z(i) = 0.4 * std::sin(0.9 * i + 0.3);
  z(tf_index) = 1.4;
  return z;
}

CompressedParameterizedCollocation parameterized() {
  return CompressedParameterizedCollocation(ParameterizedCollocation(
      bounded_coupled(), parameterization(), CollocationMethod::kHermiteSimpson, uneven_mesh()));
}

CompressedCollocation free_controls() {
  CollocationOptions options;
  options.periodic_controls = true;
  return CompressedCollocation(
      Collocation(bounded_coupled(), CollocationMethod::kHermiteSimpson, uneven_mesh(), options));
}

template <class T>
void expect_rows_are_the_separated_forms(const CompressedHermiteSimpson<T>& c, const Vector& z) {
  const T& s = c.separated();
  const int nx = 3, intervals = 4;
  ASSERT_EQ(c.num_variables(), s.num_variables() - intervals * nx);
  ASSERT_EQ(c.num_constraints(), s.num_constraints() - intervals * nx + intervals * 2);
  const Vector zs = c.expand(z);
  EXPECT_EQ(c.compress(zs), z);
  auto wc = c.make_workspace();
  auto wsep = s.make_workspace();
  Vector g(c.num_constraints()), gs(s.num_constraints());
  c.constraints(z, g, wc);
  s.constraints(zs, gs, wsep);
  for (int r = 0; r < s.num_constraints(); ++r) {
    if (c.row_of_separated(r) < 0)
      EXPECT_NEAR(gs(r), 0.0, 1e-13) << "interpolation row " << r;
    else
      EXPECT_EQ(g(c.row_of_separated(r)), gs(r)) << "row " << r;
  }
  // The bound rows: states 0 and 2 of each midpoint, with the state path box.
  for (int k = 0; k < intervals; ++k) {
    const int row = c.midpoint_bound_row() + 2 * k;
    EXPECT_EQ(g(row), zs(s.state_index(2 * k + 1)));
    EXPECT_EQ(g(row + 1), zs(s.state_index(2 * k + 1) + 2));
    EXPECT_EQ(c.constraint_bounds().lower(row), -3.0);
    EXPECT_EQ(c.constraint_bounds().upper(row), kInf);
    EXPECT_EQ(c.constraint_bounds().lower(row + 1), -kInf);
    EXPECT_EQ(c.constraint_bounds().upper(row + 1), 4.0);
  }
  EXPECT_EQ(c.objective(z, wc), s.objective(zs, wsep));
  for (int j = 0; j < c.num_variables(); ++j) {
    EXPECT_EQ(c.variable_bounds().lower(j), s.variable_bounds().lower(c.separated_column(j)));
    EXPECT_EQ(c.variable_names()[j], s.variable_names()[c.separated_column(j)]);
  }
}

// With the reconstructed multipliers the separated Lagrangian's gradient in the midpoint states
// vanishes, and in the other unknowns it is the compressed Lagrangian's.
template <class T>
void expect_separated_multipliers_make_the_midpoints_stationary(
    const CompressedHermiteSimpson<T>& c, const Vector& z, double sigma, const Vector& lambda) {
  const T& s = c.separated();
  const Vector zs = c.expand(z);
  const Vector lambda_s = c.separated_multipliers(z, sigma, lambda);
  auto lagrangian_gradient = [](const auto& t, const Vector& x, double sg, const Vector& lm) {
    auto ws = t.make_workspace();
    Vector gr(x.size()), jv(t.jacobian_rows().size());
    t.objective_gradient(x, gr, ws);
    t.jacobian_values(x, jv, ws);
    Vector out = sg * gr;
    for (int i = 0; i < jv.size(); ++i)
      out(t.jacobian_cols()[i]) += lm(t.jacobian_rows()[i]) * jv(i);
    return out;
  };
  // The separated form bounds X_m as variables: their multipliers are the bound rows'.
  Vector ds = lagrangian_gradient(s, zs, sigma, lambda_s);
  for (int row = c.midpoint_bound_row(); row < c.num_constraints(); ++row)
    ds(c.midpoint_bound_column(row - c.midpoint_bound_row())) += lambda(row);
  const Vector dc = lagrangian_gradient(c, z, sigma, lambda);
  // The identity entries of the interpolation rows (dI/dX_m = 1).
  auto ws = s.make_workspace();
  Vector jv(s.jacobian_rows().size());
  s.jacobian_values(zs, jv, ws);
  std::vector<bool> compressed(s.num_variables(), false);
  for (int j = 0; j < c.num_variables(); ++j) compressed[c.separated_column(j)] = true;
  for (int e = 0; e < jv.size(); ++e) {
    if (c.row_of_separated(s.jacobian_rows()[e]) < 0 && !compressed[s.jacobian_cols()[e]]) {
      EXPECT_EQ(jv(e), 1.0);
    }
  }
  for (int i = 0; i < s.num_variables(); ++i) {
    if (!compressed[i]) {
      EXPECT_NEAR(ds(i), 0.0, 1e-12 * std::max(1.0, ds.norm())) << "X_m " << i;
    }
  }
  for (int j = 0; j < c.num_variables(); ++j)
    EXPECT_NEAR(dc(j), ds(c.separated_column(j)), 1e-12 * std::max(1.0, ds.norm())) << j;
}

Vector multipliers(int m) {
  Vector lambda(m);
  for (int i = 0; i < lambda.size(); ++i) lambda(i) = std::cos(0.7 * i + 0.2);
  return lambda;
}

template <class T>
void expect_lower_triangle_without_duplicates(const CompressedHermiteSimpson<T>& c) {
  Matrix seen = Matrix::Zero(c.num_variables(), c.num_variables());
  for (size_t i = 0; i < c.hessian_rows().size(); ++i) {
    ASSERT_GE(c.hessian_rows()[i], c.hessian_cols()[i]);
    EXPECT_EQ(seen(c.hessian_rows()[i], c.hessian_cols()[i]), 0.0) << "duplicate entry";
    seen(c.hessian_rows()[i], c.hessian_cols()[i]) = 1.0;
  }
}

TEST(CompressedHermiteSimpson, ParameterizedRowsAreTheSeparatedFormsAtTheExpansion) {
  const CompressedParameterizedCollocation c = parameterized();
  const int tf = c.num_variables() - 1;
  expect_rows_are_the_separated_forms(c, test_point(c, tf));
}

// The Jacobian, gradient and Lagrangian Hessian (objective weight sigma) against central
// differences, the Hessian's pattern, and the recovered multipliers, at c's test point.
template <class Compressed>
void expect_derivatives_match_differences(const Compressed& c, double sigma) {
  const Vector z = test_point(c, c.num_variables() - 1);
  const Vector lambda = multipliers(c.num_constraints());
  expect_jacobian_and_gradient_match_differences(c, z);
  expect_lagrangian_hessian_matches_differences(c, z, sigma, lambda);
  expect_lower_triangle_without_duplicates(c);
  expect_separated_multipliers_make_the_midpoints_stationary(c, z, sigma, lambda);
}

TEST(CompressedHermiteSimpson, ParameterizedDerivativesMatchCentralDifferences) {
  expect_derivatives_match_differences(parameterized(), 0.8);
}

TEST(CompressedHermiteSimpson, FreeControlRowsAreTheSeparatedFormsAtTheExpansion) {
  const CompressedCollocation c = free_controls();
  expect_rows_are_the_separated_forms(c, test_point(c, c.num_variables() - 1));
}

TEST(CompressedHermiteSimpson, FreeControlDerivativesMatchCentralDifferences) {
  expect_derivatives_match_differences(free_controls(), 1.3);
}

// Each interval's rows touch its own ends' states only (multiple shooting's pattern).
TEST(CompressedHermiteSimpson, DefectRowsTouchTheirIntervalsEndStatesOnly) {
  const CompressedParameterizedCollocation c = parameterized();
  const ParameterizedCollocation& s = c.separated();
  for (size_t e = 0; e < c.jacobian_rows().size(); ++e) {
    const int row = c.jacobian_rows()[e];
    int sep_row = -1;
    for (int r = 0; r < s.num_constraints(); ++r)
      if (c.row_of_separated(r) == row) sep_row = r;
    if (sep_row < 0 || sep_row >= 2 * 3 * 4) continue;  // not a Simpson defect row
    const int k = sep_row / 6;
    const int col = c.separated_column(c.jacobian_cols()[e]);
    if (col < s.theta_offset()) {
      EXPECT_TRUE(col / 3 == 2 * k || col / 3 == 2 * k + 2) << "row " << row << " col " << col;
    }
  }
}

TEST(CompressedHermiteSimpson, RefusesOtherMethods) {
  EXPECT_THROW(CompressedCollocation(
                   Collocation(bounded_coupled(), CollocationMethod::kTrapezoidal, uneven_mesh())),
               std::invalid_argument);
  CollocationOptions scaled;
  scaled.scaling.mode = ScalingMode::kAutomatic;
  EXPECT_THROW(CompressedCollocation(Collocation(
                   bounded_coupled(), CollocationMethod::kHermiteSimpson, uneven_mesh(), scaled)),
               std::invalid_argument);
}

}  // namespace
}  // namespace updraft::testing
