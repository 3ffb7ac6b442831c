#pragma once
// Forward-mode automatic differentiation types built on Eigen's AutoDiffScalar with fixed-size
// derivative vectors (no heap allocation): Jet<N> carries a value and N first derivatives, Jet2<N>
// nests Jet<N> to carry second derivatives as well.
//
// Model code is written once as a template on its scalar type T and evaluated with T = double,
// Jet<N> and Jet2<N>. Use only operations Eigen's AutoDiffScalar supports with fixed sizes
// (+ - * /, sin, cos, exp, log, sqrt, pow(x, double), abs, tanh); branch on value_of(x).

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>
#include <cmath>

namespace updraft {

template <int N>
using Jet = Eigen::AutoDiffScalar<Eigen::Matrix<double, N, 1>>;

template <int N>
using Jet2 = Eigen::AutoDiffScalar<Eigen::Matrix<Jet<N>, N, 1>>;

// The plain double value of a scalar, whatever its nesting.
inline double value_of(double x) { return x; }
template <class D>
double value_of(const Eigen::AutoDiffScalar<D>& x) {
  return value_of(x.value());
}

// Seeds a first-order jet as the i-th independent variable.
template <int N>
Jet<N> make_variable(double value, int i) {
  return Jet<N>(value, Eigen::Matrix<double, N, 1>::Unit(i));
}

// Seeds a second-order jet as the i-th independent variable.
template <int N>
Jet2<N> make_variable2(double value, int i) {
  Jet2<N> x;
  x.value() = make_variable<N>(value, i);
  x.derivatives().setConstant(Jet<N>(0.0, Eigen::Matrix<double, N, 1>::Zero()));
  x.derivatives()(i) = Jet<N>(1.0, Eigen::Matrix<double, N, 1>::Zero());
  return x;
}

// A constant second-order jet (all derivatives zero), for coherent arithmetic with variables.
template <int N>
Jet2<N> make_constant2(double value) {
  Jet2<N> x;
  x.value() = Jet<N>(value, Eigen::Matrix<double, N, 1>::Zero());
  x.derivatives().setConstant(Jet<N>(0.0, Eigen::Matrix<double, N, 1>::Zero()));
  return x;
}

// Extracts the gradient of a first-order jet into a row of a matrix or a vector.
template <int N, class Out>
void gradient_of(const Jet<N>& y, Out&& out) {
  for (int j = 0; j < N; ++j) out(j) = y.derivatives()(j);
}

// Extracts the Hessian of a second-order jet.
template <int N, class Out>
void hessian_of(const Jet2<N>& y, Out&& out) {
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) out(i, j) = y.derivatives()(i).derivatives()(j);
}

// max(a, 0), smoothed over a band of half-width w (w > 0): exact for |a| >= w, and within the band
// the C2 quartic w q(a / w) with q(s) = (s + 1)^3 (3 - s) / 16, which matches value, slope and
// curvature at both ends. With w <= 0 it is the exact (kinked) max(a, 0).
template <class T>
T smooth_positive_part(const T& a, double w) {
  const double av = value_of(a);
  if (w <= 0.0) return av > 0.0 ? a : a * 0.0;
  if (av >= w) return a;
  if (av <= -w) return a * 0.0;
  const T s = a / w;
  const T sp1 = s + 1.0;
  return (w / 16.0) * sp1 * sp1 * sp1 * (3.0 - s);
}

// |a| smoothed over the same band: smooth_positive_part(a) + smooth_positive_part(-a).
template <class T>
T smooth_abs(const T& a, double w) {
  return smooth_positive_part(a, w) + smooth_positive_part(T(-a), w);
}

// min(max(a, lo), hi) with each corner smoothed over half-width w (requires hi - lo >= 2 w).
template <class T>
T smooth_clamp(const T& a, double lo, double hi, double w) {
  return lo + smooth_positive_part(T(a - lo), w) - smooth_positive_part(T(a - hi), w);
}

}  // namespace updraft
