#include "updraft/core/rk4.hpp"

#include <stdexcept>

namespace updraft {

namespace {
constexpr double kStageShift[4] = {0.0, 0.5, 0.5, 1.0};  // X_s = x + a_s h k_{s-1}
}

void Rk4Scratch::resize(const OcpDimensions& d) {
  const StepLayout w(d);
  if (nz == d.nz() && m == w.size) return;
  nz = d.nz();
  m = w.size;
  z.resize(nz, 4);
  kval.resize(d.nx, 4);
  lval.resize(4);
  gl.setZero(nz, 4);
  for (int s = 0; s < 4; ++s) {
    jf[s].resize(d.nx, nz);
    jz[s].setZero(d.nx, m);
    jk[s].resize(d.nx, m);
  }
  jl.setZero(4, m);
  hf.resize(nz, nz);
  hl.resize(nz, nz);
  tmp.resize(nz, m);
  xs.resize(d.nx);
  mu.resize(d.nx);
  nu.resize(d.nx);
  g.resize(m);
}

void Rk4StepRecord::resize(const OcpDimensions& d) {
  if (kval.rows() == d.nx && gl.rows() == d.nz()) return;
  for (auto& j : jf) j.resize(d.nx, d.nz());
  kval.resize(d.nx, 4);
  gl.setZero(d.nz(), 4);
  lval.setZero(4);
  zeta.resize(d.nz());
  mu.resize(d.nx);
  nu.resize(d.nx);
}

Rk4Integrator::Rk4Integrator(const Ocp* ocp, int steps)
    : ocp_(ocp), steps_(steps), dims_(ocp->dimensions()), layout_(dims_) {
  if (steps <= 0) throw std::invalid_argument("Rk4Integrator: steps must be > 0");
}

void Rk4Integrator::step(int k, double tf, const ConstVectorRef& x, const ConstVectorRef& ua,
                         const ConstVectorRef& ub, const ConstVectorRef& uc,
                         const ConstVectorRef& p, VectorRef x_next, double* quadrature,
                         Rk4Scratch& s) const {
  s.resize(dims_);
  const int nx = dims_.nx, nu = dims_.nu, np = dims_.np;
  const double h = tf / steps_;
  const double t0 = k * h;
  const bool running = quadrature != nullptr && ocp_->has_running_cost();
  x_next = x;
  double q = 0.0;
  for (int st = 0; st < 4; ++st) {
    const double t = t0 + kNodes[st] * h;
    if (st == 0)
      s.xs = x;
    else
      s.xs = x + (kStageShift[st] * h) * s.kval.col(st - 1);
    const ConstVectorRef& u = st == 0 ? ua : (st == 3 ? uc : ub);
    auto kcol = s.kval.col(st);
    ocp_->dynamics(t, s.xs, u, p, kcol);
    x_next += (kWeights[st] * h) * s.kval.col(st);
    if (running) {
      auto z = s.z.col(st);
      z(0) = t;
      z.segment(1, nx) = s.xs;
      z.segment(1 + nx, nu) = u;
      z.segment(1 + nx + nu, np) = p;
      q += kWeights[st] * h * ocp_->running_cost(z);
    }
  }
  if (quadrature != nullptr) *quadrature = q;
}

void Rk4Integrator::step_record(int k, double tf, const ConstVectorRef& x,
                                const ConstVectorRef& ua, const ConstVectorRef& ub,
                                const ConstVectorRef& uc, const ConstVectorRef& p,
                                VectorRef x_next, double* quadrature, Rk4StepRecord& rec,
                                Rk4Scratch& s) const {
  s.resize(dims_);
  rec.resize(dims_);
  const int nx = dims_.nx, nu = dims_.nu, np = dims_.np;
  const double h = tf / steps_;
  const double t0 = k * h;
  const bool running = ocp_->has_running_cost();
  rec.tf = tf;
  x_next = x;
  double q = 0.0;
  for (int st = 0; st < 4; ++st) {
    auto z = s.z.col(st);
    const ConstVectorRef& u = st == 0 ? ua : (st == 3 ? uc : ub);
    z(0) = t0 + kNodes[st] * h;
    if (st == 0)
      z.segment(1, nx) = x;
    else
      z.segment(1, nx) = x + (kStageShift[st] * h) * rec.kval.col(st - 1);
    z.segment(1 + nx, nu) = u;
    z.segment(1 + nx + nu, np) = p;
    auto kcol = rec.kval.col(st);
    ocp_->dynamics_jacobian(z(0), z.segment(1, nx), u, p, kcol, rec.jf[st]);
    x_next += (kWeights[st] * h) * rec.kval.col(st);
    if (running) {
      auto gcol = rec.gl.col(st);
      rec.lval(st) = ocp_->running_cost_gradient(z, gcol);
      q += kWeights[st] * h * rec.lval(st);
    }
  }
  if (quadrature != nullptr) *quadrature = q;
}

void Rk4Integrator::step_adjoint(int k, const Rk4StepRecord& rec, const ConstVectorRef& lambda,
                                 double lambda_q, VectorRef adjoint,
                                 Rk4StepRecord& sr) const {
  const int nx = dims_.nx, nu = dims_.nu, np = dims_.np;
  const double h = rec.tf / steps_;
  const double dh = 1.0 / steps_;
  const bool running = ocp_->has_running_cost() && lambda_q != 0.0;
  const int u_offset[4] = {layout_.ua, layout_.ub, layout_.ub, layout_.uc};
  adjoint.setZero();
  adjoint.segment(layout_.x, nx) = lambda;
  double gtf = 0.0;
  for (int st = 0; st < 4; ++st) {
    gtf += dh * kWeights[st] * lambda.dot(rec.kval.col(st));
    if (running) gtf += dh * kWeights[st] * lambda_q * rec.lval(st);
  }
  Vector& mu = sr.mu;
  Vector& zeta = sr.zeta;
  mu = (h * kWeights[3]) * lambda;
  for (int st = 3; st >= 0; --st) {
    zeta.noalias() = rec.jf[st].transpose() * mu;
    if (running) zeta += (lambda_q * h * kWeights[st]) * rec.gl.col(st);
    gtf += zeta(0) * (k + kNodes[st]) * dh;
    adjoint.segment(layout_.x, nx) += zeta.segment(1, nx);
    adjoint.segment(u_offset[st], nu) += zeta.segment(1 + nx, nu);
    adjoint.segment(layout_.p, np) += zeta.segment(1 + nx + nu, np);
    if (st == 0) break;
    const double a = kStageShift[st];
    gtf += a * dh * zeta.segment(1, nx).dot(rec.kval.col(st - 1));
    mu = (h * kWeights[st - 1]) * lambda + (a * h) * zeta.segment(1, nx);
  }
  adjoint(layout_.tf) = gtf;
}

void Rk4Integrator::forward_stages(int k, double tf, const ConstVectorRef& x,
                                   const ConstVectorRef& ua, const ConstVectorRef& ub,
                                   const ConstVectorRef& uc, const ConstVectorRef& p,
                                   bool second_order, Rk4Scratch& s) const {
  s.resize(dims_);
  const int nx = dims_.nx, nu = dims_.nu, np = dims_.np;
  const double h = tf / steps_;
  const double dh = 1.0 / steps_;  // dh / dtf
  const double t0 = k * h;
  const bool running = ocp_->has_running_cost();
  const int u_offset[4] = {layout_.ua, layout_.ub, layout_.ub, layout_.uc};
  for (int st = 0; st < 4; ++st) {
    const double t = t0 + kNodes[st] * h;
    auto z = s.z.col(st);
    const ConstVectorRef& u = st == 0 ? ua : (st == 3 ? uc : ub);
    z(0) = t;
    if (st == 0)
      z.segment(1, nx) = x;
    else
      z.segment(1, nx) = x + (kStageShift[st] * h) * s.kval.col(st - 1);
    z.segment(1 + nx, nu) = u;
    z.segment(1 + nx + nu, np) = p;

    auto kcol = s.kval.col(st);
    ocp_->dynamics_jacobian(t, z.segment(1, nx), u, p, kcol, s.jf[st]);

    // Total derivatives with respect to w of the stage slope (jk) and running cost (jl), from the
    // structure of dz_s/dw: dt/dtf, the identity in x, u_s and p, and for s > 0 the chain through
    // X_s = x + a_s h k_{s-1}.
    const Matrix& jf = s.jf[st];
    Matrix& jk = s.jk[st];
    const double a = kStageShift[st];
    const double dt_dtf = (k + kNodes[st]) * dh;
    if (st == 0) {
      jk.setZero();
    } else {
      jk.noalias() = (a * h) * (jf.middleCols(1, nx) * s.jk[st - 1]);
      jk.col(layout_.tf).noalias() += (a * dh) * (jf.middleCols(1, nx) * s.kval.col(st - 1));
    }
    jk.middleCols(layout_.x, nx) += jf.middleCols(1, nx);
    jk.middleCols(u_offset[st], nu) += jf.middleCols(1 + nx, nu);
    jk.middleCols(layout_.p, np) += jf.middleCols(1 + nx + nu, np);
    jk.col(layout_.tf) += dt_dtf * jf.col(0);
    if (running) {
      auto gcol = s.gl.col(st);
      s.lval(st) = ocp_->running_cost_gradient(z, gcol);
      auto jl = s.jl.row(st);
      if (st == 0) {
        jl.setZero();
      } else {
        jl.noalias() = (a * h) * gcol.segment(1, nx).transpose().lazyProduct(s.jk[st - 1]);
        jl(layout_.tf) += a * dh * gcol.segment(1, nx).dot(s.kval.col(st - 1));
      }
      jl.segment(layout_.x, nx) += gcol.segment(1, nx).transpose();
      jl.segment(u_offset[st], nu) += gcol.segment(1 + nx, nu).transpose();
      jl.segment(layout_.p, np) += gcol.segment(1 + nx + nu, np).transpose();
      jl(layout_.tf) += dt_dtf * gcol(0);
    } else {
      s.lval(st) = 0.0;
    }
    if (!second_order) continue;

    // The dense part of dz_s/dw, which the Hessian's congruence needs: for s > 0 the chain
    // d(a_s h k_{s-1})/dw in the X_s rows (dz_s/dw is otherwise a selection).
    if (st > 0) {
      Matrix& dxs = s.jz[st];
      dxs.noalias() = (a * h) * s.jk[st - 1];
      dxs.col(layout_.tf) += (a * dh) * s.kval.col(st - 1);
    }
  }
}

void Rk4Integrator::step_jacobian(int k, double tf, const ConstVectorRef& x,
                                  const ConstVectorRef& ua, const ConstVectorRef& ub,
                                  const ConstVectorRef& uc, const ConstVectorRef& p,
                                  Rk4StepJacobian& out, Rk4Scratch& s) const {
  forward_stages(k, tf, x, ua, ub, uc, p, false, s);
  assemble_jacobian(tf, x, s, out);
}

void Rk4Integrator::assemble_jacobian(double tf, const ConstVectorRef& x, const Rk4Scratch& s,
                                      Rk4StepJacobian& out) const {
  const int nx = dims_.nx;
  const double h = tf / steps_;
  const double dh = 1.0 / steps_;
  out.x_next.resize(nx);
  out.jacobian.setZero(nx + 1, layout_.size);
  out.x_next = x;
  out.quadrature = 0.0;
  out.jacobian.block(0, layout_.x, nx, nx).setIdentity();
  for (int st = 0; st < 4; ++st) {
    const double b = kWeights[st];
    out.x_next += (b * h) * s.kval.col(st);
    out.jacobian.topRows(nx).noalias() += (b * h) * s.jk[st];
    out.jacobian.block(0, layout_.tf, nx, 1) += (b * dh) * s.kval.col(st);
    out.quadrature += b * h * s.lval(st);
    out.jacobian.row(nx) += (b * h) * s.jl.row(st);
    out.jacobian(nx, layout_.tf) += b * dh * s.lval(st);
  }
}

void Rk4Integrator::step_hessian(int k, double tf, const ConstVectorRef& x,
                                 const ConstVectorRef& ua, const ConstVectorRef& ub,
                                 const ConstVectorRef& uc, const ConstVectorRef& p,
                                 const ConstVectorRef& lambda, double lambda_q,
                                 MatrixRef hessian, Rk4Scratch& s,
                                 Rk4StepJacobian* jacobian) const {
  forward_stages(k, tf, x, ua, ub, uc, p, true, s);
  if (jacobian != nullptr) assemble_jacobian(tf, x, s, *jacobian);
  const int nx = dims_.nx, nu = dims_.nu, np = dims_.np;
  const double h = tf / steps_;
  const double dh = 1.0 / steps_;
  const int itf = layout_.tf;
  const bool running = ocp_->has_running_cost() && lambda_q != 0.0;
  const int u_offset[4] = {layout_.ua, layout_.ub, layout_.ub, layout_.uc};
  hessian.setZero();

  // Cross terms of the products h * k_s in x_next and h * L_s in q.
  s.g.setZero();
  for (int st = 0; st < 4; ++st) {
    s.g.noalias() += kWeights[st] * (s.jk[st].transpose() * lambda);
    if (running) s.g += (kWeights[st] * lambda_q) * s.jl.row(st).transpose();
  }
  hessian.col(itf) += dh * s.g;
  hessian.row(itf) += dh * s.g.transpose();

  // Reverse sweep over the stages: mu = adjoint of k_s, nu = adjoint of X_s.
  s.mu = (h * kWeights[3]) * lambda;
  for (int st = 3; st >= 0; --st) {
    const double omega = lambda_q * h * kWeights[st];  // adjoint of L_s
    const auto z = s.z.col(st);
    const ConstVectorRef& u = st == 0 ? ua : (st == 3 ? uc : ub);
    ocp_->dynamics_hessian(z(0), z.segment(1, nx), u, p, s.mu, s.hf);
    if (running) {
      ocp_->running_cost_hessian(z, s.hl);
      s.hf += omega * s.hl;
    }
    // hessian += J' hf J with J = dz_s/dw = selection + [0; D; 0; 0] (D = s.jz[st], s > 0).
    const double dt_dtf = (k + kNodes[st]) * dh;
    s.tmp.setZero();
    s.tmp.col(itf) += dt_dtf * s.hf.col(0);
    s.tmp.middleCols(layout_.x, nx) += s.hf.middleCols(1, nx);
    s.tmp.middleCols(u_offset[st], nu) += s.hf.middleCols(1 + nx, nu);
    s.tmp.middleCols(layout_.p, np) += s.hf.middleCols(1 + nx + nu, np);
    if (st > 0) s.tmp.noalias() += s.hf.middleCols(1, nx) * s.jz[st];
    hessian.row(itf) += dt_dtf * s.tmp.row(0);
    hessian.middleRows(layout_.x, nx) += s.tmp.middleRows(1, nx);
    hessian.middleRows(u_offset[st], nu) += s.tmp.middleRows(1 + nx, nu);
    hessian.middleRows(layout_.p, np) += s.tmp.middleRows(1 + nx + nu, np);
    if (st > 0) hessian.noalias() += s.jz[st].transpose() * s.tmp.middleRows(1, nx);
    if (st == 0) break;
    // Adjoint of X_s, then of k_{s-1} (which enters X_s = x + a_s h k_{s-1} and x_next).
    s.nu.noalias() = s.jf[st].middleCols(1, nx).transpose() * s.mu;
    if (running) s.nu += omega * s.gl.col(st).segment(1, nx);
    const double a = kStageShift[st];
    s.g.noalias() = s.jk[st - 1].transpose() * s.nu;
    hessian.col(itf) += (a * dh) * s.g;
    hessian.row(itf) += (a * dh) * s.g.transpose();
    s.mu = (h * kWeights[st - 1]) * lambda + (a * h) * s.nu;
  }
}

}  // namespace updraft
