#pragma once
// The NlpProblem view of a direct collocation (updraft/core/collocation.hpp) and the solve of an
// OCP by collocation with mesh refinement.
//
// Usage:
//   updraft::Collocation mesh0(ocp, updraft::CollocationMethod::kHermiteSimpson,
//                              updraft::CollocationMesh::uniform(20, method));
//   Vector z0 = mesh0.guess_from_samples(t, x, u, p, tf);
//   auto solver = updraft::backends::make_nlp_solver("ipopt");       // or "sqp"
//   updraft::MeshRefinementResult r = updraft::solve_with_mesh_refinement(mesh0, z0, *solver);
//   if (r.mesh_converged && is_usable(r.result.status)) use(r.collocation->trajectory(...));

#include <memory>
#include <string>
#include <vector>

#include "updraft/core/collocation.hpp"
#include "updraft/core/collocation_multipliers.hpp"
#include "updraft/core/parameterized_collocation.hpp"
#include "updraft/solvers/nlp.hpp"

namespace updraft {

// x = z, g = [defects, boundary, path, control rows] with their bounds, the sparse Jacobian and
// the exact Hessian of the Lagrangian, forwarded from a collocation: Collocation (free controls)
// or ParameterizedCollocation (a control parameterization's theta). The collocation must outlive
// the adapter; one thread at a time (one mutable workspace). Unscaled: solve_scaled
// (nlp_scaling.hpp) with Collocation::scaling() gives the solvers the scaled view.
template <class Transcription>
class BasicCollocationNlp : public NlpProblem {
 public:
  explicit BasicCollocationNlp(const Transcription& collocation)
      : c_(collocation), ws_(collocation.make_workspace()) {}
  int num_variables() const override { return c_.num_variables(); }
  int num_constraints() const override { return c_.num_constraints(); }
  const Bounds& variable_bounds() const override { return c_.variable_bounds(); }
  const Bounds& constraint_bounds() const override { return c_.constraint_bounds(); }
  double objective(const ConstVectorRef& x) const override { return c_.objective(x, ws_); }
  double objective_gradient(const ConstVectorRef& x, VectorRef gradient) const override {
    return c_.objective_gradient(x, gradient, ws_);
  }
  void constraints(const ConstVectorRef& x, VectorRef g) const override {
    c_.constraints(x, g, ws_);
  }
  const std::vector<int>& jacobian_rows() const override { return c_.jacobian_rows(); }
  const std::vector<int>& jacobian_cols() const override { return c_.jacobian_cols(); }
  void jacobian_values(const ConstVectorRef& x, VectorRef values) const override {
    c_.jacobian_values(x, values, ws_);
  }
  bool has_hessian() const override { return true; }
  const std::vector<int>& hessian_rows() const override { return c_.hessian_rows(); }
  const std::vector<int>& hessian_cols() const override { return c_.hessian_cols(); }
  void hessian_values(const ConstVectorRef& x, double sigma, const ConstVectorRef& lambda,
                      VectorRef values) const override {
    c_.hessian_values(x, sigma, lambda, values, ws_);
  }
  std::string variable_name(int i) const override { return c_.variable_names()[i]; }

 private:
  const Transcription& c_;
  mutable typename Transcription::Workspace ws_;
};

using CollocationNlp = BasicCollocationNlp<Collocation>;
using ParameterizedCollocationNlp = BasicCollocationNlp<ParameterizedCollocation>;

struct MeshRefinementOptions {
  // The largest accepted relative local error of an interval (Collocation::ErrorEstimate), > 0.
  double tolerance = 1e-6;
  // Refined meshes after the first solve, >= 0 (0: solve the given mesh and estimate its error).
  int max_refinements = 8;
  // No refined mesh may exceed this many intervals, >= 1; refinement stops before it would.
  int max_intervals = 5000;
  // The most parts one interval is split into per refinement, >= 2.
  int max_split = 8;
  // The largest accepted relative change of the objective, |J_k - J_{k-1}| / max(1, |J_k|),
  // between the last two meshes, >= 0 (0: not checked). The local error estimate cannot see an
  // optimal control that a polynomial cannot follow inside an interval (a bang-bang switch, the
  // corner where a state constraint becomes active): the dynamics are then solved exactly while
  // the objective is still off. So once the estimate is below `tolerance`, the mesh is halved
  // everywhere and solved again until the objective settles too.
  double objective_tolerance = 1e-6;
  // The error estimate's integrator.
  AdaptiveIntegrationOptions integration;
  // Hermite-Simpson only, unscaled: solve each mesh in the compressed form
  // (updraft/core/compressed_hermite_simpson.hpp: the midpoint states eliminated, the same NLP
  // with multiple shooting's size and sparsity). The solutions, multipliers and error estimates
  // are the separated form's (its midpoint states reconstructed); MeshIteration::variables counts
  // the compressed unknowns. solve_with_mesh_refinement throws std::invalid_argument for another
  // method or a scaled collocation.
  bool compressed = false;
  // Throws std::invalid_argument "MeshRefinementOptions.<field> must be ..., got <value>".
  void validate() const;
};

// One mesh of a refinement.
struct MeshIteration {
  int intervals = 0;
  int variables = 0;
  SolverStatus status = SolverStatus::kInvalidProblem;
  double objective = 0.0;
  double max_error = 0.0;  // of the solution on this mesh
  int iterations = 0;
  double wall_time_s = 0.0;
};

struct MeshRefinementResult {
  SolverResult result;  // the last mesh's solve (its solution is a z of `collocation`, or of
                        // `parameterized` when that is set)
  std::shared_ptr<const Collocation> collocation;  // the last mesh (the free-control collocation)
  // The last mesh when the controls are a parameterization (its base() is `collocation`).
  std::shared_ptr<const ParameterizedCollocation> parameterized;
  std::vector<MeshIteration> history;  // one per mesh solved, in order
  double max_error = 0.0;              // the last mesh's error estimate
  bool mesh_converged = false;         // max_error <= tolerance, the estimate integrated and the
                                // objective settled (MeshRefinementOptions::objective_tolerance)
  std::string message;  // why the refinement stopped
  // The last mesh's costates, path and boundary multipliers and Hamiltonian
  // (updraft/core/collocation_multipliers.hpp): available when the last solve is usable and its
  // backend reports constraint multipliers (Ipopt and the sparse SQP do).
  CollocationMultipliers multipliers;
  // "hermite-simpson, 3 meshes (20 -> 74 intervals): CONVERGED, objective = ..., max error ...".
  std::string brief_report() const;
};

// Solves `initial` from z0 with `solver` (through the scaled view of its
// CollocationOptions::scaling, solve_scaled in nlp_scaling.hpp: the solutions, objectives and
// multipliers are in the OCP's units, each mesh's scales from its own collocation), estimates the
// error, refines the mesh where the error exceeds the tolerance (everywhere, in halves, when only
// the objective has not settled), warm-starts the next mesh from the interpolated solution, and
// repeats until the largest estimate is below the tolerance and the objective has settled, a solve
// is unusable, or a limit is reached. Never throws for solver failures (they end the refinement
// with their status); throws std::invalid_argument for invalid options.
MeshRefinementResult solve_with_mesh_refinement(const Collocation& initial, const Vector& z0,
                                                const NlpSolver& solver,
                                                const MeshRefinementOptions& options = {});
// The same with the controls of a parameterization: theta, p and tf carry over between meshes,
// the states are interpolated; the error estimate integrates under u(t; theta, tf); no scaling;
// the multipliers are the base collocation's (zero on its control-polynomial rows).
MeshRefinementResult solve_with_mesh_refinement(const ParameterizedCollocation& initial,
                                                const Vector& z0, const NlpSolver& solver,
                                                const MeshRefinementOptions& options = {});

}  // namespace updraft
