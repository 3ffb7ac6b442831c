#pragma once
// ShootingBoxProblem: a single-shooting transcription (updraft/core/single_shooting.hpp) of a
// penalty-form OCP (updraft/core/penalty.hpp) seen as a BoxProblem, so that PSO, DS and the hybrid
// search can solve optimal-control problems.
//
//   J(v) = SingleShooting::objective(v)   (cost of the PenaltyOcp: objective + penalties)
//        + the control-bound penalty P(v) below
//   dJ/dv by one adjoint sweep (SingleShooting::objective_gradient): exact, no finite differences.
//
// Control bounds at every instant (updraft/core/control_bounds.hpp). The box of the unknowns holds
// the Hermite node values and node rates only; between the nodes a segment can overshoot. Box
// solvers get the continuous bounds as an exterior quadratic penalty on the rows r of
// ControlBoundConstraints (segment extremes of values and rates, piecewise-constant jumps):
//   P(v) = weight sum_r (e_r / (relative_scale m_r))^2,
//   e_r = how far row r exceeds its bound tightened by relative_margin m_r (0 inside),
//   m_r = max(1, |bound_r|) (the bound's magnitude, in its own unit).
// The margin keeps the true bound where the exterior penalty, at its optimum, still exceeds the
// tightened one a little (as the airspeed margin of the penalty form does).
//
// Variables. With VariableScaling::kNone the solver sees the shooting unknowns v directly
// (v = [x0 free components, theta, tf], in the units of the OCP: m, m/s, rad, rad/s, 1/s, s).
// With kUnitBox it sees y in [0, 1]^n, v = lower + y .* (upper - lower) per component with a finite,
// non-zero bound width (other components pass through unscaled), and dJ/dy = dJ/dv .* width.
// to_shooting() / from_shooting() convert. PSO is invariant to this scaling (it works in fractions
// of the bound widths anyway); for DS kUnitBox with DsScaling::kIdentity is the same as kNone with
// DsScaling::kBoundWidth up to the step length, so kNone is the default.
//
// Thread safety: value() and value_and_gradient() may be called concurrently. Each call leases a
// SingleShooting::Workspace from a small pool guarded by a mutex; the pool grows to the largest
// number of concurrent callers and is then reused, so steady-state evaluations do not allocate.

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "updraft/core/control_bounds.hpp"
#include "updraft/core/penalty.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/solvers/problem.hpp"

namespace updraft {

enum class VariableScaling { kNone, kUnitBox };

struct ControlBoundPenalty {
  double weight = 1.0;            // cost of a violation of relative_scale m_r, >= 0 (0 = off)
  double relative_scale = 0.01;   // > 0
  double relative_margin = 1e-3;  // >= 0
  // Throws std::invalid_argument "ControlBoundPenalty.<field> must be ..., got <v>".
  void validate() const;
};

class ShootingBoxProblem : public BoxProblem {
 public:
  // From an existing transcription (normally of a PenaltyOcp; any OCP works, but its boundary and
  // path constraints are then ignored).
  explicit ShootingBoxProblem(std::shared_ptr<const SingleShooting> shooting,
                              VariableScaling scaling = VariableScaling::kNone,
                              ControlBoundPenalty control_penalty = {});
  // Builds PenaltyOcp(ocp, weights) and SingleShooting(penalty, controls, steps).
  ShootingBoxProblem(std::shared_ptr<const Ocp> ocp, const PenaltyWeights& weights,
                     ControlParameterization controls, int steps,
                     VariableScaling scaling = VariableScaling::kNone,
                     ControlBoundPenalty control_penalty = {});
  ~ShootingBoxProblem() override;

  int num_variables() const override { return shooting_->num_variables(); }
  const Bounds& bounds() const override { return bounds_; }
  double value(const ConstVectorRef& y) const override;
  double value_and_gradient(const ConstVectorRef& y, VectorRef g) const override;
  bool has_gradient() const override { return true; }
  // The shooting layout's names ("x0.V", "phi.value[3]", "tf", ...).
  std::string variable_name(int i) const override;

  const SingleShooting& shooting() const { return *shooting_; }
  const std::shared_ptr<const SingleShooting>& shooting_ptr() const { return shooting_; }
  VariableScaling scaling() const { return scaling_; }
  const ControlBoundPenalty& control_penalty() const { return control_penalty_; }
  // P(v) of the shooting unknowns v, and its gradient added to grad (if not null).
  double control_bound_penalty(const ConstVectorRef& v, Vector* grad) const;
  // Solver variables y -> shooting unknowns v, and back.
  Vector to_shooting(const ConstVectorRef& y) const;
  Vector from_shooting(const ConstVectorRef& v) const;
  // Number of workspaces created so far (for tests of the no-allocation claim).
  int workspaces_created() const;

 private:
  struct Slot;
  class Lease;
  Slot* acquire() const;
  void release(Slot* slot) const;
  void init();
  double penalty_at(const Vector& theta, double tf, Vector* grad) const;

  std::shared_ptr<const SingleShooting> shooting_;
  VariableScaling scaling_;
  ControlBoundPenalty control_penalty_;
  ControlBoundConstraints control_rows_;
  Vector row_lower_, row_upper_, row_scale_;  // tightened bounds, relative_scale m_r
  Bounds bounds_;  // of the solver variables
  Vector offset_, width_;  // v = offset_ + width_ .* y (kUnitBox); unused for kNone
  mutable std::mutex mutex_;
  mutable std::vector<std::unique_ptr<Slot>> all_;
  mutable std::vector<Slot*> free_;
};

}  // namespace updraft
