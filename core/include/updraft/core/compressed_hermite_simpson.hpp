#pragma once
// The compressed (condensed) form of a Hermite-Simpson collocation: the separated form's midpoint
// states are eliminated, so the NLP has multiple shooting's size and sparsity (each interval's
// rows touch X_k, X_{k+1} and the unknowns its controls depend on).
//
// The separated form (collocation.hpp, kHermiteSimpson; or a ParameterizedCollocation of it) has
// the unknowns z = (z_c, X_m): X_m the midpoint states of every interval (global points 2k + 1),
// z_c the rest in their order. Its interpolation rows (each interval's first nx defect rows)
//   I(z) = X_m - (X_0 + X_1)/2 - h/8 (f_0 - f_1) = X_m - g(z_c)
// are linear in X_m with the identity, so X_m(z_c) = g(z_c) is explicit. The compressed NLP is
//   unknowns    z_c, with the separated form's bounds
//   minimize    F(z_c, X_m(z_c))
//   subject to  R(z_c, X_m(z_c)): the separated form's other rows, in its order (the Simpson
//               defects, boundary, path rows at every point including the midpoints, control
//               rows), then, midpoint by midpoint and state by state, X_m(z_c) within the state
//               path box for each component with a finite bound (so every state bound still holds
//               at every collocation point).
// The two are the same NLP after elimination: a KKT point of one is a KKT point of the other,
// with the same objective and multipliers of R (a solver's iterates from one start differ between
// the two, and may reach different local optima). Units and frames: the separated form's.
//
// Derivatives are exact, from the separated form's (M = dX_m/dz_c = -dI/dz_c, T = [I; M]):
//   gradient   dF/dz_c + M' dF/dX_m
//   Jacobian   dR/dz_c + dR/dX_m M; the bound rows' M
//   Hessian    T' H_sep T, H_sep the separated form's Hessian of its Lagrangian with the rows R's
//              multipliers and the interpolation rows' lambda_I = -(sigma dF/dX_m + (dR/dX_m)'
//              lambda_R + mu) (mu the bound rows' multipliers), which makes dL/dX_m = 0 (the
//              implicit-function rule: the curvature of X_m(z_c) then drops out).
// Structures are computed once (no duplicate entries; the Hessian a lower triangle), values by
// precomputed sparse products into preallocated workspaces (no allocation per evaluation).
// Evaluations at one z_c share the expansion and the separated form's gradient and Jacobian (as
// solvers evaluate the constraints, the Jacobian and then the Hessian at one point).
//
// Separated is Collocation or ParameterizedCollocation (explicit instantiations); its method must
// be kHermiteSimpson and it must be unscaled (CollocationOptions::scaling of kNone: the identity).
// Thread safety: immutable; evaluate concurrently with one Workspace per thread.

#include <string>
#include <vector>

#include "updraft/core/collocation.hpp"
#include "updraft/core/parameterized_collocation.hpp"

namespace updraft {

template <class Separated>
class CompressedHermiteSimpson {
 public:
  // Preallocated by make_workspace(): evaluations do not allocate.
  struct Workspace {
    typename Separated::Workspace separated;
    Vector z;                       // the separated unknowns at `expanded_at`
    Vector g, gradient, jac, hess;  // the separated form's (at z)
    Vector lambda, y;               // the separated multipliers; H_mm M (the Hessian's product)
    Vector expanded_at;
    bool expanded = false, has_g = false, has_gradient = false, has_jac = false;
  };

  // Throws std::invalid_argument when `separated` is not a Hermite-Simpson collocation, is
  // scaled, or its interpolation rows do not have the structure above.
  explicit CompressedHermiteSimpson(Separated separated);

  // The separated form (its trajectory, error estimate and mesh refinement apply to expand(z)).
  const Separated& separated() const { return separated_; }
  const Ocp& ocp() const { return separated_.ocp(); }
  int intervals() const { return separated_.intervals(); }
  // The identity (the solvers' interface with the collocations).
  const NlpScaling& scaling() const { return scaling_; }

  int num_variables() const { return static_cast<int>(separated_column_.size()); }
  int num_constraints() const { return num_constraints_; }
  const Bounds& variable_bounds() const { return variable_bounds_; }
  const Bounds& constraint_bounds() const { return constraint_bounds_; }
  const std::vector<std::string>& variable_names() const { return variable_names_; }
  // The separated column of compressed column j; the compressed row of separated row r (-1 for
  // an interpolation row); the first midpoint bound row.
  int separated_column(int j) const { return separated_column_[j]; }
  int row_of_separated(int r) const { return compressed_row_[r]; }
  int midpoint_bound_row() const { return num_constraints_ - static_cast<int>(bound_mid_.size()); }
  // The separated column (a midpoint state) that midpoint bound row midpoint_bound_row() + b
  // bounds.
  int midpoint_bound_column(int b) const { return mid_column_[bound_mid_[b]]; }

  Workspace make_workspace() const;

  // The separated unknowns at z_c (X_m = X_m(z_c)), and z_c of a separated z (its X_m dropped).
  Vector expand(const ConstVectorRef& z) const;
  Vector compress(const ConstVectorRef& z_separated) const;
  // The separated form's constraint multipliers at z from this form's: R's as given, the
  // interpolation rows' by the implicit-function rule above (with the midpoint bound rows'
  // multipliers as the separated form's bound multipliers of those X_m: its KKT point).
  Vector separated_multipliers(const ConstVectorRef& z, double sigma,
                               const ConstVectorRef& lambda) const;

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
  // value[dst] += factor * a[src_a] * b[src_b] (the arrays named at each list).
  struct Product {
    int dst, src_a, src_b;
    double factor;
  };
  struct Copy {
    int dst, src;
  };
  struct MidEntry {  // a separated Jacobian entry of a row of R in a midpoint column
    int mid, entry, row;
  };

  void build();
  void expand_into(const ConstVectorRef& z, Workspace& ws) const;
  void ensure_jacobian(Workspace& ws) const;
  void ensure_gradient(Workspace& ws) const;
  void fill_separated_multipliers(double sigma, const ConstVectorRef& lambda, Workspace& ws) const;

  Separated separated_;
  int nx_ = 0, num_mid_ = 0, num_constraints_ = 0;
  std::vector<int> separated_column_;   // per compressed column
  std::vector<int> compressed_column_;  // per separated column, -1 for a midpoint state
  std::vector<int> mid_column_;         // per midpoint state q: its separated column
  std::vector<int> mid_of_column_;      // per separated column: q, or -1
  std::vector<int> interp_row_;         // per q: its interpolation row
  std::vector<int> compressed_row_;     // per separated row, -1 for interpolation rows
  std::vector<int> bound_mid_;          // per midpoint bound row: q
  // M's rows: per q, its entries m_first_[q] .. m_first_[q + 1] - 1: compressed column and the
  // separated Jacobian entry (M = -that entry).
  std::vector<int> m_first_, m_col_, m_entry_;
  Bounds variable_bounds_, constraint_bounds_;
  std::vector<std::string> variable_names_;
  NlpScaling scaling_;
  std::vector<int> jac_rows_, jac_cols_, hess_rows_, hess_cols_;
  // Jacobian: copies of separated entries; products (jac, jac); bound rows (-jac entries).
  std::vector<Copy> jac_copy_, jac_bound_;
  std::vector<Product> jac_product_;
  // Gradient and multipliers: the separated Jacobian's entries of R rows in midpoint columns.
  std::vector<MidEntry> mid_entries_;
  // Hessian: copies of separated (c, c) entries; (hess, jac) products for the (c, m) entries;
  // (hess, jac) products into y for H_mm M; (jac, y) products for M' (H_mm M).
  std::vector<Copy> hess_copy_;
  std::vector<Product> hess_cross_, y_product_, hess_mm_;
  int y_size_ = 0;
};

using CompressedCollocation = CompressedHermiteSimpson<Collocation>;
using CompressedParameterizedCollocation = CompressedHermiteSimpson<ParameterizedCollocation>;

}  // namespace updraft
