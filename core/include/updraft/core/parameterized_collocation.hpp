#pragma once
// Direct collocation with the controls of a ControlParameterization: the states at the collocation
// points and the parameterization's theta are the unknowns, and the control at point j is
// u_j = u(sigma_j; theta, tf), the continuous control history that the shooting transcriptions of
// the same parameterization fly (updraft/core/multiple_shooting.hpp). A problem posed with a
// coarse control space (S1: 15 periodic Hermite segments for the bank, one constant CL) is so
// collocated without a control unknown per point, and the two transcriptions solve the same
// problem.
//
//   z          [X_0, ..., X_{P-1} (nx each), theta (n_theta), p (np), tf]
//   the base   a Collocation of the same OCP, method and mesh (collocation.hpp) at
//              z_b = [X_0, u_0, ..., X_{P-1}, u_{P-1}, p, tf], u_j,c = sum_i (a_i + b_i tf) theta_i
//              (the parameterization's basis at sigma_j; b != 0 for Hermite rate parameters)
//   minimize   the base's objective at z_b
//   subject to the base's defect, boundary and path rows at z_b, in its order (the rows of its
//              own control polynomial are left out), then the parameterization's control bounds
//              at every instant (ControlBoundConstraints, Bezier-hull form with its default
//              subdivisions: the rows multiple shooting has)
//   bounds     X_j as in the base, theta by the parameterization, p and tf by the OCP
//
// Derivatives are exact: the base's sparse Jacobian and Hessian carried through the map
// z -> z_b, plus the map's own curvature (d2 u_j,c / dtheta_i dtf = b_i, weighted by dL/du_j,c),
// plus the control bound rows' derivatives. The Jacobian and the Hessian (lower triangle) have no
// duplicate entries.
//
// Channels: constant and cubic Hermite (periodic or not). A piecewise-constant channel jumps
// inside collocation intervals, which the scheme cannot represent: refused.
// Between the points, trajectory() (the base's) shows the control polynomial through the points'
// values; the error estimate integrates the dynamics under the parameterization's own u(t).
//
// Thread safety: immutable; evaluate concurrently with one Workspace per thread.

#include <memory>
#include <string>
#include <vector>

#include "updraft/core/collocation.hpp"
#include "updraft/core/control_bounds.hpp"
#include "updraft/core/control_parameterization.hpp"

namespace updraft {

class ParameterizedCollocation {
 public:
  // Preallocated by make_workspace(): evaluations do not allocate.
  struct Workspace {
    Collocation::Workspace base;
    Vector zb, coef, gradient_b, g_b, lambda_b, dl_b, jac_b, hess_b;
    // The z_b at which gradient_b and jac_b were last evaluated (the Hessian's dL/du reuses them
    // at the same point, as solvers evaluate the Jacobian and then the Hessian there).
    Vector gradient_b_at, jac_b_at;
  };
  using ErrorEstimate = Collocation::ErrorEstimate;

  // `controls` has one channel per OCP control, none piecewise-constant; options.periodic_controls
  // is not used (a periodic Hermite channel is periodic by construction), and the scaling must be
  // ScalingMode::kNone. Throws std::invalid_argument naming what is wrong.
  ParameterizedCollocation(std::shared_ptr<const Ocp> ocp, ControlParameterization controls,
                           CollocationMethod method, CollocationMesh mesh,
                           CollocationOptions options = {});

  // The free-control collocation that z maps to (its rows, trajectory and interpolation).
  const Collocation& base() const { return base_; }
  const Ocp& ocp() const { return base_.ocp(); }
  const ControlParameterization& controls() const { return controls_; }
  const ControlBoundConstraints& control_bounds() const { return bound_rows_; }
  std::shared_ptr<const Ocp> ocp_ptr() const { return base_.ocp_ptr(); }
  CollocationMethod method() const { return base_.method(); }
  const CollocationMesh& mesh() const { return base_.mesh(); }
  const CollocationOptions& options() const { return base_.options(); }
  int intervals() const { return base_.intervals(); }
  int num_points() const { return base_.num_points(); }
  // The identity: automatic scaling is refused (the solvers' interface with Collocation).
  const NlpScaling& scaling() const { return scaling_; }

  int num_variables() const { return num_variables_; }
  int num_constraints() const { return num_constraints_; }
  const Bounds& variable_bounds() const { return variable_bounds_; }
  const Bounds& constraint_bounds() const { return constraint_bounds_; }
  const std::vector<std::string>& variable_names() const { return variable_names_; }

  int state_index(int point) const { return point * nx_; }
  int theta_offset() const { return num_points() * nx_; }
  int p_offset() const { return theta_offset() + controls_.num_parameters(); }
  int tf_index() const { return num_variables_ - 1; }
  // The first control bound row (the base's rows come before it).
  int control_bound_row() const { return base_rows_; }

  Workspace make_workspace() const;

  // z_b = the base's unknowns at z. Precondition: sizes as documented.
  void to_base(const ConstVectorRef& z, VectorRef zb) const;
  Vector to_base(const ConstVectorRef& z) const;
  // z from a trajectory of any transcription (its states at the points, as
  // Collocation::guess_from_trajectory interpolates them; its p and tf) and the parameters theta.
  Vector guess(const Trajectory& trajectory, const ConstVectorRef& theta) const;
  // z on this mesh from a solution of another ParameterizedCollocation of the same OCP and
  // parameterization (any method and mesh): its state interpolant at this mesh's points, its
  // theta, p and tf.
  Vector interpolate_from(const ParameterizedCollocation& other,
                          const ConstVectorRef& z_other) const;
  // The same transcription on another mesh.
  ParameterizedCollocation with_mesh(CollocationMesh mesh) const {
    return ParameterizedCollocation(base_.ocp_ptr(), controls_, base_.method(), std::move(mesh),
                                    base_.options());
  }
  CollocationMesh refined_mesh(const ErrorEstimate& estimate, double tolerance,
                               int max_split) const {
    return base_.refined_mesh(estimate, tolerance, max_split);
  }
  // The base's constraint multipliers from this transcription's: the same rows, zero on the
  // base's control-polynomial rows (which this transcription leaves out).
  Vector base_multipliers(const ConstVectorRef& lambda) const;
  // The points' times, states and controls (the base's trajectory at z_b).
  Trajectory trajectory(const ConstVectorRef& z) const { return base_.trajectory(to_base(z)); }
  // The base's estimate (mesh_error.hpp) with the dynamics integrated under u(t; theta, tf).
  ErrorEstimate estimate_error(const ConstVectorRef& z,
                               const AdaptiveIntegrationOptions& options = {}) const;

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
  // A base column as a combination of z's columns: coefficient coef[slot] on column col.
  struct Term {
    int col;
    int slot;
  };
  // u_j,c's basis terms: slots of (a_i + b_i tf) per distinct theta index, and of sum b_i theta_i
  // (the tf coefficient; -1 when every b_i is 0).
  struct Expansion {
    int n = 0;
    int theta[ControlParameterization::kMaxTermsPerChannel] = {};
    double a[ControlParameterization::kMaxTermsPerChannel] = {};
    double b[ControlParameterization::kMaxTermsPerChannel] = {};
    int slot = 0;  // the first term's slot; term t has slot + t
    int tf_slot = -1;
  };
  // value[entry] += source[from] * coef[slot_a] * coef[slot_b] * factor
  struct Contribution {
    int entry, from, slot_a, slot_b;
    double factor;
  };
  struct CurvatureTerm {  // hessian[entry] += dL/du_j,c (base column `from`) * b
    int entry, from;
    double b;
  };

  void expand(int base_col, std::vector<Term>& out) const;
  void fill_coefficients(const ConstVectorRef& z, Vector& coef) const;
  void build_derivative_structure();

  Collocation base_;
  ControlParameterization controls_;
  ControlBoundConstraints bound_rows_;
  int nx_ = 0, nu_ = 0, base_rows_ = 0, num_variables_ = 0, num_constraints_ = 0;
  int num_slots_ = 1;
  std::vector<Expansion> expansions_;  // per point and channel
  Bounds variable_bounds_, constraint_bounds_;
  std::vector<std::string> variable_names_;
  NlpScaling scaling_;
  std::vector<Term> gradient_terms_;  // per base column: its terms (offsets below)
  std::vector<int> gradient_first_;
  std::vector<int> jac_rows_, jac_cols_, hess_rows_, hess_cols_;
  std::vector<Contribution> jac_from_base_, hess_from_base_;
  std::vector<CurvatureTerm> curvature_;
  // Per control bound row with n theta: its n + 1 Jacobian entries from bound_jac_first_[row], and
  // the entries of its local lower triangle (a >= b over [theta..., tf]) from bound_hess_first_.
  std::vector<int> bound_jac_first_, bound_hess_first_, bound_hess_entries_;
};

// Parameters of `controls` that follow a sampled control history (a trajectory's t and u rows,
// linearly interpolated): Hermite node values at the nodes and node rates by the interpolant's
// slope there (the mean of the two neighbouring slopes at a sample), constant channels the mean
// of the samples; clipped to the parameter bounds. Throws std::invalid_argument on fewer than two
// samples, sizes that differ from the channels, or a piecewise-constant channel.
Vector fit_control_parameters(const ControlParameterization& controls, const Vector& t,
                              const Matrix& u);

}  // namespace updraft
