#pragma once
// PenaltyOcp: the exterior quadratic-penalty form of an OCP, for solvers that handle only box
// bounds on their unknowns (PSO, projected-gradient direct shooting). With viol(v, [lo, hi]) =
// max(lo - v, 0) + max(v - hi, 0), it minimizes
//     Phi(zb) + sum_j wb_j viol(b_j, [bl_j, bu_j])^2
//   + integral [ L + sum_i wx_i viol(x_i, state box)^2 + sum_i wc_i viol(c_i, [cl_i, cu_i])^2 ] dt
// The integrated terms are the seed's "extra state integrating the squared violation", evaluated by
// the same RK4 quadrature as L. The result has no boundary or path constraints and no state path
// box; initial-state, control, parameter and final-time bounds are kept. Penalties are C1 (their
// second derivatives jump where a constraint becomes active).

#include <memory>

#include "updraft/core/ocp.hpp"

namespace updraft {

struct PenaltyWeights {
  Vector boundary;  // nb weights on the squared boundary violations (1/unit^2)
  Vector state;     // nx weights on the squared state-box violations, per second
  Vector path;      // nc weights on the squared path violations, per second
  // Every weight finite and >= 0 and sizes matching; throws std::invalid_argument naming the field.
  void validate(const OcpDimensions& d) const;
};

enum class PenaltyBoundary { kPenalize, kKeepConstraints };

class PenaltyOcp : public Ocp {
 public:
  PenaltyOcp(std::shared_ptr<const Ocp> base, PenaltyWeights weights,
             PenaltyBoundary boundary = PenaltyBoundary::kPenalize);

  const Ocp& base() const { return *base_; }
  const PenaltyWeights& weights() const { return weights_; }

  const OcpDimensions& dimensions() const override { return dims_; }
  const OcpInfo& info() const override { return info_; }

  void dynamics(double t, const ConstVectorRef& x, const ConstVectorRef& u, const ConstVectorRef& p,
                VectorRef xdot) const override {
    base_->dynamics(t, x, u, p, xdot);
  }
  void dynamics_jacobian(double t, const ConstVectorRef& x, const ConstVectorRef& u,
                         const ConstVectorRef& p, VectorRef xdot,
                         MatrixRef jacobian) const override {
    base_->dynamics_jacobian(t, x, u, p, xdot, jacobian);
  }
  void dynamics_hessian(double t, const ConstVectorRef& x, const ConstVectorRef& u,
                        const ConstVectorRef& p, const ConstVectorRef& mu,
                        MatrixRef hessian) const override {
    base_->dynamics_hessian(t, x, u, p, mu, hessian);
  }

  bool has_running_cost() const override { return running_; }
  double running_cost(const ConstVectorRef& z) const override;
  double running_cost_gradient(const ConstVectorRef& z, VectorRef gradient) const override;
  void running_cost_hessian(const ConstVectorRef& z, MatrixRef hessian) const override;

  double boundary_cost(const ConstVectorRef& zb) const override;
  double boundary_cost_gradient(const ConstVectorRef& zb, VectorRef gradient) const override;
  void boundary_cost_hessian(const ConstVectorRef& zb, MatrixRef hessian) const override;

  void boundary_constraints(const ConstVectorRef& zb, VectorRef b) const override;
  void boundary_constraints_jacobian(const ConstVectorRef& zb, VectorRef b,
                                     MatrixRef jacobian) const override;
  void boundary_constraints_hessian(const ConstVectorRef& zb, const ConstVectorRef& mu,
                                    MatrixRef hessian) const override;
  void path_constraints(const ConstVectorRef&, VectorRef) const override {}
  void path_constraints_jacobian(const ConstVectorRef&, VectorRef, MatrixRef) const override {}
  void path_constraints_hessian(const ConstVectorRef&, const ConstVectorRef&,
                                MatrixRef hessian) const override {
    hessian.setZero();
  }

 private:
  std::shared_ptr<const Ocp> base_;
  PenaltyWeights weights_;
  OcpDimensions dims_;
  OcpInfo info_;
  bool running_ = false;
  bool keep_boundary_ = false;
};

// Signed violation of v outside [lo, hi] (negative below, positive above, 0 inside).
inline double bound_violation(double v, double lo, double hi) {
  return v < lo ? v - lo : (v > hi ? v - hi : 0.0);
}

}  // namespace updraft
