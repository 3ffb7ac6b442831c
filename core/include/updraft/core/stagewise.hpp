#pragma once
// The stagewise discrete-time view for Riccati-type solvers: N RK4 steps of fixed length
// h = tf / N with the control held constant over each step,
//     x_{k+1} = F_k(x_k, u_k),      stage cost q_k(x_k, u_k) = RK4 quadrature of L over step k,
// with the static parameters and the final time fixed. Each stage returns its Jacobians
// A = dF/dx, B = dF/du, the cost gradient, and the second derivatives of lambda' F + sigma q.
//
// Thread safety: immutable; one Workspace per thread.

#include <memory>

#include "updraft/core/rk4.hpp"

namespace updraft {

struct StageDerivatives {
  Vector x_next;  // F_k
  double cost = 0.0;
  Matrix a;       // nx x nx
  Matrix b;       // nx x nu
  Vector cost_x;  // nx
  Vector cost_u;  // nu
};

struct StageHessian {
  Matrix xx;  // nx x nx
  Matrix ux;  // nu x nx
  Matrix uu;  // nu x nu
};

class StagewiseDynamics {
 public:
  struct Workspace {
    Rk4Scratch scratch;
    Rk4StepJacobian step;
    Matrix hw;
  };

  // tf and p are held fixed; steps > 0.
  StagewiseDynamics(std::shared_ptr<const Ocp> ocp, int steps, double tf, Vector p);

  int steps() const { return steps_; }
  double step_length() const { return tf_ / steps_; }
  int nx() const { return ocp_->dimensions().nx; }
  int nu() const { return ocp_->dimensions().nu; }
  const Ocp& ocp() const { return *ocp_; }

  Workspace make_workspace() const;

  // x_{k+1} (and the stage cost if cost != nullptr).
  void step(int k, const ConstVectorRef& x, const ConstVectorRef& u, VectorRef x_next,
            double* cost, Workspace& ws) const;
  void linearize(int k, const ConstVectorRef& x, const ConstVectorRef& u, StageDerivatives& out,
                 Workspace& ws) const;
  // Second derivatives of lambda' F_k + sigma q_k.
  void hessian(int k, const ConstVectorRef& x, const ConstVectorRef& u,
               const ConstVectorRef& lambda, double sigma, StageHessian& out,
               Workspace& ws) const;

 private:
  std::shared_ptr<const Ocp> ocp_;
  int steps_;
  double tf_;
  Vector p_;
  Rk4Integrator rk4_;
};

}  // namespace updraft
