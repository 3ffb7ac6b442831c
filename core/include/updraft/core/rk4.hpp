#pragma once
// Fixed-step classical Runge-Kutta (RK4) with exact first and second derivatives.
//
// Step k of N on [0, tf] has h = tf / N and start time t_k = k h. Its variables are
//     w = [x (nx), u_a, u_b, u_c (nu each), p (np), tf]          (size m = nx + 3 nu + np + 1)
// where u_a, u_b, u_c are the controls at the step's start, midpoint and end (RK4 evaluates the
// dynamics at those three times). The step maps w to
//     x_next = x + h (k1 + 2 k2 + 2 k3 + k4) / 6
//     q      = h (L1 + 2 L2 + 2 L3 + L4) / 6          RK4 quadrature of the running cost L
// step_jacobian() returns d[x_next; q]/dw, built from the stage Jacobians of f and L by the chain rule;
// step_hessian() returns the Hessian of  lambda' x_next + lambda_q q  with respect to w, accumulated
// over the stages with a reverse sweep (second-order adjoint), using only weighted Hessians of f and L.

#include <vector>

#include "updraft/core/ocp.hpp"

namespace updraft {

// Offsets into the step variables w.
struct StepLayout {
  int x = 0, ua = 0, ub = 0, uc = 0, p = 0, tf = 0, size = 0;
  StepLayout() = default;
  explicit StepLayout(const OcpDimensions& d)
      : x(0),
        ua(d.nx),
        ub(d.nx + d.nu),
        uc(d.nx + 2 * d.nu),
        p(d.nx + 3 * d.nu),
        tf(d.nx + 3 * d.nu + d.np),
        size(d.nx + 3 * d.nu + d.np + 1) {}
};

// Value and Jacobian of one step. jacobian is (nx + 1) x m: rows x_next then q.
struct Rk4StepJacobian {
  Vector x_next;
  double quadrature = 0.0;
  Matrix jacobian;
};

// Scratch space for one step's derivatives (reused across steps; no allocation once sized).
struct Rk4Scratch {
  Matrix z;      // nz x 4: stage points [t, X, u, p]
  Matrix kval;   // nx x 4: stage slopes
  Vector lval;   // 4: running cost at the stages
  Matrix gl;     // nz x 4: running-cost gradients
  Matrix jf[4];  // nx x nz: dynamics Jacobians
  Matrix jz[4];  // nx x m: dX_s/dw less its identity in x (s > 0; the rest of dz_s/dw is a
                 // selection of t, x, u_s and p)
  Matrix jk[4];  // nx x m: total derivative of the stage slope
  Matrix jl;     // 4 x m: total derivative of the stage running cost
  Matrix hf, hl, tmp;
  Vector xs, mu, nu, g;
  int nz = -1, m = -1;
  void resize(const OcpDimensions& d);
};

// What a forward step keeps for a later adjoint (vector-Jacobian) sweep: the stage Jacobians of f
// and gradients of L. Sized on first use; no allocation afterwards.
struct Rk4StepRecord {
  Matrix jf[4];  // nx x nz
  Matrix kval;   // nx x 4
  Matrix gl;     // nz x 4
  Vector lval;   // 4
  Vector zeta;   // nz, scratch
  Vector mu, nu; // nx, scratch
  double tf = 0.0;
  void resize(const OcpDimensions& d);
};

// Which bodies an integrator runs: the ones unrolled for compile-time sizes where they match the
// OCP (nx = 6, nu = 2, np = 0: the point-mass glider; 1.3-1.4x faster step derivatives), or the
// general ones. The two agree to rounding (tests compare them); results may differ in the last bits.
enum class Rk4Kernels { kFixedSizeWhereAvailable, kGeneral };

class Rk4Integrator {
 public:
  static constexpr double kNodes[4] = {0.0, 0.5, 0.5, 1.0};    // c_s
  static constexpr double kWeights[4] = {1.0 / 6.0, 2.0 / 6.0, 2.0 / 6.0, 1.0 / 6.0};  // b_s

  Rk4Integrator() = default;
  Rk4Integrator(const Ocp* ocp, int steps,
                Rk4Kernels kernels = Rk4Kernels::kFixedSizeWhereAvailable);

  int steps() const { return steps_; }
  const StepLayout& layout() const { return layout_; }
  // True if this integrator runs the bodies unrolled for its OCP's sizes.
  bool fixed_size_kernels() const { return glider_sizes_; }

  // x_next (and the quadrature when quadrature != nullptr).
  void step(int k, double tf, const ConstVectorRef& x, const ConstVectorRef& ua,
            const ConstVectorRef& ub, const ConstVectorRef& uc, const ConstVectorRef& p,
            VectorRef x_next, double* quadrature, Rk4Scratch& s) const;

  void step_jacobian(int k, double tf, const ConstVectorRef& x, const ConstVectorRef& ua,
                     const ConstVectorRef& ub, const ConstVectorRef& uc, const ConstVectorRef& p,
                     Rk4StepJacobian& out, Rk4Scratch& s) const;

  // One step that records what step_adjoint() needs. Returns x_next and the quadrature.
  void step_record(int k, double tf, const ConstVectorRef& x, const ConstVectorRef& ua,
                   const ConstVectorRef& ub, const ConstVectorRef& uc, const ConstVectorRef& p,
                   VectorRef x_next, double* quadrature, Rk4StepRecord& rec, Rk4Scratch& s) const;
  // Reverse sweep through a recorded step: the gradient with respect to w of
  // lambda' x_next + lambda_q q (writes all m entries of adjoint).
  void step_adjoint(int k, const Rk4StepRecord& rec, const ConstVectorRef& lambda,
                    double lambda_q, VectorRef adjoint, Rk4StepRecord& scratch_rec) const;

  // Hessian (m x m) of lambda' x_next + lambda_q q with respect to w. With jacobian != nullptr,
  // also what step_jacobian() returns, from the same forward pass (one pass instead of two).
  // With stage_lambda != nullptr (nx x 3), also of sum_s stage_lambda.col(s - 1)' X_s over the
  // intermediate stage states X_s = x + a_s h k_{s-1}, s = 1..3 (for constraints on them).
  void step_hessian(int k, double tf, const ConstVectorRef& x, const ConstVectorRef& ua,
                    const ConstVectorRef& ub, const ConstVectorRef& uc, const ConstVectorRef& p,
                    const ConstVectorRef& lambda, double lambda_q, MatrixRef hessian,
                    Rk4Scratch& s, Rk4StepJacobian* jacobian = nullptr,
                    const Matrix* stage_lambda = nullptr) const;
  // After a step, step_jacobian or step_hessian with the same scratch: the intermediate stage
  // state X_s (s = 1..3) and its Jacobian with respect to w (nx x m; the latter needs a pass
  // with derivatives).
  void stage_state(double tf, const ConstVectorRef& x, int stage, const Rk4Scratch& s,
                   VectorRef xs) const;
  void stage_state_jacobian(double tf, int stage, const Rk4Scratch& s, MatrixRef jacobian) const;

 private:
  // Forward pass with stage Jacobians kept in s.
  void forward_stages(int k, double tf, const ConstVectorRef& x, const ConstVectorRef& ua,
                      const ConstVectorRef& ub, const ConstVectorRef& uc, const ConstVectorRef& p,
                      bool second_order, Rk4Scratch& s) const;
  // x_next, the quadrature and their Jacobian from the stage data of forward_stages().
  void assemble_jacobian(double tf, const ConstVectorRef& x, const Rk4Scratch& s,
                         Rk4StepJacobian& out) const;

  // The bodies, on compile-time sizes (Eigen::Dynamic: any) so that the small products of a
  // glider step (nx = 6, nu = 2, np = 0) are unrolled; the public functions pick the instance.
  template <int NX, int NU, int NP>
  void forward_stages_t(int k, double tf, const ConstVectorRef& x, const ConstVectorRef& ua,
                        const ConstVectorRef& ub, const ConstVectorRef& uc,
                        const ConstVectorRef& p, bool second_order, Rk4Scratch& s) const;
  template <int NX, int NU, int NP>
  void assemble_jacobian_t(double tf, const ConstVectorRef& x, const Rk4Scratch& s,
                           Rk4StepJacobian& out) const;
  template <int NX, int NU, int NP>
  void step_hessian_t(const Matrix* stage_lambda, int k, double tf, const ConstVectorRef& ua,
                      const ConstVectorRef& ub,
                      const ConstVectorRef& uc, const ConstVectorRef& p,
                      const ConstVectorRef& lambda, double lambda_q, MatrixRef hessian,
                      Rk4Scratch& s) const;
  template <int NX, int NU, int NP>
  void step_adjoint_t(int k, const Rk4StepRecord& rec, const ConstVectorRef& lambda,
                      double lambda_q, VectorRef adjoint, Rk4StepRecord& scratch_rec) const;

  const Ocp* ocp_ = nullptr;
  int steps_ = 0;
  OcpDimensions dims_;
  StepLayout layout_;
  bool glider_sizes_ = false;  // nx = 6, nu = 2, np = 0
};

}  // namespace updraft
