#include "updraft/core/stagewise.hpp"

#include <stdexcept>

namespace updraft {

StagewiseDynamics::StagewiseDynamics(std::shared_ptr<const Ocp> ocp, int steps, double tf,
                                     Vector p)
    : ocp_(std::move(ocp)), steps_(steps), tf_(tf), p_(std::move(p)) {
  if (!ocp_) throw std::invalid_argument("StagewiseDynamics: null OCP");
  if (steps_ <= 0) throw std::invalid_argument("StagewiseDynamics: steps must be > 0");
  if (!(tf_ > 0.0)) throw std::invalid_argument("StagewiseDynamics: tf must be > 0");
  if (p_.size() != ocp_->dimensions().np)
    throw std::invalid_argument("StagewiseDynamics: p has the wrong size");
  rk4_ = Rk4Integrator(ocp_.get(), steps_);
}

StagewiseDynamics::Workspace StagewiseDynamics::make_workspace() const {
  Workspace ws;
  ws.scratch.resize(ocp_->dimensions());
  ws.hw.resize(rk4_.layout().size, rk4_.layout().size);
  return ws;
}

void StagewiseDynamics::step(int k, const ConstVectorRef& x, const ConstVectorRef& u,
                             VectorRef x_next, double* cost, Workspace& ws) const {
  rk4_.step(k, tf_, x, u, u, u, p_, x_next, cost, ws.scratch);
}

void StagewiseDynamics::linearize(int k, const ConstVectorRef& x, const ConstVectorRef& u,
                                  StageDerivatives& out, Workspace& ws) const {
  const int n = nx(), m = nu();
  const StepLayout& l = rk4_.layout();
  rk4_.step_jacobian(k, tf_, x, u, u, u, p_, ws.step, ws.scratch);
  const Matrix& j = ws.step.jacobian;
  out.x_next = ws.step.x_next;
  out.cost = ws.step.quadrature;
  out.a = j.block(0, l.x, n, n);
  out.b = j.block(0, l.ua, n, m) + j.block(0, l.ub, n, m) + j.block(0, l.uc, n, m);
  out.cost_x = j.block(n, l.x, 1, n).transpose();
  out.cost_u = (j.block(n, l.ua, 1, m) + j.block(n, l.ub, 1, m) + j.block(n, l.uc, 1, m))
                   .transpose();
}

void StagewiseDynamics::hessian(int k, const ConstVectorRef& x, const ConstVectorRef& u,
                                const ConstVectorRef& lambda, double sigma, StageHessian& out,
                                Workspace& ws) const {
  const int n = nx(), m = nu();
  const StepLayout& l = rk4_.layout();
  rk4_.step_hessian(k, tf_, x, u, u, u, p_, lambda, sigma, ws.hw, ws.scratch);
  const Matrix& h = ws.hw;
  const int uo[3] = {l.ua, l.ub, l.uc};
  out.xx = h.block(l.x, l.x, n, n);
  out.ux.setZero(m, n);
  out.uu.setZero(m, m);
  for (int i = 0; i < 3; ++i) {
    out.ux += h.block(uo[i], l.x, m, n);
    for (int j = 0; j < 3; ++j) out.uu += h.block(uo[i], uo[j], m, m);
  }
}

}  // namespace updraft
