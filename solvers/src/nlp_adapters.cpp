#include "updraft/solvers/nlp_adapters.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "updraft/solvers/internal.hpp"

namespace updraft {

MultipleShootingNlp::MultipleShootingNlp(const MultipleShooting& ms, int num_threads)
    : ms_(ms), ws_(ms.make_workspace()) {
  if (num_threads < 0)
    throw std::invalid_argument("MultipleShootingNlp: num_threads must be >= 0, got " +
                                std::to_string(num_threads));
  const int threads = internal::resolve_threads(num_threads, ms.steps());
  if (threads > 1) {
    pool_ = std::make_unique<internal::ParallelFor>(threads);
    for (int i = 0; i < threads; ++i) step_ws_.push_back(ms.make_workspace());
  }
}

MultipleShootingNlp::~MultipleShootingNlp() = default;

void MultipleShootingNlp::for_step_ranges(
    const std::function<void(int, int, MultipleShooting::Workspace&)>& part) const {
  const int chunks = num_threads(), steps = ms_.steps();
  pool_->run(chunks,
             [&](int c) { part(c * steps / chunks, (c + 1) * steps / chunks, step_ws_[c]); });
}

double MultipleShootingNlp::objective(const ConstVectorRef& x) const {
  return ms_.objective(x, ws_);
}

double MultipleShootingNlp::objective_gradient(const ConstVectorRef& x, VectorRef g) const {
  return ms_.objective_gradient(x, g, ws_);
}

void MultipleShootingNlp::constraints(const ConstVectorRef& x, VectorRef g) const {
  ms_.constraints(x, g, ws_);
}

void MultipleShootingNlp::jacobian_values(const ConstVectorRef& x, VectorRef values) const {
  if (!pool_) {
    ms_.jacobian_values(x, values, ws_);
    return;
  }
  for_step_ranges([&](int begin, int end, MultipleShooting::Workspace& ws) {
    ms_.step_jacobian_values(x, begin, end, values, ws);
  });
  ms_.rest_jacobian_values(x, values, ws_);
}

void MultipleShootingNlp::hessian_values(const ConstVectorRef& x, double sigma,
                                         const ConstVectorRef& lambda, VectorRef values) const {
  if (!pool_) {
    ms_.hessian_values(x, sigma, lambda, values, ws_);
    return;
  }
  for_step_ranges([&](int begin, int end, MultipleShooting::Workspace& ws) {
    ms_.step_hessian_values(x, sigma, lambda, begin, end, values, ws);
  });
  ms_.rest_hessian_values(x, sigma, lambda, values, ws_);
}

void MultipleShootingNlp::jacobian_and_hessian_values(const ConstVectorRef& x, double sigma,
                                                      const ConstVectorRef& lambda,
                                                      VectorRef jacobian, VectorRef hessian) const {
  if (!pool_) {
    ms_.jacobian_and_hessian_values(x, sigma, lambda, jacobian, hessian, ws_);
    return;
  }
  for_step_ranges([&](int begin, int end, MultipleShooting::Workspace& ws) {
    ms_.step_jacobian_and_hessian_values(x, sigma, lambda, begin, end, jacobian, hessian, ws);
  });
  ms_.rest_jacobian_values(x, jacobian, ws_);
  ms_.rest_hessian_values(x, sigma, lambda, hessian, ws_);
}

SingleShootingNlp::SingleShootingNlp(const SingleShooting& ss) : ss_(ss), ws_(ss.make_workspace()) {
  const OcpInfo& info = ss.ocp().info();
  for (int i = 0; i < info.state_bounds.size(); ++i) {
    if (std::isfinite(info.state_bounds.lower(i)) || std::isfinite(info.state_bounds.upper(i))) {
      throw std::invalid_argument(
          "SingleShootingNlp: state '" +
          (i < static_cast<int>(info.state_names.size()) ? info.state_names[i]
                                                         : std::to_string(i)) +
          "' has a finite path bound, which single shooting cannot impose; wrap the OCP in a "
          "PenaltyOcp or use MultipleShootingNlp");
    }
  }
  for (int i = 0; i < info.path_bounds.size(); ++i) {
    if (std::isfinite(info.path_bounds.lower(i)) || std::isfinite(info.path_bounds.upper(i))) {
      throw std::invalid_argument(
          "SingleShootingNlp: path constraint " + std::to_string(i) +
          " has a finite bound, which single shooting cannot impose; wrap the OCP in a "
          "PenaltyOcp or use MultipleShootingNlp");
    }
  }
  const int n = ss.num_variables();
  const int m = ss.ocp().dimensions().nb;
  jac_.resize(m, n);
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < n; ++c) {
      jac_rows_.push_back(r);
      jac_cols_.push_back(c);
    }
  }
  controls_ = ControlBoundConstraints(ss.controls(), ss.steps());
  const int mc = controls_.size();
  bounds_.lower.resize(m + mc);
  bounds_.upper.resize(m + mc);
  bounds_.lower.head(m) = info.boundary_bounds.lower;
  bounds_.upper.head(m) = info.boundary_bounds.upper;
  bounds_.lower.tail(mc) = controls_.bounds().lower;
  bounds_.upper.tail(mc) = controls_.bounds().upper;
  const ShootingLayout& layout = ss.layout();
  for (int r = 0; r < mc; ++r) {
    const auto& row = controls_.rows()[r];
    for (int i = 0; i < row.num_theta; ++i) {
      jac_rows_.push_back(m + r);
      jac_cols_.push_back(layout.theta_offset() + row.theta[i]);
    }
    if (layout.tf_free()) {
      jac_rows_.push_back(m + r);
      jac_cols_.push_back(layout.tf_index());
    }
  }
}

std::string SingleShootingNlp::constraint_name(int i) const {
  const int m = ss_.ocp().dimensions().nb;
  if (i < m) return NlpProblem::constraint_name(i);
  return controls_.row_name(i - m, ss_.ocp().info().control_names);
}

double SingleShootingNlp::objective(const ConstVectorRef& x) const { return ss_.objective(x, ws_); }

double SingleShootingNlp::objective_gradient(const ConstVectorRef& x, VectorRef g) const {
  return ss_.objective_gradient(x, g, ws_);
}

void SingleShootingNlp::constraints(const ConstVectorRef& x, VectorRef g) const {
  ss_.objective(x, ws_);
  const int m = static_cast<int>(ws_.b.size());
  g.head(m) = ws_.b;
  if (controls_.size() == 0) return;
  ss_.layout().unpack(x, ws_.x0, ws_.theta, ws_.p, ws_.tf);
  controls_.values(ws_.theta, ws_.tf, g.tail(controls_.size()));
}

void SingleShootingNlp::jacobian_values(const ConstVectorRef& x, VectorRef values) const {
  Vector b(ss_.ocp().dimensions().nb);
  ss_.boundary_jacobian(x, b, jac_, ws_);
  const int n = num_variables();
  for (int r = 0; r < jac_.rows(); ++r) values.segment(r * n, n) = jac_.row(r).transpose();
  int cursor = static_cast<int>(jac_.rows()) * n;
  if (controls_.size() == 0) return;
  ss_.layout().unpack(x, ws_.x0, ws_.theta, ws_.p, ws_.tf);
  ControlBoundConstraints::RowDerivatives d;
  for (int r = 0; r < controls_.size(); ++r) {
    controls_.derivatives(r, ws_.theta, ws_.tf, false, d);
    const int nt = controls_.rows()[r].num_theta;
    for (int i = 0; i < nt; ++i) values(cursor++) = d.gradient[i];
    if (ss_.layout().tf_free()) values(cursor++) = d.gradient[nt];
  }
}

}  // namespace updraft
