#pragma once
// Minimum-time transfer of a double integrator to rest, the classic bang-bang example of
// Pontryagin's principle (Bryson & Ho, Applied Optimal Control, 1975; Kirk, Optimal Control
// Theory, 1970, ch. 5):
//   minimize   J = tf
//   subject to x' = v, v' = u, |u| <= u_max,
//              x(0) = x0, v(0) = 0, x(tf) = 0, v(tf) = 0, tf free,
// here from x0 = 1000 m with u_max = 1 m/s^2: a minimum-time problem with a large fixed initial
// state. Pontryagin's principle gives the bang-bang control u = -u_max on [0, tf/2], +u_max on
// [tf/2, tf] (one switch, at the half-way point x = x0 / 2), so x0 / 2 = u_max (tf/2)^2 / 2 and
//   tf* = 2 sqrt(x0 / u_max) = 2 sqrt(1000) = 63.245553203367586 s.

#include <cmath>
#include <limits>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/problems/reference/reference_problem.hpp"

namespace updraft::reference {

struct MinTimeDoubleIntegratorModel : DoubleIntegratorDynamics, NoPathConstraints {
  static constexpr int kNx = 2, kNu = 1, kNp = 0, kNb = 2, kNc = 0;
  static constexpr bool kHasRunningCost = false;
  template <class T>
  T boundary_cost(const BoundaryPoint<T, MinTimeDoubleIntegratorModel>& z) const {
    return z.tf;
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, MinTimeDoubleIntegratorModel>& z,
                            Vec<T, 2>& b) const {
    b(0) = z.xf(0);
    b(1) = z.xf(1);
  }
};

inline ReferenceProblem min_time_double_integrator(int steps) {
  const double x0 = 1000.0, u_max = 1.0;
  OcpInfo info = reference_info("min-time-double-integrator", {"x", "v"}, {"u"});
  info.initial_state_bounds = Bounds::fixed(Eigen::Vector2d(x0, 0.0));
  info.control_bounds = Bounds{Vector::Constant(1, -u_max), Vector::Constant(1, u_max)};
  info.boundary_bounds = Bounds{Vector::Zero(2), Vector::Zero(2)};
  info.tf_lower = 1.0;
  info.tf_upper = 200.0;
  ReferenceProblem p = reference_problem(MinTimeDoubleIntegratorModel{}, info, steps);
  const double tf_guess = 80.0;
  p.single_shooting_guess = Vector::Zero(steps + 1);  // u = 0
  p.single_shooting_guess(steps) = tf_guess;
  // A state guess that moves: x falling linearly, v = -x0 / tf_guess.
  p.node_state_guess = linear_node_states(Eigen::Vector2d(x0, 0.0), Eigen::Vector2d::Zero(), steps);
  for (int k = 1; k < steps; ++k) p.node_state_guess(k, 1) = -x0 / tf_guess;
  p.reference_objective = 2.0 * std::sqrt(x0 / u_max);
  p.relative_tolerance = 1e-4;
  p.reference_kind = "continuous optimum (bang-bang, analytic)";
  p.source = "Bryson & Ho (1975), Kirk (1970): tf* = 2 sqrt(x0 / u_max), analytic";
  return p;
}

}  // namespace updraft::reference
