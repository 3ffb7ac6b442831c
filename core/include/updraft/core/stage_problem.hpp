#pragma once
// StageProblem<Nx, Nu>: the discrete-time optimal-control problem OP2 of paper 3 (Table 3-2) with
// compile-time state and control sizes, as consumed by the Riccati SQP (solvers/sqp):
//
//   minimize    sum_{i=0}^{N-1} l_i(x_i, u_i) + l_N(x_N)
//   subject to  x_{i+1} = F_i(x_i, u_i),  x_0 given,  u_lower <= u_i <= u_upper.
//
// State inequality constraints are the problem's business (an interior-point boundary function in
// l_i that returns +inf outside its domain), as are any coupling terms between consecutive
// controls (the state is then augmented with the previous control, eqs 111-113).
//
// Contract: every derivative is exact (tested against numerical differences); dynamics_hessian()
// returns the second derivatives of lambda' F_i. Implementations are immutable during a solve and
// may be shared by several solvers (one solver per thread).

#include <Eigen/Core>
#include <limits>
#include <memory>

namespace updraft {

// Per-stage scratch of a problem's two-phase second derivatives (see StageProblem); each
// problem derives its own.
class StageWorkspace {
 public:
  virtual ~StageWorkspace() = default;
};

template <int Nx, int Nu>
class StageProblem {
 public:
  static constexpr int kNx = Nx;
  static constexpr int kNu = Nu;
  using VectorX = Eigen::Matrix<double, Nx, 1>;
  using VectorU = Eigen::Matrix<double, Nu, 1>;
  using MatrixXX = Eigen::Matrix<double, Nx, Nx>;
  using MatrixXU = Eigen::Matrix<double, Nx, Nu>;
  using MatrixUX = Eigen::Matrix<double, Nu, Nx>;
  using MatrixUU = Eigen::Matrix<double, Nu, Nu>;

  virtual ~StageProblem() = default;

  // Number of stages N (controls u_0 .. u_{N-1}, states x_0 .. x_N).
  virtual int horizon() const = 0;
  // x_0.
  virtual const VectorX& initial_state() const = 0;
  virtual const VectorU& control_lower() const = 0;
  virtual const VectorU& control_upper() const = 0;

  // x_{i+1} = F_i(x_i, u_i).
  virtual void dynamics(int i, const VectorX& x, const VectorU& u, VectorX& x_next) const = 0;
  // F_i, A = dF/dx, B = dF/du.
  virtual void dynamics_jacobian(int i, const VectorX& x, const VectorU& u, VectorX& x_next,
                                 MatrixXX& a, MatrixXU& b) const = 0;
  // F_i, A, B and the second derivatives of lambda' F_i: xx, ux (= d2 / du dx), uu.
  virtual void dynamics_hessian(int i, const VectorX& x, const VectorU& u, const VectorX& lambda,
                                VectorX& x_next, MatrixXX& a, MatrixXU& b, MatrixXX& hxx,
                                MatrixUX& hux, MatrixUU& huu) const = 0;

  // Optional two-phase dynamics_hessian(), for solvers that compute the lambda-free part (for an
  // RK4 step: the forward sweep over its stage points) of every stage ahead of the backward
  // co-state sweep, e.g. in another thread:
  //   dynamics_forward(i, x, u, w); dynamics_hessian_from(i, w, lambda, ...)
  // gives what dynamics_hessian(i, x, u, lambda, ...) gives, to the last bit, and
  // dynamics_jacobian_from(i, w, ...) the same x_next, A and B (so the co-states can be swept
  // before any Hessian is contracted). A problem that supports it returns a workspace (one per
  // stage, owned by the solver, made before solving) from make_stage_workspace(); the default
  // returns nullptr and the three calls are never made. dynamics_forward() writes only into w, so
  // calls for different stages may run concurrently; the other two only read w.
  virtual std::unique_ptr<StageWorkspace> make_stage_workspace() const { return nullptr; }
  virtual void dynamics_forward(int /*i*/, const VectorX& /*x*/, const VectorU& /*u*/,
                                StageWorkspace& /*w*/) const {}
  virtual void dynamics_jacobian_from(int /*i*/, const StageWorkspace& /*w*/, VectorX& /*x_next*/,
                                      MatrixXX& /*a*/, MatrixXU& /*b*/) const {}
  virtual void dynamics_hessian_from(int /*i*/, const StageWorkspace& /*w*/,
                                     const VectorX& /*lambda*/, VectorX& /*x_next*/,
                                     MatrixXX& /*a*/, MatrixXU& /*b*/, MatrixXX& /*hxx*/,
                                     MatrixUX& /*hux*/, MatrixUU& /*huu*/) const {}

  // Optional batches of the two-phase derivatives: up to batch_width() consecutive stages at once
  // (for the glider, one per SIMD lane). A problem whose batch_width() is above 1 returns a
  // workspace for one batch from make_batch_workspace() (the solver makes one per batch before
  // solving) and implements the two calls below. For stage first + k (k < count <=
  // batch_width()), with x[k] and u[k], dynamics_forward_batch() sets *a[k] and *b[k] to
  // dynamics_jacobian()'s A and B, and dynamics_hessian_batch() (after it, on the same w) sets
  // hxx[k], hux[k], huu[k] to dynamics_hessian()'s second derivatives with lambda[k], to the
  // last bit. dynamics_forward_batch() writes only into w, so batches may run concurrently; the
  // other call only reads it.
  virtual int batch_width() const { return 1; }
  virtual std::unique_ptr<StageWorkspace> make_batch_workspace() const { return nullptr; }
  virtual void dynamics_forward_batch(int /*first*/, int /*count*/, const VectorX* /*x*/,
                                      const VectorU* /*u*/, StageWorkspace& /*w*/,
                                      MatrixXX* const* /*a*/, MatrixXU* const* /*b*/) const {}
  virtual void dynamics_hessian_batch(int /*first*/, int /*count*/, const StageWorkspace& /*w*/,
                                      const VectorX* /*lambda*/, MatrixXX* /*hxx*/,
                                      MatrixUX* /*hux*/, MatrixUU* /*huu*/) const {}

  // l_i(x, u), i = 0 .. N-1; +inf outside the domain of a boundary function.
  virtual double stage_cost(int i, const VectorX& x, const VectorU& u) const = 0;
  // l_i and its gradient and Hessian blocks; returns l_i.
  virtual double stage_cost_derivatives(int i, const VectorX& x, const VectorU& u, VectorX& lx,
                                        VectorU& lu, MatrixXX& lxx, MatrixUX& lux,
                                        MatrixUU& luu) const = 0;
  // l_N(x); +inf outside the domain.
  virtual double terminal_cost(const VectorX& x) const = 0;
  virtual double terminal_cost_derivatives(const VectorX& x, VectorX& lx, MatrixXX& lxx) const = 0;
};

}  // namespace updraft
