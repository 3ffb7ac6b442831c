#pragma once
// NlpProblem views of the OCP transcriptions. Adapters only forward; the transcription must
// outlive the adapter. Each adapter keeps mutable workspaces, so it is evaluated from one
// thread at a time (as NlpSolver does).

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "updraft/core/multiple_shooting.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/solvers/nlp.hpp"

namespace updraft {

namespace internal {
class ParallelFor;
}

// Multiple shooting: x = z (node states, control parameters, p, tf), g = [defects, boundary,
// path] with their bounds, the sparse constraint Jacobian and the exact Hessian of the Lagrangian
// (lower triangle, duplicates summed) from MultipleShooting. The state path box is a variable
// bound on every node state.
//
// With num_threads > 1 (0 = the hardware's), the Jacobian and Hessian values of the RK4 steps
// are computed on that many threads (the caller's included), each on a contiguous range of
// steps with its own workspace. Every entry is computed exactly as on one thread, so the
// values, and every solve, do not depend on the number of threads.
class MultipleShootingNlp : public NlpProblem {
 public:
  explicit MultipleShootingNlp(const MultipleShooting& ms, int num_threads = 1);
  ~MultipleShootingNlp() override;
  MultipleShootingNlp(const MultipleShootingNlp&) = delete;
  MultipleShootingNlp& operator=(const MultipleShootingNlp&) = delete;

  int num_threads() const { return pool_ ? static_cast<int>(step_ws_.size()) : 1; }

  int num_variables() const override { return ms_.num_variables(); }
  int num_constraints() const override { return ms_.num_constraints(); }
  const Bounds& variable_bounds() const override { return ms_.variable_bounds(); }
  const Bounds& constraint_bounds() const override { return ms_.constraint_bounds(); }
  double objective(const ConstVectorRef& x) const override;
  double objective_gradient(const ConstVectorRef& x, VectorRef gradient) const override;
  void constraints(const ConstVectorRef& x, VectorRef g) const override;
  const std::vector<int>& jacobian_rows() const override { return ms_.jacobian_rows(); }
  const std::vector<int>& jacobian_cols() const override { return ms_.jacobian_cols(); }
  void jacobian_values(const ConstVectorRef& x, VectorRef values) const override;
  bool has_hessian() const override { return true; }
  const std::vector<int>& hessian_rows() const override { return ms_.hessian_rows(); }
  const std::vector<int>& hessian_cols() const override { return ms_.hessian_cols(); }
  void hessian_values(const ConstVectorRef& x, double sigma, const ConstVectorRef& lambda,
                      VectorRef values) const override;
  void jacobian_and_hessian_values(const ConstVectorRef& x, double sigma,
                                   const ConstVectorRef& lambda, VectorRef jacobian,
                                   VectorRef hessian) const override;
  std::string variable_name(int i) const override { return ms_.variable_names()[i]; }

 private:
  // Calls part(begin, end, workspace) for one contiguous range of steps per thread, concurrently.
  void for_step_ranges(
      const std::function<void(int, int, MultipleShooting::Workspace&)>& part) const;

  const MultipleShooting& ms_;
  mutable MultipleShooting::Workspace ws_;
  mutable std::vector<MultipleShooting::Workspace> step_ws_;  // one per thread
  std::unique_ptr<internal::ParallelFor> pool_;               // null on one thread
};

// Single shooting: x = v (free initial states, control parameters, free p, free tf) with the
// layout's bounds, g = [b(v) (the OCP's boundary function, nb rows) with the boundary bounds,
// the control bounds at every instant (ControlBoundConstraints of the parameterization)], a
// Jacobian dense in the boundary rows (all nb x n entries, from SingleShooting::boundary_jacobian:
// nb adjoint sweeps) and sparse in the control rows, and the objective gradient from one adjoint
// sweep. No Hessian.
//
// Path constraints and the state path box are NOT constraints of single shooting. They are
// handled by penalty: build the SingleShooting on a PenaltyOcp (updraft/core/penalty.hpp), which
// integrates their squared violations into the cost (and also turns the boundary function into a
// penalty, so the NLP then has m = 0). The constructor throws std::invalid_argument if the OCP
// still has a finite state path bound or a path constraint with a finite bound, since the
// solution would silently violate them; for exact path constraints use MultipleShootingNlp.
class SingleShootingNlp : public NlpProblem {
 public:
  explicit SingleShootingNlp(const SingleShooting& ss);

  int num_variables() const override { return ss_.num_variables(); }
  int num_constraints() const override { return static_cast<int>(bounds_.size()); }
  const Bounds& variable_bounds() const override { return ss_.variable_bounds(); }
  const Bounds& constraint_bounds() const override { return bounds_; }
  double objective(const ConstVectorRef& x) const override;
  double objective_gradient(const ConstVectorRef& x, VectorRef gradient) const override;
  void constraints(const ConstVectorRef& x, VectorRef g) const override;
  const std::vector<int>& jacobian_rows() const override { return jac_rows_; }
  const std::vector<int>& jacobian_cols() const override { return jac_cols_; }
  void jacobian_values(const ConstVectorRef& x, VectorRef values) const override;
  std::string variable_name(int i) const override { return ss_.layout().names()[i]; }
  std::string constraint_name(int i) const override;

 private:
  const SingleShooting& ss_;
  ControlBoundConstraints controls_;
  Bounds bounds_;  // boundary rows, then control rows
  mutable SingleShooting::Workspace ws_;
  mutable Matrix jac_;
  // Boundary rows row-major (entry k = (k / n, k % n)), then each control row's theta columns
  // and tf (if free).
  std::vector<int> jac_rows_, jac_cols_;
};

}  // namespace updraft
