#pragma once
// Multiple shooting: every node state is an unknown and RK4 continuity is a constraint.
//
//   z = [X_0, ..., X_N (nx each), theta, p, tf]                       (tf is bounded to a point
//                                                                      when the final time is fixed)
//   minimize    J(z) = Phi(zb) + sum_k q_k                            (q_k: RK4 quadrature of L)
//   subject to  d_k = F_k(X_k, U_k(theta, tf), p, tf) - X_{k+1} = 0   k = 0..N-1   (defects)
//               bl <= b(zb) <= bu                                     zb = [X_0, X_N, u(0), u(tf), p, tf]
//               cl <= c(t_k, X_k, u(t_k), p) <= cu                    k = 0..N      (path)
//               the control bounds at every instant of [0, tf] (ControlBoundConstraints of the
//               parameterization, Bezier-hull form: Hermite values and rates between the nodes,
//               piecewise-constant jumps)                                              (controls)
//               with StagePathBounds::kNodesAndStages also xl_i <= X_s,i <= xu_i for every state i
//               with a finite path bound, at the three intermediate RK4 stage states
//               X_s = X_k + a_s h k_{s-1} of every step                                   (stages)
//               bounds: X_0 in the initial box and the path box, X_k (k >= 1) in the path box,
//                       theta by the parameterization, p and tf by the OCP.
// Constraint order: defects (step by step), boundary, path (node by node), controls, stages (step
// by step, stage by stage, bounded state by bounded state).
//
// Derivatives are exact: a sparse constraint Jacobian (triplets with a fixed structure) and the
// Hessian of the Lagrangian sigma J + lambda' g (lower triangle, triplets; entries with the same
// (row, col) are to be summed, as Ipopt and Eigen's setFromTriplets do).
//
// Thread safety: immutable; evaluate concurrently with one Workspace per thread.

#include <memory>
#include <vector>

#include "updraft/core/control_bounds.hpp"
#include "updraft/core/rk4.hpp"
#include "updraft/core/transcription.hpp"

namespace updraft {

class SingleShooting;

// Where the state path box holds: at the nodes only (variable bounds on X_k; the default), or
// also at the intermediate RK4 stage states of every step (MODELS.md section 4 asks this of the
// closed cycles' airspeed bound). The stage rows make some problems harder: on Goddard's rocket,
// whose optimum rides its bounds along a singular arc, the SQP no longer converges with them.
enum class StagePathBounds { kNodes, kNodesAndStages };

class MultipleShooting {
 public:
  // The map from a block's local unknowns d (a subset of z) to the input of one OCP function
  // (the RK4 step variables, zb or a stage point): input = Jin(theta, tf) d, exact up to the
  // bilinear control terms (a + b tf) theta.
  struct Block {
    struct Fixed {
      int row, col;
      double coef;
    };
    struct Control {
      int row, col;  // input row, local column of the theta entry
      int theta;     // index in theta
      double a, b;
    };
    std::vector<int> cols;  // global indices of the local unknowns d
    int num_inputs = 0;
    int tf_col = 0;  // local column of tf
    std::vector<Fixed> fixed;
    std::vector<Control> control;
  };

  struct Workspace {
    Vector x0, theta, p;
    double tf = 0.0;
    Rk4Scratch scratch;
    Rk4StepJacobian step;
    Vector ua, ub, uc, w, zb, zs, gin, out, lambda_x, xs;
    Matrix jin, hin, hloc, jloc, jb, stage_jac, stage_lambda, jhin;
    Matrix stage_jacs[3];  // the step's stage-state Jacobians (stages 1-3), Hessian pass
  };

  MultipleShooting(std::shared_ptr<const Ocp> ocp, ControlParameterization controls, int steps,
                   StagePathBounds stage_bounds = StagePathBounds::kNodes);

  const Ocp& ocp() const { return *ocp_; }
  const ControlParameterization& controls() const { return controls_; }
  int steps() const { return steps_; }

  int num_variables() const { return num_variables_; }
  int num_constraints() const { return num_constraints_; }
  const Bounds& variable_bounds() const { return variable_bounds_; }
  const Bounds& constraint_bounds() const { return constraint_bounds_; }
  const std::vector<std::string>& variable_names() const { return variable_names_; }

  int state_index(int node) const { return node * nx_; }
  int theta_offset() const { return theta_offset_; }
  int p_offset() const { return p_offset_; }
  int tf_index() const { return tf_index_; }
  int boundary_row() const { return steps_ * nx_; }
  int path_row(int node) const { return steps_ * nx_ + nb_ + node * nc_; }
  // The first row of the control-bound constraints and the constraints themselves.
  int control_row() const { return steps_ * nx_ + nb_ + (steps_ + 1) * nc_; }
  const ControlBoundConstraints& control_constraints() const { return control_rows_; }
  // The first row of the stage-state bounds; the states they bound (finite path bounds).
  int stage_row() const { return control_row() + control_rows_.size(); }
  const std::vector<int>& stage_bounded_states() const { return stage_bounded_; }

  Workspace make_workspace() const;

  // z from a single-shooting vector: the nodes of its simulated trajectory.
  Vector from_single_shooting(const SingleShooting& ss, const ConstVectorRef& v) const;
  // The single-shooting vector of z: its node-0 state (free entries), control parameters, free
  // parameters and tf. The inverse of from_single_shooting when z has no defects.
  Vector to_single_shooting(const SingleShooting& ss, const ConstVectorRef& z) const;
  // The trajectory held by z (states at the nodes, controls in force there).
  Trajectory trajectory(const ConstVectorRef& z) const;

  double objective(const ConstVectorRef& z, Workspace& ws) const;
  double objective_gradient(const ConstVectorRef& z, VectorRef gradient, Workspace& ws) const;
  void constraints(const ConstVectorRef& z, VectorRef g, Workspace& ws) const;

  // Structure of the constraint Jacobian (fixed; duplicates never occur) and its values.
  const std::vector<int>& jacobian_rows() const { return jac_rows_; }
  const std::vector<int>& jacobian_cols() const { return jac_cols_; }
  void jacobian_values(const ConstVectorRef& z, VectorRef values, Workspace& ws) const;

  // Lower-triangle structure of the Hessian of the Lagrangian (duplicates are summed) and values.
  const std::vector<int>& hessian_rows() const { return hess_rows_; }
  const std::vector<int>& hessian_cols() const { return hess_cols_; }
  void hessian_values(const ConstVectorRef& z, double sigma, const ConstVectorRef& lambda,
                      VectorRef values, Workspace& ws) const;
  // Both at one z from one RK4 pass per step (the Hessian's forward pass yields the step
  // Jacobians): the same values as jacobian_values and hessian_values, bit for bit, for about the
  // cost of hessian_values alone.
  void jacobian_and_hessian_values(const ConstVectorRef& z, double sigma,
                                   const ConstVectorRef& lambda, VectorRef jacobian,
                                   VectorRef hessian, Workspace& ws) const;

  // The same values in parts, for evaluation on several threads: the entries of the RK4 steps
  // [step_begin, step_end) (0 <= step_begin <= step_end <= steps()), then those of the boundary
  // and path rows (the rest). Each part writes only its own entries of `values` (of full size),
  // so parts may run concurrently, each with its own workspace; together they give exactly what
  // jacobian_values / hessian_values give, whatever the split.
  void step_jacobian_values(const ConstVectorRef& z, int step_begin, int step_end,
                            VectorRef values, Workspace& ws) const;
  void rest_jacobian_values(const ConstVectorRef& z, VectorRef values, Workspace& ws) const;
  void step_hessian_values(const ConstVectorRef& z, double sigma, const ConstVectorRef& lambda,
                           int step_begin, int step_end, VectorRef values, Workspace& ws) const;
  void rest_hessian_values(const ConstVectorRef& z, double sigma, const ConstVectorRef& lambda,
                           VectorRef values, Workspace& ws) const;
  // The step entries of both (as step_jacobian_values and step_hessian_values together).
  void step_jacobian_and_hessian_values(const ConstVectorRef& z, double sigma,
                                        const ConstVectorRef& lambda, int step_begin,
                                        int step_end, VectorRef jacobian, VectorRef hessian,
                                        Workspace& ws) const;

 private:
  void unpack(const ConstVectorRef& z, Workspace& ws) const;
  void stage_controls(int k, Workspace& ws) const;
  // ws.zb from z (after unpack()).
  void fill_boundary_point(const ConstVectorRef& z, Workspace& ws) const;
  void fill_jin(const Block& block, const Workspace& ws, Matrix& jin) const;
  // Writes the defect rows of one step (ws.step holds its RK4 Jacobian); jin_ready: ws.jin holds
  // the block's input map already.
  void add_step_jacobian(const Block& block, Workspace& ws, VectorRef values, int& cursor,
                         bool jin_ready = false) const;
  // The step Hessian entries, and the Jacobian entries too when jacobian != nullptr.
  void step_second_order_values(const ConstVectorRef& z, double sigma,
                                const ConstVectorRef& lambda, int step_begin, int step_end,
                                VectorRef* jacobian, VectorRef values, Workspace& ws) const;
  void add_block_hessian(const Block& block, const Matrix& hin, const Vector& gin,
                         Workspace& ws, VectorRef values, int& cursor) const;
  void add_block_structure(const Block& block);
  void check_step_range(int step_begin, int step_end) const;
  // Global columns of control-bound row `row`: its theta entries, then tf.
  std::vector<int> control_row_columns(int row) const;
  std::vector<std::vector<int>> control_cols_;  // control_row_columns of every row, once
  // Writes the stage rows' Jacobian entries of step k (ws.scratch and ws.jin hold the step's
  // forward pass and input map; with stage_jacobians_ready, ws.stage_jacs its stage-state
  // Jacobians too).
  void add_stage_jacobian(int k, Workspace& ws, VectorRef values,
                          bool stage_jacobians_ready = false) const;

  std::shared_ptr<const Ocp> ocp_;
  ControlParameterization controls_;
  int steps_;
  int nx_, nu_, np_, nb_, nc_, nth_;
  int theta_offset_, p_offset_, tf_index_;
  int num_variables_, num_constraints_;
  Bounds variable_bounds_, constraint_bounds_;
  std::vector<std::string> variable_names_;
  Rk4Integrator rk4_;
  std::vector<Block> step_blocks_;
  Block boundary_block_;
  std::vector<Block> path_blocks_;
  ControlBoundConstraints control_rows_;
  std::vector<int> stage_bounded_;
  // Where step k's stage-row Jacobian entries start (steps_ entries).
  std::vector<int> stage_jacobian_offset_;
  std::vector<int> jac_rows_, jac_cols_, hess_rows_, hess_cols_;
  // Where step k's entries start in the Jacobian and Hessian values (steps_ + 1 entries each;
  // the last is where the boundary block's start).
  std::vector<int> step_jacobian_offset_, step_hessian_offset_;
};

}  // namespace updraft
