#include "updraft/solvers/test_problems.hpp"

#include <stdexcept>

namespace updraft {

RosenbrockProblem::RosenbrockProblem(int n, double lower, double upper) {
  if (n < 2) throw std::invalid_argument("RosenbrockProblem needs n >= 2");
  bounds_.lower = Vector::Constant(n, lower);
  bounds_.upper = Vector::Constant(n, upper);
}

double RosenbrockProblem::value(const ConstVectorRef& v) const {
  double f = 0.0;
  for (int i = 0; i + 1 < v.size(); ++i) {
    const double a = v[i + 1] - v[i] * v[i];
    const double b = 1.0 - v[i];
    f += 100.0 * a * a + b * b;
  }
  return f;
}

double RosenbrockProblem::value_and_gradient(const ConstVectorRef& v, VectorRef g) const {
  g.setZero();
  double f = 0.0;
  for (int i = 0; i + 1 < v.size(); ++i) {
    const double a = v[i + 1] - v[i] * v[i];
    const double b = 1.0 - v[i];
    f += 100.0 * a * a + b * b;
    g[i] += -400.0 * a * v[i] - 2.0 * b;
    g[i + 1] += 200.0 * a;
  }
  return f;
}

BoxQuadraticProblem::BoxQuadraticProblem(Matrix hessian, Vector linear, Bounds bounds)
    : hessian_(std::move(hessian)), linear_(std::move(linear)), bounds_(std::move(bounds)) {
  const auto n = bounds_.lower.size();
  if (hessian_.rows() != n || hessian_.cols() != n || linear_.size() != n) {
    throw std::invalid_argument("BoxQuadraticProblem: inconsistent sizes");
  }
}

double BoxQuadraticProblem::value(const ConstVectorRef& v) const {
  return 0.5 * v.dot(hessian_ * v) - linear_.dot(v);
}

double BoxQuadraticProblem::value_and_gradient(const ConstVectorRef& v, VectorRef g) const {
  g.noalias() = hessian_ * v - linear_;
  return 0.5 * v.dot(g - linear_);
}

}  // namespace updraft
