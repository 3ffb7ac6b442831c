#pragma once
// Standard box-constrained test problems with exact gradients (stateless, hence thread-safe), for
// tests and benchmarks of the solvers.

#include "updraft/solvers/problem.hpp"

namespace updraft {

// Extended Rosenbrock function, n >= 2:
//   J(v) = sum_{i=0}^{n-2} 100 (v_{i+1} - v_i^2)^2 + (1 - v_i)^2,
// minimum J = 0 at v = (1, ..., 1) when the box contains it.
class RosenbrockProblem : public BoxProblem {
 public:
  RosenbrockProblem(int n, double lower, double upper);

  int num_variables() const override { return bounds_.size(); }
  const Bounds& bounds() const override { return bounds_; }
  double value(const ConstVectorRef& v) const override;
  double value_and_gradient(const ConstVectorRef& v, VectorRef g) const override;
  bool has_gradient() const override { return true; }

 private:
  Bounds bounds_;
};

// Convex quadratic J(v) = 0.5 v' H v - b' v with H symmetric positive definite, on a box.
class BoxQuadraticProblem : public BoxProblem {
 public:
  BoxQuadraticProblem(Matrix hessian, Vector linear, Bounds bounds);

  int num_variables() const override { return bounds_.size(); }
  const Bounds& bounds() const override { return bounds_; }
  double value(const ConstVectorRef& v) const override;
  double value_and_gradient(const ConstVectorRef& v, VectorRef g) const override;
  bool has_gradient() const override { return true; }

  const Matrix& hessian() const { return hessian_; }
  const Vector& linear() const { return linear_; }

 private:
  Matrix hessian_;
  Vector linear_;
  Bounds bounds_;
};

}  // namespace updraft
