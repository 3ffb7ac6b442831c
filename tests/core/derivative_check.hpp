#pragma once
// Central-difference helpers for derivative tests.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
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

}  // namespace updraft::testing
