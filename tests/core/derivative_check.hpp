#pragma once
// Central-difference helpers for derivative tests.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "updraft/core/ocp.hpp"

namespace updraft::testing {

// Central-difference Jacobian of f: R^n -> R^m at x with step h (scaled by max(1, |x_i|)).
inline Matrix central_jacobian(const std::function<Vector(const Vector&)>& f, const Vector& x,
                               double h = 1e-6) {
  const Vector f0 = f(x);
  Matrix jac(f0.size(), x.size());
  for (int j = 0; j < x.size(); ++j) {
    const double step = h * std::max(1.0, std::abs(x(j)));
    Vector xp = x, xm = x;
    xp(j) += step;
    xm(j) -= step;
    jac.col(j) = (f(xp) - f(xm)) / (2.0 * step);
  }
  return jac;
}

// The dense matrix of (row, col, value) triplets; with symmetric_lower, the triplets are a lower
// triangle whose off-diagonal entries are mirrored. Duplicates are summed.
inline Matrix dense(int rows, int cols, const std::vector<int>& r, const std::vector<int>& c,
                    const Vector& v, bool symmetric_lower) {
  Matrix m = Matrix::Zero(rows, cols);
  for (size_t i = 0; i < r.size(); ++i) {
    m(r[i], c[i]) += v(i);
    if (symmetric_lower && r[i] != c[i]) m(c[i], r[i]) += v(i);
  }
  return m;
}

// Asserts |a - b| <= rel * max(|a|, |b|) + abs elementwise, reporting the worst entry.
inline void expect_matrix_near(const Matrix& a, const Matrix& b, double rel, double abs,
                               const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  double worst = 0.0;
  int wi = 0, wj = 0;
  for (int i = 0; i < a.rows(); ++i)
    for (int j = 0; j < a.cols(); ++j) {
      const double tol = rel * std::max(std::abs(a(i, j)), std::abs(b(i, j))) + abs;
      const double excess = std::abs(a(i, j) - b(i, j)) / tol;
      if (excess > worst) {
        worst = excess;
        wi = i;
        wj = j;
      }
    }
  EXPECT_LE(worst, 1.0) << what << ": worst entry (" << wi << ", " << wj << ") " << a(wi, wj)
                        << " vs " << b(wi, wj);
}

// For a transcription T with the collocation's evaluation interface (num_variables,
// num_constraints, make_workspace, objective, objective_gradient, constraints, jacobian_rows /
// cols / values, hessian_rows / cols / values): its Jacobian matches central differences with no
// duplicate entry and no entry missing from the structure, and its gradient the objective's.
template <class T>
void expect_jacobian_and_gradient_match_differences(const T& c, const Vector& z) {
  auto ws = c.make_workspace();
  Vector values(c.jacobian_rows().size());
  c.jacobian_values(z, values, ws);
  const Matrix jac = dense(c.num_constraints(), c.num_variables(), c.jacobian_rows(),
                           c.jacobian_cols(), values, false);
  auto g = [&](const Vector& zz) {
    auto w2 = c.make_workspace();
    Vector out(c.num_constraints());
    c.constraints(zz, out, w2);
    return out;
  };
  const Matrix fd = central_jacobian(g, z);
  expect_matrix_near(jac, fd, 1e-6, 1e-8, "dg/dz");
  Matrix pattern = Matrix::Zero(jac.rows(), jac.cols());
  for (size_t i = 0; i < c.jacobian_rows().size(); ++i) {
    EXPECT_EQ(pattern(c.jacobian_rows()[i], c.jacobian_cols()[i]), 0.0) << "duplicate entry";
    pattern(c.jacobian_rows()[i], c.jacobian_cols()[i]) = 1.0;
  }
  EXPECT_EQ(((pattern.array() == 0.0) && (fd.array().abs() > 1e-9)).count(), 0);

  Vector grad(z.size());
  const double J = c.objective_gradient(z, grad, ws);
  EXPECT_NEAR(J, c.objective(z, ws), 1e-12 * std::max(1.0, std::abs(J)));
  auto j = [&](const Vector& zz) {
    auto w2 = c.make_workspace();
    return Vector::Constant(1, c.objective(zz, w2));
  };
  expect_matrix_near(grad.transpose(), central_jacobian(j, z), 1e-6, 1e-8, "dJ/dz");
}

// The same transcription's Hessian of sigma J + lambda' g (lower-triangle triplets) against
// central differences of the Lagrangian's gradient.
template <class T>
void expect_lagrangian_hessian_matches_differences(const T& c, const Vector& z, double sigma,
                                                   const Vector& lambda) {
  auto ws = c.make_workspace();
  Vector values(c.hessian_rows().size());
  c.hessian_values(z, sigma, lambda, values, ws);
  const Matrix hess =
      dense(c.num_variables(), c.num_variables(), c.hessian_rows(), c.hessian_cols(), values, true);
  auto lagrangian_gradient = [&](const Vector& zz) {
    auto w2 = c.make_workspace();
    Vector gr(zz.size());
    c.objective_gradient(zz, gr, w2);
    Vector jv(c.jacobian_rows().size());
    c.jacobian_values(zz, jv, w2);
    Vector out = sigma * gr;
    for (int i = 0; i < jv.size(); ++i)
      out(c.jacobian_cols()[i]) += lambda(c.jacobian_rows()[i]) * jv(i);
    return out;
  };
  expect_matrix_near(hess, central_jacobian(lagrangian_gradient, z), 1e-6, 1e-7,
                     "Hessian of the Lagrangian");
  for (size_t i = 0; i < c.hessian_rows().size(); ++i)
    ASSERT_GE(c.hessian_rows()[i], c.hessian_cols()[i]) << "lower triangle only";
}

}  // namespace updraft::testing
