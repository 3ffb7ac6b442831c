#include "updraft/sqp/restoration_nlp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace updraft::sqp {

RestorationNlp::RestorationNlp(const NlpProblem& problem, const Vector& x_ref, double zeta,
                               double rho)
    : p_(problem),
      n_(problem.num_variables()),
      m_(problem.num_constraints()),
      rho_(rho),
      x_ref_(x_ref) {
  weight_.resize(n_);
  for (int i = 0; i < n_; ++i) {
    const double d = std::min(1.0, 1.0 / std::max(1e-300, std::abs(x_ref[i])));
    weight_[i] = zeta * d * d;
  }
  const Bounds& xb = problem.variable_bounds();
  bounds_.lower.resize(n_ + 2 * m_);
  bounds_.upper.resize(n_ + 2 * m_);
  bounds_.lower << xb.lower, Vector::Zero(2 * m_);
  bounds_.upper << xb.upper, Vector::Constant(2 * m_, std::numeric_limits<double>::infinity());
  jr_ = problem.jacobian_rows();
  jc_ = problem.jacobian_cols();
  for (int j = 0; j < m_; ++j) {
    jr_.push_back(j);
    jc_.push_back(n_ + j);
    jr_.push_back(j);
    jc_.push_back(n_ + m_ + j);
  }
  hr_ = problem.hessian_rows();
  hc_ = problem.hessian_cols();
  for (int i = 0; i < n_; ++i) {  // duplicates of existing entries are summed
    hr_.push_back(i);
    hc_.push_back(i);
  }
}

double RestorationNlp::objective(const ConstVectorRef& v) const {
  const Vector d = v.head(n_) - x_ref_;
  return rho_ * v.tail(2 * m_).sum() + 0.5 * (weight_.array() * d.array().square()).sum();
}

double RestorationNlp::objective_gradient(const ConstVectorRef& v, VectorRef gradient) const {
  gradient.head(n_) = weight_.cwiseProduct(v.head(n_) - x_ref_);
  gradient.tail(2 * m_).setConstant(rho_);
  return objective(v);
}

void RestorationNlp::constraints(const ConstVectorRef& v, VectorRef g) const {
  p_.constraints(v.head(n_), g);
  g += v.segment(n_ + m_, m_) - v.segment(n_, m_);
}

void RestorationNlp::jacobian_values(const ConstVectorRef& v, VectorRef values) const {
  const int nj = static_cast<int>(p_.jacobian_rows().size());
  p_.jacobian_values(v.head(n_), values.head(nj));
  for (int j = 0; j < m_; ++j) {
    values[nj + 2 * j] = -1.0;
    values[nj + 2 * j + 1] = 1.0;
  }
}

void RestorationNlp::hessian_values(const ConstVectorRef& v, double sigma,
                                    const ConstVectorRef& lambda, VectorRef values) const {
  const int nh = static_cast<int>(p_.hessian_rows().size());
  p_.hessian_values(v.head(n_), 0.0, lambda, values.head(nh));
  values.tail(n_) = sigma * weight_;
}

}  // namespace updraft::sqp
