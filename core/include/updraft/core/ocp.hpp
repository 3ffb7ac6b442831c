#pragma once
// The continuous-time optimal-control problem (OCP) interface.
//
//   minimize    Phi(zb) + integral_0^tf L(t, x, u, p) dt
//   subject to  xdot = f(t, x, u, p)                      t in [0, tf]
//               bl <= b(zb) <= bu                          boundary function
//               cl <= c(t, x, u, p) <= cu                  path constraints
//               x_lower <= x(t) <= x_upper                 state path box
//               x0_lower <= x(0) <= x0_upper               initial-state box
//               u_lower <= u(t) <= u_upper                 control box
//               p_lower <= p <= p_upper, tf_lower <= tf <= tf_upper
//
// with the boundary point zb = [x(0), x(tf), u(0), u(tf), p, tf]. Free final time means
// tf_lower < tf_upper; a fixed final time has tf_lower == tf_upper.
//
// Derivatives are taken with respect to the stage point z = [t, x, u, p] (size nz = 1 + nx + nu + np)
// and the boundary point zb (size nzb = 2 nx + 2 nu + np + 1). Jacobians are dense, row-major in the
// outputs: J(i, j) = d out_i / d z_j. Hessians are of a weighted sum of the outputs, mu' out, so that a
// transcription can form the Hessian of its Lagrangian without third-order tensors.
//
// An Ocp is immutable after construction and safe to evaluate from several threads at once.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace updraft {

using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;
using VectorRef = Eigen::Ref<Eigen::VectorXd>;
using MatrixRef = Eigen::Ref<Eigen::MatrixXd>;
using ConstVectorRef = Eigen::Ref<const Eigen::VectorXd>;

// Lower and upper bounds of a vector quantity; -inf / +inf mark a free side.
struct Bounds {
  Vector lower;
  Vector upper;

  static Bounds unbounded(int n);
  static Bounds fixed(const Vector& value);
  int size() const { return static_cast<int>(lower.size()); }
  // True if every component has lower <= upper and no NaN.
  bool consistent() const;
};

// Sizes of an OCP.
struct OcpDimensions {
  int nx = 0;  // states
  int nu = 0;  // controls
  int np = 0;  // static parameters
  int nb = 0;  // boundary-function outputs
  int nc = 0;  // path-constraint outputs

  int nz() const { return 1 + nx + nu + np; }
  int nzb() const { return 2 * nx + 2 * nu + np + 1; }
};

// Offsets into the stage point z = [t, x, u, p].
struct StageLayout {
  int t = 0;
  int x = 1;
  int u = 0;
  int p = 0;
  explicit StageLayout(const OcpDimensions& d) : u(1 + d.nx), p(1 + d.nx + d.nu) {}
};

// Offsets into the boundary point zb = [x0, xf, u0, uf, p, tf].
struct BoundaryLayout {
  int x0 = 0, xf = 0, u0 = 0, uf = 0, p = 0, tf = 0;
  explicit BoundaryLayout(const OcpDimensions& d)
      : x0(0),
        xf(d.nx),
        u0(2 * d.nx),
        uf(2 * d.nx + d.nu),
        p(2 * d.nx + 2 * d.nu),
        tf(2 * d.nx + 2 * d.nu + d.np) {}
};

// Names and bounds of an OCP: everything except the functions.
struct OcpInfo {
  std::string name;
  std::vector<std::string> state_names;
  std::vector<std::string> control_names;
  std::vector<std::string> parameter_names;
  std::vector<std::string> boundary_names;
  std::vector<std::string> path_names;

  Bounds state_bounds;          // along the whole trajectory
  Bounds initial_state_bounds;  // x(0); fixed components have lower == upper
  Bounds control_bounds;
  Bounds control_rate_bounds;   // du/dt, used by parameterizations that carry rates
  Bounds parameter_bounds;
  Bounds boundary_bounds;       // bl <= b(zb) <= bu
  Bounds path_bounds;           // cl <= c(t, x, u, p) <= cu
  double tf_lower = 1.0;
  double tf_upper = 1.0;

  // Throws std::invalid_argument naming the first inconsistent field (size mismatch, lower > upper,
  // NaN, non-positive final time).
  void validate(const OcpDimensions& dims) const;
};

class Ocp {
 public:
  virtual ~Ocp() = default;

  virtual const OcpDimensions& dimensions() const = 0;
  virtual const OcpInfo& info() const = 0;

  // Dynamics f(t, x, u, p).
  virtual void dynamics(double t, const ConstVectorRef& x, const ConstVectorRef& u,
                        const ConstVectorRef& p, VectorRef xdot) const = 0;
  // f and its Jacobian with respect to z = [t, x, u, p] (nx x nz).
  virtual void dynamics_jacobian(double t, const ConstVectorRef& x, const ConstVectorRef& u,
                                 const ConstVectorRef& p, VectorRef xdot,
                                 MatrixRef jacobian) const = 0;
  // Hessian of mu' f with respect to z (nz x nz).
  virtual void dynamics_hessian(double t, const ConstVectorRef& x, const ConstVectorRef& u,
                                const ConstVectorRef& p, const ConstVectorRef& mu,
                                MatrixRef hessian) const = 0;

  // Running cost L(t, x, u, p); gradient (nz) and Hessian (nz x nz) with respect to z.
  virtual bool has_running_cost() const { return false; }
  virtual double running_cost(const ConstVectorRef& z) const { return 0.0; }
  virtual double running_cost_gradient(const ConstVectorRef& z, VectorRef gradient) const {
    gradient.setZero();
    return 0.0;
  }
  virtual void running_cost_hessian(const ConstVectorRef& z, MatrixRef hessian) const {
    hessian.setZero();
  }

  // Boundary (Mayer) cost Phi(zb); gradient and Hessian with respect to zb.
  virtual double boundary_cost(const ConstVectorRef& zb) const = 0;
  virtual double boundary_cost_gradient(const ConstVectorRef& zb, VectorRef gradient) const = 0;
  virtual void boundary_cost_hessian(const ConstVectorRef& zb, MatrixRef hessian) const = 0;

  // Boundary function b(zb) (nb); Jacobian (nb x nzb); Hessian of mu' b (nzb x nzb).
  virtual void boundary_constraints(const ConstVectorRef& zb, VectorRef b) const = 0;
  virtual void boundary_constraints_jacobian(const ConstVectorRef& zb, VectorRef b,
                                             MatrixRef jacobian) const = 0;
  virtual void boundary_constraints_hessian(const ConstVectorRef& zb, const ConstVectorRef& mu,
                                            MatrixRef hessian) const = 0;

  // Path constraints c(z) (nc); Jacobian (nc x nz); Hessian of mu' c (nz x nz).
  virtual void path_constraints(const ConstVectorRef& z, VectorRef c) const = 0;
  virtual void path_constraints_jacobian(const ConstVectorRef& z, VectorRef c,
                                         MatrixRef jacobian) const = 0;
  virtual void path_constraints_hessian(const ConstVectorRef& z, const ConstVectorRef& mu,
                                        MatrixRef hessian) const = 0;
};

// Packs [t, x, u, p] into z.
Vector make_stage_point(double t, const Vector& x, const Vector& u, const Vector& p);
// Packs [x0, xf, u0, uf, p, tf] into zb.
Vector make_boundary_point(const Vector& x0, const Vector& xf, const Vector& u0, const Vector& uf,
                           const Vector& p, double tf);

}  // namespace updraft
