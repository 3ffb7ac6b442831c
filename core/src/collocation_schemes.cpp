// The collocation methods' interval schemes (points, defect matrices, quadrature weights, the
// Bernstein map of the control polynomial) and the Lagrange-polynomial helpers they rest on.

#include "collocation_schemes.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <string>

namespace updraft::collocation_detail {

void lagrange_basis(const std::vector<double>& nodes, double tau, double* value,
                    double* derivative) {
  const int m = static_cast<int>(nodes.size());
  for (int q = 0; q < m; ++q) {
    double v = 1.0, d = 0.0;
    for (int i = 0; i < m; ++i) {
      if (i == q) continue;
      const double denom = nodes[q] - nodes[i];
      // Product rule: d/dtau prod_i (tau - n_i) / (n_q - n_i).
      d = (d * (tau - nodes[i]) + v) / denom;
      v *= (tau - nodes[i]) / denom;
    }
    if (value) value[q] = v;
    if (derivative) derivative[q] = d;
  }
}

namespace {

double binomial(int n, int k) {
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

// P_n(y) - P_{n-1}(y), by the Legendre recurrence.
double radau_polynomial(int n, double y) {
  double p_prev = 1.0, p = y;  // P_0, P_1
  if (n == 1) return p - p_prev;
  for (int k = 1; k < n; ++k) {
    const double next = ((2.0 * k + 1.0) * y * p - k * p_prev) / (k + 1.0);
    p_prev = p;
    p = next;
  }
  return p - p_prev;
}

Matrix bernstein_map(const std::vector<double>& tau) {
  const int d = static_cast<int>(tau.size()) - 1;
  Matrix v(d + 1, d + 1);
  for (int i = 0; i <= d; ++i)
    for (int j = 0; j <= d; ++j)
      v(i, j) = binomial(d, j) * std::pow(tau[i], j) * std::pow(1.0 - tau[i], d - j);
  return v.fullPivLu().inverse();
}

}  // namespace

std::vector<double> radau_points(int n) {
  // The Radau IIA points: the zeros of P_n(2 tau - 1) - P_{n-1}(2 tau - 1) on (0, 1], tau = 1
  // among them. Bracketed on a fine grid, then bisected to machine precision.
  std::vector<double> roots;
  const int grid = 400 * n;
  auto f = [n](double tau) { return radau_polynomial(n, 2.0 * tau - 1.0); };
  double lo = 0.0, flo = f(lo);
  for (int g = 1; g < grid; ++g) {
    const double hi = static_cast<double>(g) / grid, fhi = f(hi);
    if ((flo < 0.0) != (fhi < 0.0)) {
      double a = lo, b = hi, fa = flo;
      for (int it = 0; it < 200 && b - a > 1e-16; ++it) {
        const double c = 0.5 * (a + b), fc = f(c);
        if ((fa < 0.0) == (fc < 0.0)) {
          a = c;
          fa = fc;
        } else {
          b = c;
        }
      }
      roots.push_back(0.5 * (a + b));
    }
    lo = hi;
    flo = fhi;
  }
  roots.push_back(1.0);
  if (static_cast<int>(roots.size()) != n)
    throw std::logic_error("radau_points: found " + std::to_string(roots.size()) +
                           " points for n = " + std::to_string(n));
  return roots;
}

Collocation::Scheme make_scheme(CollocationMethod method, int radau_points_per_interval) {
  Collocation::Scheme s;
  switch (method) {
    case CollocationMethod::kTrapezoidal:
      s.tau = {0.0, 1.0};
      s.a = Matrix(1, 2);
      s.a << -1.0, 1.0;
      s.b = Matrix(1, 2);
      s.b << -0.5, -0.5;
      s.weights = Vector(2);
      s.weights << 0.5, 0.5;
      break;
    case CollocationMethod::kHermiteSimpson:
      s.tau = {0.0, 0.5, 1.0};
      s.a = Matrix(2, 3);
      s.a << -0.5, 1.0, -0.5, -1.0, 0.0, 1.0;
      s.b = Matrix(2, 3);
      s.b << -1.0 / 8.0, 0.0, 1.0 / 8.0, -1.0 / 6.0, -4.0 / 6.0, -1.0 / 6.0;
      s.weights = Vector(3);
      s.weights << 1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0;
      break;
    case CollocationMethod::kRadau: {
      const int n = radau_points_per_interval;
      const std::vector<double> c = radau_points(n);
      s.tau.push_back(0.0);
      s.tau.insert(s.tau.end(), c.begin(), c.end());
      s.a = Matrix::Zero(n, n + 1);
      s.b = Matrix::Zero(n, n + 1);
      std::vector<double> deriv(n + 1);
      for (int r = 0; r < n; ++r) {
        lagrange_basis(s.tau, c[r], nullptr, deriv.data());
        for (int q = 0; q <= n; ++q) s.a(r, q) = deriv[q];
        s.b(r, r + 1) = -1.0;
      }
      // Quadrature exact for degree n - 1 on the collocation points: sum_i w_i c_i^k = 1/(k+1).
      Matrix v(n, n);
      Vector rhs(n);
      for (int k = 0; k < n; ++k) {
        rhs(k) = 1.0 / (k + 1.0);
        for (int i = 0; i < n; ++i) v(k, i) = std::pow(c[i], k);
      }
      const Vector w = v.colPivHouseholderQr().solve(rhs);
      s.weights = Vector::Zero(n + 1);
      s.weights.tail(n) = w;
      break;
    }
  }
  s.bernstein = bernstein_map(s.tau);
  return s;
}

}  // namespace updraft::collocation_detail
