#pragma once
// Single shooting: the unknowns v = [x0 (free part), theta, p (free part), tf (if free)] are mapped
// to a trajectory by integrating the dynamics with fixed-step RK4 over N uniform steps, and to
//     objective  J(v) = Phi(zb) + integral L dt            (integral by RK4 quadrature)
//     boundary   b(v) = b(zb),   zb = [x0, xN, u(0), u(tf), p, tf].
// Gradients come from one adjoint (reverse) sweep through the RK4 stages: the gradient of any
// weighted sum w_J J + mu' b costs one forward and one backward pass, independent of size(v).
//
// Path constraints and the state path box are not constraints of this transcription; wrap the OCP
// in a PenaltyOcp (updraft/core/penalty.hpp) to turn them into integrated penalties, or use
// MultipleShooting.
//
// Thread safety: a SingleShooting is immutable; evaluate concurrently with one Workspace per thread.

#include <memory>

#include "updraft/core/rk4.hpp"
#include "updraft/core/transcription.hpp"

namespace updraft {

class SingleShooting {
 public:
  // Preallocated buffers for one evaluation at a time (no allocation inside evaluations).
  struct Workspace {
    Vector x0, theta, p;
    double tf = 0.0;
    Matrix states;                       // nx x (N + 1)
    Vector quadrature;                   // running-cost integral per step
    std::vector<Rk4StepRecord> records;  // per step, filled by gradient evaluations
    Rk4StepRecord adjoint_scratch;
    Rk4Scratch scratch;
    Vector ua, ub, uc;                   // stage controls of the current step
    Vector zb, zb_gradient, b, lambda, row, grad_theta, grad_p;
    Matrix b_jacobian;
  };

  SingleShooting(std::shared_ptr<const Ocp> ocp, ControlParameterization controls, int steps);

  const Ocp& ocp() const { return *ocp_; }
  const std::shared_ptr<const Ocp>& ocp_ptr() const { return ocp_; }
  const ControlParameterization& controls() const { return controls_; }
  int steps() const { return steps_; }
  const ShootingLayout& layout() const { return layout_; }
  int num_variables() const { return layout_.size(); }
  const Bounds& variable_bounds() const { return layout_.bounds(); }

  Workspace make_workspace() const;

  // The trajectory of v: states at every node and the controls in force there.
  Trajectory simulate(const ConstVectorRef& v) const;

  // J(v); b(v) is left in ws.b.
  double objective(const ConstVectorRef& v, Workspace& ws) const;
  // w_J J(v) + mu' b(v) and its gradient with respect to v (one adjoint sweep). Returns the weighted
  // value; ws.b holds b(v).
  double weighted_gradient(const ConstVectorRef& v, double objective_weight,
                           const ConstVectorRef& boundary_weights, VectorRef gradient,
                           Workspace& ws) const;
  // J(v) and its gradient.
  double objective_gradient(const ConstVectorRef& v, VectorRef gradient, Workspace& ws) const;
  // b(v) and its Jacobian (nb x size(v)), one forward pass and nb backward sweeps.
  void boundary_jacobian(const ConstVectorRef& v, VectorRef b, MatrixRef jacobian,
                         Workspace& ws) const;

 private:
  void forward(const ConstVectorRef& v, bool with_jacobians, Workspace& ws) const;
  // Adjoint sweep for the zb-gradient in ws.zb_gradient (after a forward pass with Jacobians).
  void backward(double objective_weight, Workspace& ws, VectorRef gradient) const;

  std::shared_ptr<const Ocp> ocp_;
  ControlParameterization controls_;
  int steps_;
  ShootingLayout layout_;
  Rk4Integrator rk4_;
};

}  // namespace updraft
