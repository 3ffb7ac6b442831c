#pragma once
// Direct collocation of any Ocp: the states and controls at the collocation points of a mesh are
// the unknowns, and the dynamics hold at those points as algebraic defects.
//
//   mesh        0 = s_0 < s_1 < ... < s_K = 1 in normalized time (t = s tf), interval k of length
//               h_k = (s_{k+1} - s_k) tf, each with the method's points tau_0 = 0 < ... < tau_d = 1
//               (shared with the neighbours at the ends): global points j = 0..P-1, t_j = sigma_j
//               tf
//   z           [X_0, U_0, X_1, U_1, ..., X_{P-1}, U_{P-1} (nx + nu each), p (np), tf]
//   minimize    Phi(zb) + sum_k h_k sum_i w_i L(t_i, X_i, U_i, p)     (the method's quadrature)
//   subject to  sum_i A_ri X_i + h_k sum_i B_ri f(t_i, X_i, U_i, p) = 0  every interval, row r
//               bl <= b(zb) <= bu          zb = [X_0, X_{P-1}, U_0, U_{P-1}, p, tf]
//               cl <= c(t_j, X_j, U_j, p) <= cu                         every point
//               the control bounds at every instant (below)             every interval
//               bounds: X_j in the state path box (X_0 also in the initial box), U_j in the
//                       control box, p and tf by the OCP (a fixed tf is bounded to a point)
//
// Methods (A, B, w per interval):
//   kTrapezoidal     points {0, 1}: X_1 - X_0 - h/2 (f_0 + f_1) = 0; order 2.
//   kHermiteSimpson  separated form, points {0, 1/2, 1}: X_m - (X_0 + X_1)/2 - h/8 (f_0 - f_1) = 0
//                    and X_1 - X_0 - h/6 (f_0 + 4 f_m + f_1) = 0; order 4.
//   kRadau           Legendre-Gauss-Radau (Radau IIA) with n points per interval (its own n on
//                    each interval: hp meshes), tau_1 < ... < tau_n = 1 plus the interval's start:
//                    sum_i D_ri X_i - h f(t_r, X_r, U_r, p) = 0 for r = 1..n with D the
//                    differentiation matrix of the Lagrange polynomial through the n + 1 points;
//                    the error estimate below falls as h^(n + 1) (collocation_order: n).
// The control between the points is the Lagrange polynomial through the interval's point values
// (linear, quadratic, degree n). Its bounds hold at every instant by a sufficient condition on its
// Bernstein (Bezier) coefficients, all linear in z: the interior coefficients inside the value
// box (the end coefficients are the point values, bounded as variables), and the derivative's
// coefficients d (b_{i+1} - b_i) / h_k inside the rate box (rows d (b_{i+1} - b_i) - r h_k with
// r the finite rate bound, one row per finite side). For the trapezoidal method both are exact;
// for higher degrees the hull is conservative by at most the gap between a polynomial and its
// control polygon.
// The state between the points, for output, mesh transfer and the error estimate's reference: the
// cubic Hermite through X and f at the interval's ends (trapezoidal, Hermite-Simpson; exactly the
// Hermite-Simpson polynomial), the Lagrange polynomial through the interval's points (Radau).
//
// Periodic controls (CollocationOptions::periodic_controls, for closed cycles): the control and its
// rate are the same at t = tf as at t = 0. The values' periodicity could be a boundary constraint
// (zb holds U_0 and U_last), the rates' cannot: the rate at an interval's end depends on its
// interior points. Both are rows of the transcription, per channel c:
//   U_{P-1,c} - U_{0,c} = 0
//   d_L (b_{L,d} - b_{L,d-1}) / ds_L - d_F (b_{F,1} - b_{F,0}) / ds_F = 0
// (b the Bernstein coefficients of the last interval L and the first F, ds their lengths in
// normalized time: tf times the rate difference, so the rows are linear in z with no tf term).
//
// Constraint order: defects (interval by interval, row by row, state by state), boundary, path
// (point by point), controls (interval by interval: value rows, then rate rows), then the
// periodic-control rows (value rows of every channel, then rate rows).
//
// Derivatives are exact (from the Ocp's Jacobians and Hessians): a sparse constraint Jacobian with
// a fixed structure, no duplicates and no structural zeros of the scheme (a defect row holds all
// of X_q, U_q only where f_q enters it, b(r, q) != 0, else X_q's own state where a(r, q) != 0, and
// p, tf only if some f enters), and the Hessian of the Lagrangian sigma J + lambda' g as
// lower-triangle triplets whose duplicates are summed.
//
// Thread safety: immutable; evaluate concurrently with one Workspace per thread.

#include <memory>
#include <string>
#include <vector>

#include "updraft/core/adaptive_integration.hpp"
#include "updraft/core/collocation_scaling.hpp"
#include "updraft/core/mesh_error.hpp"
#include "updraft/core/ocp.hpp"
#include "updraft/core/transcription.hpp"

namespace updraft {

enum class CollocationMethod { kTrapezoidal, kHermiteSimpson, kRadau };

// Parses "trapezoidal", "hermite-simpson", "radau"; throws std::invalid_argument naming the text.
CollocationMethod parse_collocation_method(const std::string& name);
std::string to_string(CollocationMethod method);
// The order of the error estimate's decrease, O(h^(order + 1)) per interval, that refinement
// plans with: trapezoidal 2, Hermite-Simpson 4, Radau with n points n (see collocation.cpp).
int collocation_order(CollocationMethod method, int radau_points);

// The most collocation points per Radau interval.
inline constexpr int kMaxRadauPoints = 12;

// Transcription options beyond the method and mesh (kept by mesh refinement).
struct CollocationOptions {
  // Add the periodic-control rows above (control values and rates equal at 0 and tf).
  bool periodic_controls = false;
  // The scaling the solvers see (updraft/core/collocation_scaling.hpp): none by default, or
  // automatic from the bounds, with per-state, control, parameter, constraint, tf and objective
  // overrides.
  ScalingOptions scaling;
};

// A mesh in normalized time.
struct CollocationMesh {
  std::vector<double> breaks;  // 0 = s_0 < ... < s_K = 1, K >= 1
  std::vector<int> points;  // kRadau: points per interval (1..kMaxRadauPoints), size K; else empty

  int intervals() const { return static_cast<int>(breaks.size()) - 1; }
  // K equal intervals; radau_points per interval (kept only for kRadau).
  static CollocationMesh uniform(int intervals, CollocationMethod method, int radau_points = 3);
  // Throws std::invalid_argument "CollocationMesh.<field> ...: got ..." on a bad mesh.
  void validate(CollocationMethod method) const;
};

class Collocation {
 public:
  // One interval's scheme on [0, 1]: its points, defect matrices (rows x points), quadrature
  // weights and the map from point values to Bernstein coefficients of the control polynomial.
  struct Scheme {
    std::vector<double> tau;
    Matrix a, b;       // defect rows: sum_i a(r, i) X_i + h sum_i b(r, i) f_i
    Vector weights;    // quadrature of L: h sum_i w_i L_i
    Matrix bernstein;  // (d + 1) x (d + 1): Bernstein coefficients = bernstein * point values
  };

  // Preallocated by make_workspace(): evaluations do not allocate.
  struct Workspace {
    Vector x, u, p, f, zs, zb, gz, gl, gb, mu, out;
    Matrix jz, hz, hc, hl, jb, hb, hbc;
    std::vector<Vector> fq;        // per point of an interval: f
    std::vector<Matrix> jq;        // per point of an interval: df/dz
    std::vector<Vector> mu_point;  // per global point: the dynamics multiplier
    std::vector<double> omega_point;
  };

  // The local error estimate of a solution per interval (updraft/core/mesh_error.hpp), the
  // control history being the collocation's control polynomial.
  using ErrorEstimate = MeshErrorEstimate;

  // Throws std::invalid_argument on a bad mesh or bad scaling options (ScalingOptions::validate,
  // a name the OCP does not have).
  Collocation(std::shared_ptr<const Ocp> ocp, CollocationMethod method, CollocationMesh mesh,
              CollocationOptions options = {});

  const Ocp& ocp() const { return *ocp_; }
  std::shared_ptr<const Ocp> ocp_ptr() const { return ocp_; }
  CollocationMethod method() const { return method_; }
  const CollocationOptions& options() const { return options_; }
  const CollocationMesh& mesh() const { return mesh_; }
  int intervals() const { return mesh_.intervals(); }
  int num_points() const { return num_points_; }
  // Normalized time sigma_j of global point j (t_j = sigma_j tf).
  double point_fraction(int j) const { return sigma_[j]; }
  // The global index of interval k's first point.
  int first_point(int k) const { return first_point_[k]; }
  const Scheme& scheme(int k) const;

  int num_variables() const { return num_variables_; }
  int num_constraints() const { return num_constraints_; }
  const Bounds& variable_bounds() const { return variable_bounds_; }
  const Bounds& constraint_bounds() const { return constraint_bounds_; }
  const std::vector<std::string>& variable_names() const { return variable_names_; }
  // The scales of z, g and J by CollocationOptions::scaling (collocation_scaling.hpp).
  const NlpScaling& scaling() const { return scaling_; }

  int state_index(int point) const { return point * (nx_ + nu_); }
  int control_index(int point) const { return point * (nx_ + nu_) + nx_; }
  int p_offset() const { return num_points_ * (nx_ + nu_); }
  int tf_index() const { return num_variables_ - 1; }
  int boundary_row() const { return defect_rows_; }
  int path_row(int point) const { return defect_rows_ + nb_ + point * nc_; }
  int control_row() const { return defect_rows_ + nb_ + num_points_ * nc_; }
  // The first periodic-control row (num_constraints() when there are none).
  int periodic_row() const { return num_constraints_ - num_periodic_rows_; }

  Workspace make_workspace() const;

  // z from samples of a trajectory: times t (increasing, from 0 to tf, at least two), states
  // (rows of x) and controls (rows of u) interpolated linearly at the points; p and tf as given.
  Vector guess_from_samples(const Vector& t, const Matrix& x, const Matrix& u, const Vector& p,
                            double tf) const;
  // z from a trajectory of any transcription (its times, states, controls, p and tf).
  Vector guess_from_trajectory(const Trajectory& trajectory) const {
    return guess_from_samples(trajectory.t, trajectory.x, trajectory.u, trajectory.p,
                              trajectory.tf);
  }
  // z on this mesh from a solution z_other of another collocation of the same OCP (any method and
  // mesh): its state and control interpolants evaluated at this mesh's points.
  Vector interpolate_from(const Collocation& other, const ConstVectorRef& z_other) const;
  // The state and control interpolants at normalized time s in [0, 1].
  void evaluate(const ConstVectorRef& z, double s, VectorRef x, VectorRef u) const;
  // The points' times, states and controls (running_cost by the method's quadrature).
  Trajectory trajectory(const ConstVectorRef& z) const;

  ErrorEstimate estimate_error(const ConstVectorRef& z,
                               const AdaptiveIntegrationOptions& options = {}) const;
  // The mesh with every interval whose error exceeds `tolerance` split into
  // clamp(ceil((e_k / tolerance)^(1 / (order + 1))), 2, max_split) equal parts (Radau: each part
  // keeps its interval's points). Preconditions: tolerance > 0, max_split >= 2.
  CollocationMesh refined_mesh(const ErrorEstimate& estimate, double tolerance,
                               int max_split) const;

  double objective(const ConstVectorRef& z, Workspace& ws) const;
  double objective_gradient(const ConstVectorRef& z, VectorRef gradient, Workspace& ws) const;
  void constraints(const ConstVectorRef& z, VectorRef g, Workspace& ws) const;

  const std::vector<int>& jacobian_rows() const { return jac_rows_; }
  const std::vector<int>& jacobian_cols() const { return jac_cols_; }
  void jacobian_values(const ConstVectorRef& z, VectorRef values, Workspace& ws) const;

  const std::vector<int>& hessian_rows() const { return hess_rows_; }
  const std::vector<int>& hessian_cols() const { return hess_cols_; }
  void hessian_values(const ConstVectorRef& z, double sigma, const ConstVectorRef& lambda,
                      VectorRef values, Workspace& ws) const;

 private:
  struct ControlRow {
    int channel;
    std::vector<int> points;   // global points (distinct)
    std::vector<double> coef;  // on those points' values of the channel
    double tf_coef;            // on tf (rate rows: -r (s_{k+1} - s_k); value rows: 0)
    double lower, upper;       // the row's bounds
  };

  void build();
  void build_scaling();  // collocation_scaling.cpp
  void stage_point(const ConstVectorRef& z, int j, Workspace& ws) const;
  void boundary_point(const ConstVectorRef& z, Workspace& ws) const;
  int boundary_column(int zb_index) const;

  std::shared_ptr<const Ocp> ocp_;
  CollocationMethod method_;
  CollocationMesh mesh_;
  CollocationOptions options_;
  int num_periodic_rows_ = 0;
  int nx_ = 0, nu_ = 0, np_ = 0, nb_ = 0, nc_ = 0;
  int num_points_ = 0, defect_rows_ = 0, num_variables_ = 0, num_constraints_ = 0;
  std::vector<std::shared_ptr<const Scheme>> schemes_;  // per interval (shared between equals)
  std::vector<int> first_point_;
  std::vector<double> sigma_;
  std::vector<ControlRow> control_rows_;
  Bounds variable_bounds_, constraint_bounds_;
  std::vector<std::string> variable_names_;
  NlpScaling scaling_;
  std::vector<int> jac_rows_, jac_cols_, hess_rows_, hess_cols_;
  // Jacobian entry layout: per interval, the first entry of its defect block.
  std::vector<int> defect_entry_;
  int boundary_entry_ = 0, path_entry_ = 0, control_entry_ = 0;
};

}  // namespace updraft
