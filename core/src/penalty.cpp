#include "updraft/core/penalty.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace updraft {

void PenaltyWeights::validate(const OcpDimensions& d) const {
  auto check = [](const Vector& w, int n, const char* field) {
    if (w.size() != n) {
      std::ostringstream os;
      os << "PenaltyWeights." << field << " must have size " << n << ", got " << w.size();
      throw std::invalid_argument(os.str());
    }
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(w(i)) || w(i) < 0.0) {
        std::ostringstream os;
        os << "PenaltyWeights." << field << "[" << i << "] must be finite and >= 0, got " << w(i);
        throw std::invalid_argument(os.str());
      }
  };
  check(boundary, d.nb, "boundary");
  check(state, d.nx, "state");
  check(path, d.nc, "path");
}

PenaltyOcp::PenaltyOcp(std::shared_ptr<const Ocp> base, PenaltyWeights weights,
                       PenaltyBoundary boundary)
    : base_(std::move(base)),
      weights_(std::move(weights)),
      keep_boundary_(boundary == PenaltyBoundary::kKeepConstraints) {
  if (!base_) throw std::invalid_argument("PenaltyOcp: null base OCP");
  const auto& bd = base_->dimensions();
  weights_.validate(bd);
  dims_ = bd;
  dims_.nb = 0;
  dims_.nc = 0;
  info_ = base_->info();
  info_.name = info_.name + " (penalty form)";
  if (keep_boundary_) {
    dims_.nb = bd.nb;
  } else {
    info_.boundary_names.clear();
    info_.boundary_bounds = Bounds::unbounded(0);
  }
  info_.path_names.clear();
  info_.path_bounds = Bounds::unbounded(0);
  info_.state_bounds = Bounds::unbounded(bd.nx);
  running_ = base_->has_running_cost() || weights_.state.size() > 0 || bd.nc > 0;
}

double PenaltyOcp::running_cost(const ConstVectorRef& z) const {
  const auto& bd = base_->dimensions();
  const auto& bi = base_->info();
  double value = base_->has_running_cost() ? base_->running_cost(z) : 0.0;
  for (int i = 0; i < bd.nx; ++i) {
    const double v = bound_violation(z(1 + i), bi.state_bounds.lower(i), bi.state_bounds.upper(i));
    value += weights_.state(i) * v * v;
  }
  if (bd.nc > 0) {
    Vector c(bd.nc);
    base_->path_constraints(z, c);
    for (int i = 0; i < bd.nc; ++i) {
      const double v = bound_violation(c(i), bi.path_bounds.lower(i), bi.path_bounds.upper(i));
      value += weights_.path(i) * v * v;
    }
  }
  return value;
}

double PenaltyOcp::running_cost_gradient(const ConstVectorRef& z, VectorRef gradient) const {
  const auto& bd = base_->dimensions();
  const auto& bi = base_->info();
  double value = 0.0;
  if (base_->has_running_cost())
    value = base_->running_cost_gradient(z, gradient);
  else
    gradient.setZero();
  for (int i = 0; i < bd.nx; ++i) {
    const double v = bound_violation(z(1 + i), bi.state_bounds.lower(i), bi.state_bounds.upper(i));
    value += weights_.state(i) * v * v;
    gradient(1 + i) += 2.0 * weights_.state(i) * v;
  }
  if (bd.nc > 0) {
    Vector c(bd.nc);
    Matrix jc(bd.nc, bd.nz());
    base_->path_constraints_jacobian(z, c, jc);
    for (int i = 0; i < bd.nc; ++i) {
      const double v = bound_violation(c(i), bi.path_bounds.lower(i), bi.path_bounds.upper(i));
      value += weights_.path(i) * v * v;
      gradient += (2.0 * weights_.path(i) * v) * jc.row(i).transpose();
    }
  }
  return value;
}

void PenaltyOcp::running_cost_hessian(const ConstVectorRef& z, MatrixRef hessian) const {
  const auto& bd = base_->dimensions();
  const auto& bi = base_->info();
  if (base_->has_running_cost())
    base_->running_cost_hessian(z, hessian);
  else
    hessian.setZero();
  for (int i = 0; i < bd.nx; ++i) {
    const double v = bound_violation(z(1 + i), bi.state_bounds.lower(i), bi.state_bounds.upper(i));
    if (v != 0.0) hessian(1 + i, 1 + i) += 2.0 * weights_.state(i);
  }
  if (bd.nc > 0) {
    Vector c(bd.nc), mu(bd.nc);
    Matrix jc(bd.nc, bd.nz()), hc(bd.nz(), bd.nz());
    base_->path_constraints_jacobian(z, c, jc);
    for (int i = 0; i < bd.nc; ++i) {
      const double v = bound_violation(c(i), bi.path_bounds.lower(i), bi.path_bounds.upper(i));
      mu(i) = 2.0 * weights_.path(i) * v;
      if (v != 0.0 || bi.path_bounds.lower(i) == bi.path_bounds.upper(i))
        hessian += (2.0 * weights_.path(i)) * jc.row(i).transpose() * jc.row(i);
    }
    base_->path_constraints_hessian(z, mu, hc);
    hessian += hc;
  }
}

double PenaltyOcp::boundary_cost(const ConstVectorRef& zb) const {
  const auto& bd = base_->dimensions();
  const auto& bi = base_->info();
  double value = base_->boundary_cost(zb);
  if (bd.nb > 0 && !keep_boundary_) {
    Vector b(bd.nb);
    base_->boundary_constraints(zb, b);
    for (int i = 0; i < bd.nb; ++i) {
      const double v =
          bound_violation(b(i), bi.boundary_bounds.lower(i), bi.boundary_bounds.upper(i));
      value += weights_.boundary(i) * v * v;
    }
  }
  return value;
}

double PenaltyOcp::boundary_cost_gradient(const ConstVectorRef& zb, VectorRef gradient) const {
  const auto& bd = base_->dimensions();
  const auto& bi = base_->info();
  double value = base_->boundary_cost_gradient(zb, gradient);
  if (bd.nb > 0 && !keep_boundary_) {
    Vector b(bd.nb);
    Matrix jb(bd.nb, bd.nzb());
    base_->boundary_constraints_jacobian(zb, b, jb);
    for (int i = 0; i < bd.nb; ++i) {
      const double v =
          bound_violation(b(i), bi.boundary_bounds.lower(i), bi.boundary_bounds.upper(i));
      value += weights_.boundary(i) * v * v;
      gradient += (2.0 * weights_.boundary(i) * v) * jb.row(i).transpose();
    }
  }
  return value;
}

void PenaltyOcp::boundary_cost_hessian(const ConstVectorRef& zb, MatrixRef hessian) const {
  const auto& bd = base_->dimensions();
  const auto& bi = base_->info();
  base_->boundary_cost_hessian(zb, hessian);
  if (bd.nb > 0 && !keep_boundary_) {
    Vector b(bd.nb), mu(bd.nb);
    Matrix jb(bd.nb, bd.nzb()), hb(bd.nzb(), bd.nzb());
    base_->boundary_constraints_jacobian(zb, b, jb);
    for (int i = 0; i < bd.nb; ++i) {
      const double v =
          bound_violation(b(i), bi.boundary_bounds.lower(i), bi.boundary_bounds.upper(i));
      mu(i) = 2.0 * weights_.boundary(i) * v;
      if (v != 0.0 || bi.boundary_bounds.lower(i) == bi.boundary_bounds.upper(i))
        hessian += (2.0 * weights_.boundary(i)) * jb.row(i).transpose() * jb.row(i);
    }
    base_->boundary_constraints_hessian(zb, mu, hb);
    hessian += hb;
  }
}

void PenaltyOcp::boundary_constraints(const ConstVectorRef& zb, VectorRef b) const {
  if (keep_boundary_) base_->boundary_constraints(zb, b);
}

void PenaltyOcp::boundary_constraints_jacobian(const ConstVectorRef& zb, VectorRef b,
                                               MatrixRef jacobian) const {
  if (keep_boundary_) base_->boundary_constraints_jacobian(zb, b, jacobian);
}

void PenaltyOcp::boundary_constraints_hessian(const ConstVectorRef& zb, const ConstVectorRef& mu,
                                              MatrixRef hessian) const {
  if (keep_boundary_)
    base_->boundary_constraints_hessian(zb, mu, hessian);
  else
    hessian.setZero();
}

}  // namespace updraft
