#include "updraft/solvers/problem.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace updraft {

double BoxProblem::value_and_gradient(const ConstVectorRef& v, VectorRef g) const {
  throw std::logic_error("BoxProblem::value_and_gradient is not implemented by this problem");
}

std::string BoxProblem::variable_name(int i) const { return "v[" + std::to_string(i) + "]"; }

FunctionProblem::FunctionProblem(Bounds bounds, ValueFunction value,
                                 GradientFunction value_and_gradient)
    : bounds_(std::move(bounds)),
      value_(std::move(value)),
      value_and_gradient_(std::move(value_and_gradient)) {}

double FunctionProblem::value_and_gradient(const ConstVectorRef& v, VectorRef g) const {
  if (!value_and_gradient_) return BoxProblem::value_and_gradient(v, g);
  return value_and_gradient_(v, g);
}

NumericDiffProblem::NumericDiffProblem(const BoxProblem& inner, double relative_step)
    : inner_(inner), relative_step_(relative_step) {}

double NumericDiffProblem::value_and_gradient(const ConstVectorRef& v, VectorRef g) const {
  const Bounds& b = inner_.bounds();
  const double f0 = inner_.value(v);
  Vector w = v;  // per-call workspace keeps this thread-safe
  for (int i = 0; i < w.size(); ++i) {
    const double h = relative_step_ * std::max(1.0, std::abs(v[i]));
    const bool up = v[i] + h <= b.upper[i];
    const bool down = v[i] - h >= b.lower[i];
    if (up && down) {
      w[i] = v[i] + h;
      const double fp = inner_.value(w);
      w[i] = v[i] - h;
      const double fm = inner_.value(w);
      g[i] = (fp - fm) / (2.0 * h);
    } else if (up || down) {
      const double s = up ? h : -h;
      w[i] = v[i] + s;
      g[i] = (inner_.value(w) - f0) / s;
    } else {
      g[i] = 0.0;  // the box is narrower than the step: the variable is effectively fixed
    }
    w[i] = v[i];
  }
  return f0;
}

Vector project_onto_bounds(const Bounds& bounds, const ConstVectorRef& v) {
  return v.cwiseMax(bounds.lower).cwiseMin(bounds.upper);
}

}  // namespace updraft
