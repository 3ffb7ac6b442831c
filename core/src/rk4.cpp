#include "updraft/core/rk4.hpp"

#include <stdexcept>

namespace updraft {

namespace {
constexpr double kStageShift[4] = {0.0, 0.5, 0.5, 1.0};  // X_s = x + a_s h k_{s-1}

// Views of the scratch matrices with the sizes of Rk4Integrator's *_t bodies known at compile
// time (all Eigen::Dynamic: any OCP).
template <int NX, int NU, int NP>
struct Sizes {
  static constexpr bool kFixed = NX != Eigen::Dynamic;
  static constexpr int kZ = kFixed ? 1 + NX + NU + NP : Eigen::Dynamic;  // stage point z
  static constexpr int kM = kFixed ? NX + 3 * NU + NP + 1 : Eigen::Dynamic;  // step variables w
  static constexpr int kX1 = kFixed ? NX + 1 : Eigen::Dynamic;
  template <int R, int C>
  using Mat = Eigen::Map<Eigen::Matrix<double, R, C>>;
  template <int R, int C>
  using ConstMat = Eigen::Map<const Eigen::Matrix<double, R, C>>;
  using VecX = Mat<NX, 1>;
  using ConstVecX = ConstMat<NX, 1>;
  using VecZ = Mat<kZ, 1>;
  using VecM = Mat<kM, 1>;
  using MatX4 = Mat<NX, 4>;
  using ConstMatX4 = ConstMat<NX, 4>;
  using ConstMatXZ = ConstMat<NX, kZ>;
  using MatXM = Mat<NX, kM>;
  using ConstMatXM = ConstMat<NX, kM>;
  using MatX1M = Mat<kX1, kM>;
  using MatZZ = ConstMat<kZ, kZ>;
  using MatZM = Mat<kZ, kM>;
  using MatMMStrided = Eigen::Map<Eigen::Matrix<double, kM, kM>, 0, Eigen::OuterStride<>>;
};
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

Rk4Integrator::Rk4Integrator(const Ocp* ocp, int steps, Rk4Kernels kernels)
    : ocp_(ocp), steps_(steps), dims_(ocp->dimensions()), layout_(dims_) {
  if (steps <= 0) throw std::invalid_argument("Rk4Integrator: steps must be > 0");
  glider_sizes_ = kernels == Rk4Kernels::kFixedSizeWhereAvailable && dims_.nx == 6 &&
                  dims_.nu == 2 && dims_.np == 0;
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
  if (glider_sizes_)
    step_adjoint_t<6, 2, 0>(k, rec, lambda, lambda_q, adjoint, sr);
  else
    step_adjoint_t<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>(k, rec, lambda, lambda_q,
                                                                   adjoint, sr);
}

template <int NX, int NU, int NP>
void Rk4Integrator::step_adjoint_t(int k, const Rk4StepRecord& rec, const ConstVectorRef& lambda,
                                   double lambda_q, VectorRef adjoint,
                                   Rk4StepRecord& sr) const {
  using S = Sizes<NX, NU, NP>;
  const int nx = dims_.nx, nu = dims_.nu, np = dims_.np, nz = dims_.nz();
  const double h = rec.tf / steps_;
  const double dh = 1.0 / steps_;
  const bool running = ocp_->has_running_cost() && lambda_q != 0.0;
  const int u_offset[4] = {layout_.ua, layout_.ub, layout_.ub, layout_.uc};
  const typename S::ConstVecX lam(lambda.data(), nx);
  const typename S::ConstMatX4 kval(rec.kval.data(), nx, 4);
  adjoint.setZero();
  adjoint.template segment<NX>(layout_.x, nx) = lam;
  double gtf = 0.0;
  for (int st = 0; st < 4; ++st) {
    gtf += dh * kWeights[st] * lam.dot(kval.col(st));
    if (running) gtf += dh * kWeights[st] * lambda_q * rec.lval(st);
  }
  sr.mu.resize(nx);  // no-ops once sized
  sr.zeta.resize(nz);
  typename S::VecX mu(sr.mu.data(), nx);
  typename S::VecZ zeta(sr.zeta.data(), nz);
  mu = (h * kWeights[3]) * lam;
  for (int st = 3; st >= 0; --st) {
    const typename S::ConstMatXZ jf(rec.jf[st].data(), nx, nz);
    zeta.noalias() = jf.transpose() * mu;
    if (running) zeta += (lambda_q * h * kWeights[st]) * rec.gl.col(st);
    gtf += zeta(0) * (k + kNodes[st]) * dh;
    adjoint.template segment<NX>(layout_.x, nx) += zeta.template segment<NX>(1, nx);
    adjoint.template segment<NU>(u_offset[st], nu) += zeta.template segment<NU>(1 + nx, nu);
    adjoint.template segment<NP>(layout_.p, np) += zeta.template segment<NP>(1 + nx + nu, np);
    if (st == 0) break;
    const double a = kStageShift[st];
    gtf += a * dh * zeta.template segment<NX>(1, nx).dot(kval.col(st - 1));
    mu = (h * kWeights[st - 1]) * lam + (a * h) * zeta.template segment<NX>(1, nx);
  }
  adjoint(layout_.tf) = gtf;
}

void Rk4Integrator::forward_stages(int k, double tf, const ConstVectorRef& x,
                                   const ConstVectorRef& ua, const ConstVectorRef& ub,
                                   const ConstVectorRef& uc, const ConstVectorRef& p,
                                   bool second_order, Rk4Scratch& s) const {
  if (glider_sizes_)
    forward_stages_t<6, 2, 0>(k, tf, x, ua, ub, uc, p, second_order, s);
  else
    forward_stages_t<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>(k, tf, x, ua, ub, uc, p,
                                                                     second_order, s);
}

template <int NX, int NU, int NP>
void Rk4Integrator::forward_stages_t(int k, double tf, const ConstVectorRef& x,
                                     const ConstVectorRef& ua, const ConstVectorRef& ub,
                                     const ConstVectorRef& uc, const ConstVectorRef& p,
                                     bool second_order, Rk4Scratch& s) const {
  using S = Sizes<NX, NU, NP>;
  s.resize(dims_);
  const int nx = dims_.nx, nu = dims_.nu, np = dims_.np, nz = dims_.nz(), m = layout_.size;
  const double h = tf / steps_;
  const double dh = 1.0 / steps_;  // dh / dtf
  const double t0 = k * h;
  const bool running = ocp_->has_running_cost();
  const int u_offset[4] = {layout_.ua, layout_.ub, layout_.ub, layout_.uc};
  const typename S::MatX4 kval(s.kval.data(), nx, 4);
  for (int st = 0; st < 4; ++st) {
    const double t = t0 + kNodes[st] * h;
    auto z = s.z.col(st);
    const ConstVectorRef& u = st == 0 ? ua : (st == 3 ? uc : ub);
    z(0) = t;
    if (st == 0)
      z.template segment<NX>(1, nx) = x;
    else
      z.template segment<NX>(1, nx) = x + (kStageShift[st] * h) * kval.col(st - 1);
    z.template segment<NU>(1 + nx, nu) = u;
    z.template segment<NP>(1 + nx + nu, np) = p;

    auto kcol = s.kval.col(st);
    ocp_->dynamics_jacobian(t, z.segment(1, nx), u, p, kcol, s.jf[st]);

    // Total derivatives with respect to w of the stage slope (jk) and running cost (jl), from the
    // structure of dz_s/dw: dt/dtf, the identity in x, u_s and p, and for s > 0 the chain through
    // X_s = x + a_s h k_{s-1}.
    const typename S::ConstMatXZ jf(s.jf[st].data(), nx, nz);
    typename S::MatXM jk(s.jk[st].data(), nx, m);
    const double a = kStageShift[st];
    const double dt_dtf = (k + kNodes[st]) * dh;
    if (st == 0) {
      jk.setZero();
    } else {
      const typename S::ConstMatXM jk_prev(s.jk[st - 1].data(), nx, m);
      jk.noalias() = (a * h) * (jf.template middleCols<NX>(1, nx) * jk_prev);
      jk.col(layout_.tf).noalias() +=
          (a * dh) * (jf.template middleCols<NX>(1, nx) * kval.col(st - 1));
    }
    jk.template middleCols<NX>(layout_.x, nx) += jf.template middleCols<NX>(1, nx);
    jk.template middleCols<NU>(u_offset[st], nu) += jf.template middleCols<NU>(1 + nx, nu);
    jk.template middleCols<NP>(layout_.p, np) += jf.template middleCols<NP>(1 + nx + nu, np);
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
      typename S::MatXM dxs(s.jz[st].data(), nx, m);
      dxs.noalias() = (a * h) * typename S::ConstMatXM(s.jk[st - 1].data(), nx, m);
      dxs.col(layout_.tf) += (a * dh) * kval.col(st - 1);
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
  if (glider_sizes_)
    assemble_jacobian_t<6, 2, 0>(tf, x, s, out);
  else
    assemble_jacobian_t<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>(tf, x, s, out);
}

template <int NX, int NU, int NP>
void Rk4Integrator::assemble_jacobian_t(double tf, const ConstVectorRef& x, const Rk4Scratch& s,
                                        Rk4StepJacobian& out) const {
  using S = Sizes<NX, NU, NP>;
  const int nx = dims_.nx, m = layout_.size;
  const double h = tf / steps_;
  const double dh = 1.0 / steps_;
  out.x_next.resize(nx);
  out.jacobian.setZero(nx + 1, m);
  out.x_next = x;
  out.quadrature = 0.0;
  typename S::MatX1M jac(out.jacobian.data(), nx + 1, m);
  jac.template block<NX, NX>(0, layout_.x, nx, nx).setIdentity();
  const typename S::ConstMatX4 kval(s.kval.data(), nx, 4);
  for (int st = 0; st < 4; ++st) {
    const double b = kWeights[st];
    out.x_next += (b * h) * kval.col(st);
    jac.template topRows<NX>(nx).noalias() +=
        (b * h) * typename S::ConstMatXM(s.jk[st].data(), nx, m);
    jac.col(layout_.tf).template head<NX>(nx) += (b * dh) * kval.col(st);
    out.quadrature += b * h * s.lval(st);
    jac.row(nx) += (b * h) * s.jl.row(st);
    jac(nx, layout_.tf) += b * dh * s.lval(st);
  }
}

void Rk4Integrator::step_hessian(int k, double tf, const ConstVectorRef& x,
                                 const ConstVectorRef& ua, const ConstVectorRef& ub,
                                 const ConstVectorRef& uc, const ConstVectorRef& p,
                                 const ConstVectorRef& lambda, double lambda_q,
                                 MatrixRef hessian, Rk4Scratch& s,
                                 Rk4StepJacobian* jacobian,
                                 const Matrix* stage_lambda) const {
  forward_stages(k, tf, x, ua, ub, uc, p, true, s);
  if (jacobian != nullptr) assemble_jacobian(tf, x, s, *jacobian);
  if (glider_sizes_)
    step_hessian_t<6, 2, 0>(stage_lambda, k, tf, ua, ub, uc, p, lambda, lambda_q, hessian, s);
  else
    step_hessian_t<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>(
        stage_lambda, k, tf, ua, ub, uc, p, lambda, lambda_q, hessian, s);
}

void Rk4Integrator::stage_state(double tf, const ConstVectorRef& x, int stage,
                                const Rk4Scratch& s, VectorRef xs) const {
  xs = x + (kStageShift[stage] * tf / steps_) * s.kval.col(stage - 1);
}

void Rk4Integrator::stage_state_jacobian(double tf, int stage, const Rk4Scratch& s,
                                         MatrixRef jacobian) const {
  const int nx = dims_.nx, m = layout_.size;
  const double a = kStageShift[stage];
  jacobian = (a * tf / steps_) * Eigen::Map<const Matrix>(s.jk[stage - 1].data(), nx, m);
  jacobian.col(layout_.tf) += (a / steps_) * s.kval.col(stage - 1);
  jacobian.middleCols(layout_.x, nx) += Matrix::Identity(nx, nx);
}

template <int NX, int NU, int NP>
void Rk4Integrator::step_hessian_t(const Matrix* stage_lambda, int k, double tf,
                                   const ConstVectorRef& ua, const ConstVectorRef& ub,
                                   const ConstVectorRef& uc,
                                   const ConstVectorRef& p, const ConstVectorRef& lambda,
                                   double lambda_q, MatrixRef hessian, Rk4Scratch& s) const {
  using S = Sizes<NX, NU, NP>;
  const int nx = dims_.nx, nu = dims_.nu, np = dims_.np, nz = dims_.nz(), m = layout_.size;
  const double h = tf / steps_;
  const double dh = 1.0 / steps_;
  const int itf = layout_.tf;
  const bool running = ocp_->has_running_cost() && lambda_q != 0.0;
  const int u_offset[4] = {layout_.ua, layout_.ub, layout_.ub, layout_.uc};
  typename S::MatMMStrided hess(hessian.data(), m, m, Eigen::OuterStride<>(hessian.outerStride()));
  hess.setZero();
  const typename S::ConstVecX lam(lambda.data(), nx);
  typename S::VecM g(s.g.data(), m);
  typename S::VecX mu(s.mu.data(), nx), nu_x(s.nu.data(), nx);
  const typename S::MatZZ hf(s.hf.data(), nz, nz);
  typename S::MatZM tmp(s.tmp.data(), nz, m);

  // The weight of h k_s in the output: b_s lambda in x_next, plus a_{s+1} stage_lambda_{s+1} in
  // the stage state X_{s+1} = x + a_{s+1} h k_s.
  // (s.xs is free during the reverse sweep: the stage points live in s.z.)
  auto weight = [&](int st) -> const Vector& {
    s.xs = kWeights[st] * lambda;
    if (stage_lambda != nullptr && st < 3) s.xs += kStageShift[st + 1] * stage_lambda->col(st);
    return s.xs;
  };
  // Cross terms of the products h * k_s in x_next and h * L_s in q.
  g.setZero();
  for (int st = 0; st < 4; ++st) {
    if (stage_lambda == nullptr)
      g.noalias() +=
          kWeights[st] * (typename S::ConstMatXM(s.jk[st].data(), nx, m).transpose() * lam);
    else
      g.noalias() += typename S::ConstMatXM(s.jk[st].data(), nx, m).transpose() * weight(st);
    if (running) g += (kWeights[st] * lambda_q) * s.jl.row(st).transpose();
  }
  hess.col(itf) += dh * g;
  hess.row(itf) += dh * g.transpose();

  // Reverse sweep over the stages: mu = adjoint of k_s, nu = adjoint of X_s.
  if (stage_lambda == nullptr)
    mu = (h * kWeights[3]) * lam;
  else
    mu = h * weight(3);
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
    tmp.setZero();
    tmp.col(itf) += dt_dtf * hf.col(0);
    tmp.template middleCols<NX>(layout_.x, nx) += hf.template middleCols<NX>(1, nx);
    tmp.template middleCols<NU>(u_offset[st], nu) += hf.template middleCols<NU>(1 + nx, nu);
    tmp.template middleCols<NP>(layout_.p, np) += hf.template middleCols<NP>(1 + nx + nu, np);
    const typename S::ConstMatXM jz(s.jz[st].data(), nx, m);
    if (st > 0) tmp.noalias() += hf.template middleCols<NX>(1, nx) * jz;
    hess.row(itf) += dt_dtf * tmp.row(0);
    hess.template middleRows<NX>(layout_.x, nx) += tmp.template middleRows<NX>(1, nx);
    hess.template middleRows<NU>(u_offset[st], nu) += tmp.template middleRows<NU>(1 + nx, nu);
    hess.template middleRows<NP>(layout_.p, np) += tmp.template middleRows<NP>(1 + nx + nu, np);
    if (st > 0) hess.noalias() += jz.transpose() * tmp.template middleRows<NX>(1, nx);
    if (st == 0) break;
    // Adjoint of X_s, then of k_{s-1} (which enters X_s = x + a_s h k_{s-1} and x_next).
    const typename S::ConstMatXZ jf(s.jf[st].data(), nx, nz);
    nu_x.noalias() = jf.template middleCols<NX>(1, nx).transpose() * mu;
    if (running) nu_x += omega * s.gl.col(st).segment(1, nx);
    const double a = kStageShift[st];
    g.noalias() = typename S::ConstMatXM(s.jk[st - 1].data(), nx, m).transpose() * nu_x;
    hess.col(itf) += (a * dh) * g;
    hess.row(itf) += (a * dh) * g.transpose();
    if (stage_lambda == nullptr)
      mu = (h * kWeights[st - 1]) * lam + (a * h) * nu_x;
    else
      mu = h * weight(st - 1) + (a * h) * nu_x;
  }
}

}  // namespace updraft
