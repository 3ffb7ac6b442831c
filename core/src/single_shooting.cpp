#include "updraft/core/single_shooting.hpp"

#include <stdexcept>

namespace updraft {

SingleShooting::SingleShooting(std::shared_ptr<const Ocp> ocp, ControlParameterization controls,
                               int steps)
    : ocp_(std::move(ocp)), controls_(std::move(controls)), steps_(steps) {
  if (!ocp_) throw std::invalid_argument("SingleShooting: null OCP");
  if (steps_ <= 0) throw std::invalid_argument("SingleShooting: steps must be > 0");
  layout_ = ShootingLayout(*ocp_, controls_);
  rk4_ = Rk4Integrator(ocp_.get(), steps_);
}

SingleShooting::Workspace SingleShooting::make_workspace() const {
  const auto& d = ocp_->dimensions();
  Workspace ws;
  ws.x0.resize(d.nx);
  ws.theta.resize(controls_.num_parameters());
  ws.p.resize(d.np);
  ws.states.resize(d.nx, steps_ + 1);
  ws.quadrature.resize(steps_);
  ws.records.resize(steps_);
  for (auto& r : ws.records) r.resize(d);
  ws.adjoint_scratch.resize(d);
  ws.scratch.resize(d);
  ws.ua.resize(d.nu);
  ws.ub.resize(d.nu);
  ws.uc.resize(d.nu);
  ws.zb.resize(d.nzb());
  ws.zb_gradient.resize(d.nzb());
  ws.b.resize(d.nb);
  ws.lambda.resize(d.nx);
  ws.row.resize(rk4_.layout().size);
  ws.grad_theta.resize(controls_.num_parameters());
  ws.grad_p.resize(d.np);
  ws.b_jacobian.resize(d.nb, d.nzb());
  return ws;
}

void SingleShooting::forward(const ConstVectorRef& v, bool with_jacobians, Workspace& ws) const {
  if (v.size() != layout_.size())
    throw std::invalid_argument("SingleShooting: decision vector has size " +
                                std::to_string(v.size()) + ", expected " +
                                std::to_string(layout_.size()));
  const auto& d = ocp_->dimensions();
  layout_.unpack(v, ws.x0, ws.theta, ws.p, ws.tf);
  const double tf = ws.tf;
  const double n = steps_;
  ws.states.col(0) = ws.x0;
  for (int k = 0; k < steps_; ++k) {
    const double tau_mid = (k + 0.5) / n;
    controls_.evaluate(ws.theta, tf, k / n, tau_mid, ws.ua);
    controls_.evaluate(ws.theta, tf, tau_mid, tau_mid, ws.ub);
    controls_.evaluate(ws.theta, tf, (k + 1) / n, tau_mid, ws.uc);
    if (with_jacobians) {
      rk4_.step_record(k, tf, ws.states.col(k), ws.ua, ws.ub, ws.uc, ws.p, ws.states.col(k + 1),
                       &ws.quadrature(k), ws.records[k], ws.scratch);
    } else {
      rk4_.step(k, tf, ws.states.col(k), ws.ua, ws.ub, ws.uc, ws.p, ws.states.col(k + 1),
                &ws.quadrature(k), ws.scratch);
    }
  }
  const BoundaryLayout bl(d);
  ws.zb.segment(bl.x0, d.nx) = ws.x0;
  ws.zb.segment(bl.xf, d.nx) = ws.states.col(steps_);
  controls_.evaluate(ws.theta, tf, 0.0, 0.5 / n, ws.ua);
  controls_.evaluate(ws.theta, tf, 1.0, (n - 0.5) / n, ws.uc);
  ws.zb.segment(bl.u0, d.nu) = ws.ua;
  ws.zb.segment(bl.uf, d.nu) = ws.uc;
  ws.zb.segment(bl.p, d.np) = ws.p;
  ws.zb(bl.tf) = tf;
}

Trajectory SingleShooting::simulate(const ConstVectorRef& v) const {
  Workspace ws = make_workspace();
  forward(v, false, ws);
  const auto& d = ocp_->dimensions();
  Trajectory tr;
  tr.tf = ws.tf;
  tr.p = ws.p;
  tr.t.resize(steps_ + 1);
  tr.x = ws.states.transpose();
  tr.u.resize(steps_ + 1, d.nu);
  const double n = steps_;
  Vector u(d.nu);
  for (int k = 0; k <= steps_; ++k) {
    tr.t(k) = ws.tf * k / n;
    if (k < steps_)
      controls_.evaluate(ws.theta, ws.tf, k / n, (k + 0.5) / n, u);
    else
      controls_.evaluate(ws.theta, ws.tf, 1.0, (n - 0.5) / n, u);
    tr.u.row(k) = u.transpose();
  }
  tr.running_cost = ws.quadrature.sum();
  return tr;
}

double SingleShooting::objective(const ConstVectorRef& v, Workspace& ws) const {
  forward(v, false, ws);
  ocp_->boundary_constraints(ws.zb, ws.b);
  return ocp_->boundary_cost(ws.zb) + ws.quadrature.sum();
}

void SingleShooting::backward(double objective_weight, Workspace& ws, VectorRef gradient) const {
  const auto& d = ocp_->dimensions();
  const StepLayout& sl = rk4_.layout();
  const BoundaryLayout bl(d);
  const double tf = ws.tf;
  const double n = steps_;
  ws.grad_theta.setZero();
  ws.grad_p = ws.zb_gradient.segment(bl.p, d.np);
  double grad_tf = ws.zb_gradient(bl.tf);
  ws.lambda = ws.zb_gradient.segment(bl.xf, d.nx);

  BasisTerm terms[ControlParameterization::kMaxTermsPerChannel];
  auto chain_controls = [&](const auto& gu, double tau, double tau_mid) {
    for (int c = 0; c < d.nu; ++c) {
      const double g = gu(c);
      if (g == 0.0) continue;
      const int nt = controls_.basis(c, tau, tau_mid, terms);
      for (int i = 0; i < nt; ++i) {
        ws.grad_theta(terms[i].index) += g * (terms[i].a + terms[i].b * tf);
        grad_tf += g * terms[i].b * ws.theta(terms[i].index);
      }
    }
  };

  for (int k = steps_ - 1; k >= 0; --k) {
    rk4_.step_adjoint(k, ws.records[k], ws.lambda, objective_weight, ws.row, ws.adjoint_scratch);
    const double tau_mid = (k + 0.5) / n;
    chain_controls(ws.row.segment(sl.ua, d.nu), k / n, tau_mid);
    chain_controls(ws.row.segment(sl.ub, d.nu), tau_mid, tau_mid);
    chain_controls(ws.row.segment(sl.uc, d.nu), (k + 1) / n, tau_mid);
    ws.grad_p += ws.row.segment(sl.p, d.np);
    grad_tf += ws.row(sl.tf);
    ws.lambda = ws.row.segment(sl.x, d.nx);
  }
  ws.lambda += ws.zb_gradient.segment(bl.x0, d.nx);
  chain_controls(ws.zb_gradient.segment(bl.u0, d.nu), 0.0, 0.5 / n);
  chain_controls(ws.zb_gradient.segment(bl.uf, d.nu), 1.0, (n - 0.5) / n);

  const auto& fx = layout_.free_initial_states();
  for (int i = 0; i < static_cast<int>(fx.size()); ++i) gradient(i) = ws.lambda(fx[i]);
  gradient.segment(layout_.theta_offset(), layout_.num_theta()) = ws.grad_theta;
  const auto& fp = layout_.free_parameters();
  for (int i = 0; i < static_cast<int>(fp.size()); ++i)
    gradient(layout_.p_offset() + i) = ws.grad_p(fp[i]);
  if (layout_.tf_free()) gradient(layout_.tf_index()) = grad_tf;
}

double SingleShooting::weighted_gradient(const ConstVectorRef& v, double objective_weight,
                                         const ConstVectorRef& boundary_weights,
                                         VectorRef gradient, Workspace& ws) const {
  const auto& d = ocp_->dimensions();
  if (boundary_weights.size() != d.nb)
    throw std::invalid_argument("SingleShooting: boundary weights must have size nb");
  forward(v, true, ws);
  double value = 0.0;
  ws.zb_gradient.setZero();
  if (objective_weight != 0.0) {
    const double phi = ocp_->boundary_cost_gradient(ws.zb, ws.zb_gradient);
    ws.zb_gradient *= objective_weight;
    value += objective_weight * (phi + ws.quadrature.sum());
  }
  if (d.nb > 0) {
    ocp_->boundary_constraints_jacobian(ws.zb, ws.b, ws.b_jacobian);
    ws.zb_gradient.noalias() += ws.b_jacobian.transpose() * boundary_weights;
    value += boundary_weights.dot(ws.b);
  }
  backward(objective_weight, ws, gradient);
  return value;
}

double SingleShooting::objective_gradient(const ConstVectorRef& v, VectorRef gradient,
                                          Workspace& ws) const {
  const Vector none = Vector::Zero(ocp_->dimensions().nb);
  return weighted_gradient(v, 1.0, none, gradient, ws);
}

void SingleShooting::boundary_jacobian(const ConstVectorRef& v, VectorRef b, MatrixRef jacobian,
                                       Workspace& ws) const {
  const auto& d = ocp_->dimensions();
  forward(v, true, ws);
  ocp_->boundary_constraints_jacobian(ws.zb, ws.b, ws.b_jacobian);
  b = ws.b;
  Vector row(layout_.size());
  for (int i = 0; i < d.nb; ++i) {
    ws.zb_gradient = ws.b_jacobian.row(i).transpose();
    backward(0.0, ws, row);
    jacobian.row(i) = row.transpose();
  }
}

}  // namespace updraft
