#pragma once
// HyperDual<N>: a flat, fixed-size second-order forward-mode scalar. It carries a value, the
// gradient (N) and the packed upper triangle of the Hessian (N (N + 1) / 2) with respect to N
// independent variables, with no nesting and no heap allocation.
//
// It is the fast exact second-derivative path of the receding-horizon SQP: the nested Eigen
// AutoDiffScalar of autodiff.hpp (Jet2<N>) spends most of its time on the N x N Hessian held as
// N Jets of N entries with per-entry bookkeeping; here every operation is a short, vectorizable
// loop over the packed triangle (a product costs about 4 N (N + 1) / 2 flops).
//
// Supported: + - * / with HyperDual and double, unary minus, sin, cos, exp, log, sqrt, abs,
// pow(x, double), tanh. Model templates written for Jet / Jet2 (branches on value_of(x)) work
// unchanged. Eigen::NumTraits is specialized so Eigen matrices of HyperDual multiply.
//
// Packed layout: entry (i, j) with i <= j is hess[i * N - i (i - 1) / 2 + (j - i)].

#include <Eigen/Core>
#include <array>
#include <cmath>

namespace updraft {

template <int N>
struct HyperDual {
  static constexpr int kSize = N;
  static constexpr int kPacked = N * (N + 1) / 2;

  double v = 0.0;
  std::array<double, N> g{};
  std::array<double, kPacked> h{};

  HyperDual() = default;
  HyperDual(double value) : v(value) {}  // NOLINT: implicit, like AutoDiffScalar's

  static constexpr int index(int i, int j) {
    if (i > j) {
      const int t = i;
      i = j;
      j = t;
    }
    return i * N - i * (i - 1) / 2 + (j - i);
  }
  // The i-th independent variable with the given value.
  static HyperDual variable(double value, int i) {
    HyperDual x(value);
    x.g[i] = 1.0;
    return x;
  }
  double hessian(int i, int j) const { return h[index(i, j)]; }

  HyperDual& operator+=(const HyperDual& b) {
    v += b.v;
    for (int i = 0; i < N; ++i) g[i] += b.g[i];
    for (int i = 0; i < kPacked; ++i) h[i] += b.h[i];
    return *this;
  }
  HyperDual& operator-=(const HyperDual& b) {
    v -= b.v;
    for (int i = 0; i < N; ++i) g[i] -= b.g[i];
    for (int i = 0; i < kPacked; ++i) h[i] -= b.h[i];
    return *this;
  }
  HyperDual& operator*=(const HyperDual& b) { return *this = *this * b; }
  HyperDual& operator/=(const HyperDual& b) { return *this = *this / b; }
  HyperDual& operator+=(double b) {
    v += b;
    return *this;
  }
  HyperDual& operator-=(double b) {
    v -= b;
    return *this;
  }
  HyperDual& operator*=(double b) {
    v *= b;
    for (int i = 0; i < N; ++i) g[i] *= b;
    for (int i = 0; i < kPacked; ++i) h[i] *= b;
    return *this;
  }
  HyperDual& operator/=(double b) { return *this *= (1.0 / b); }

  friend HyperDual operator-(const HyperDual& a) {
    HyperDual r;
    r.v = -a.v;
    for (int i = 0; i < N; ++i) r.g[i] = -a.g[i];
    for (int i = 0; i < kPacked; ++i) r.h[i] = -a.h[i];
    return r;
  }
  friend HyperDual operator+(const HyperDual& a) { return a; }
  friend HyperDual operator+(HyperDual a, const HyperDual& b) { return a += b; }
  friend HyperDual operator-(HyperDual a, const HyperDual& b) { return a -= b; }
  friend HyperDual operator+(HyperDual a, double b) { return a += b; }
  friend HyperDual operator+(double b, HyperDual a) { return a += b; }
  friend HyperDual operator-(HyperDual a, double b) { return a -= b; }
  friend HyperDual operator-(double b, const HyperDual& a) {
    HyperDual r = -a;
    r.v += b;
    return r;
  }
  friend HyperDual operator*(HyperDual a, double b) { return a *= b; }
  friend HyperDual operator*(double b, HyperDual a) { return a *= b; }
  friend HyperDual operator/(HyperDual a, double b) { return a *= (1.0 / b); }

  friend HyperDual operator*(const HyperDual& a, const HyperDual& b) {
    HyperDual r;
    r.v = a.v * b.v;
    for (int i = 0; i < N; ++i) r.g[i] = a.v * b.g[i] + b.v * a.g[i];
    int k = 0;
    for (int i = 0; i < N; ++i) {
      const double ai = a.g[i], bi = b.g[i];
      for (int j = i; j < N; ++j, ++k) {
        r.h[k] = a.v * b.h[k] + b.v * a.h[k] + ai * b.g[j] + bi * a.g[j];
      }
    }
    return r;
  }
  // f(a) given f, f', f'' at a.v.
  static HyperDual chain(const HyperDual& a, double f0, double f1, double f2) {
    HyperDual r;
    r.v = f0;
    for (int i = 0; i < N; ++i) r.g[i] = f1 * a.g[i];
    int k = 0;
    for (int i = 0; i < N; ++i) {
      const double ci = f2 * a.g[i];
      for (int j = i; j < N; ++j, ++k) r.h[k] = f1 * a.h[k] + ci * a.g[j];
    }
    return r;
  }
  friend HyperDual operator/(const HyperDual& a, const HyperDual& b) {
    const double ib = 1.0 / b.v;
    return a * chain(b, ib, -ib * ib, 2.0 * ib * ib * ib);
  }
  friend HyperDual operator/(double a, const HyperDual& b) {
    const double ib = 1.0 / b.v;
    return chain(b, a * ib, -a * ib * ib, 2.0 * a * ib * ib * ib);
  }

  friend bool operator<(const HyperDual& a, const HyperDual& b) { return a.v < b.v; }
  friend bool operator>(const HyperDual& a, const HyperDual& b) { return a.v > b.v; }
  friend bool operator<=(const HyperDual& a, const HyperDual& b) { return a.v <= b.v; }
  friend bool operator>=(const HyperDual& a, const HyperDual& b) { return a.v >= b.v; }
  friend bool operator==(const HyperDual& a, const HyperDual& b) { return a.v == b.v; }
  friend bool operator!=(const HyperDual& a, const HyperDual& b) { return a.v != b.v; }
};

template <int N>
double value_of(const HyperDual<N>& x) {
  return x.v;
}

template <int N>
HyperDual<N> sin(const HyperDual<N>& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return HyperDual<N>::chain(a, s, c, -s);
}
template <int N>
HyperDual<N> cos(const HyperDual<N>& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return HyperDual<N>::chain(a, c, -s, -c);
}
template <int N>
HyperDual<N> exp(const HyperDual<N>& a) {
  const double e = std::exp(a.v);
  return HyperDual<N>::chain(a, e, e, e);
}
template <int N>
HyperDual<N> log(const HyperDual<N>& a) {
  const double i = 1.0 / a.v;
  return HyperDual<N>::chain(a, std::log(a.v), i, -i * i);
}
template <int N>
HyperDual<N> sqrt(const HyperDual<N>& a) {
  const double s = std::sqrt(a.v);
  return HyperDual<N>::chain(a, s, 0.5 / s, -0.25 / (s * a.v));
}
template <int N>
HyperDual<N> pow(const HyperDual<N>& a, double p) {
  const double f = std::pow(a.v, p);
  return HyperDual<N>::chain(a, f, p * std::pow(a.v, p - 1.0),
                             p * (p - 1.0) * std::pow(a.v, p - 2.0));
}
template <int N>
HyperDual<N> tanh(const HyperDual<N>& a) {
  const double t = std::tanh(a.v);
  const double d = 1.0 - t * t;
  return HyperDual<N>::chain(a, t, d, -2.0 * t * d);
}
template <int N>
HyperDual<N> abs(const HyperDual<N>& a) {
  return a.v < 0.0 ? -a : a;
}

}  // namespace updraft

namespace Eigen {
template <int N>
struct NumTraits<updraft::HyperDual<N>> : NumTraits<double> {
  using Real = updraft::HyperDual<N>;
  using NonInteger = updraft::HyperDual<N>;
  using Nested = updraft::HyperDual<N>;
  using Literal = updraft::HyperDual<N>;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1 + N + N * (N + 1) / 2,
    AddCost = 1 + N + N * (N + 1) / 2,
    MulCost = 4 * (1 + N + N * (N + 1) / 2)
  };
};
}  // namespace Eigen
