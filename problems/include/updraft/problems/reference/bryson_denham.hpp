#pragma once
// Bryson-Denham problem with a state inequality (Bryson & Ho, Applied Optimal Control, 1975,
// section 3.11, example 1; also GPOPS-II / PSOPT examples):
//   minimize   J = integral_0^1 u^2 / 2 dt
//   subject to x' = v, v' = u, x(0) = 0, v(0) = 1, x(1) = 0, v(1) = -1,  x(t) <= l = 1/9.
// For l <= 1/6 the optimum is J* = 4 / (9 l) = 4 (a boundary arc on [3l, 1 - 3l]).
// State path box x <= l (imposed at the RK4 nodes by multiple shooting).

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/problems/reference/reference_problem.hpp"

namespace updraft::reference {

struct BrysonDenhamModel : DoubleIntegratorDynamics, NoPathConstraints {
  static constexpr int kNx = 2, kNu = 1, kNp = 0, kNb = 2, kNc = 0;
  static constexpr bool kHasRunningCost = true;
  template <class T>
  T running_cost(const T&, const Vec<T, 2>&, const Vec<T, 1>& u, const Vec<T, 0>&) const {
    return 0.5 * u(0) * u(0);
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, BrysonDenhamModel>&) const {
    return T(0.0);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, BrysonDenhamModel>& z, Vec<T, 2>& b) const {
    b(0) = z.xf(0);
    b(1) = z.xf(1) + 1.0;
  }
};

inline ReferenceProblem bryson_denham(int steps, double l = 1.0 / 9.0) {
  const double inf = std::numeric_limits<double>::infinity();
  OcpInfo info = reference_info("bryson-denham", {"x", "v"}, {"u"});
  info.state_bounds = Bounds{Eigen::Vector2d(-inf, -inf), Eigen::Vector2d(l, inf)};
  info.initial_state_bounds = Bounds::fixed(Eigen::Vector2d(0.0, 1.0));
  info.boundary_bounds = Bounds{Vector::Zero(2), Vector::Zero(2)};
  info.tf_lower = info.tf_upper = 1.0;
  ReferenceProblem p = reference_problem(BrysonDenhamModel{}, info, steps);
  p.single_shooting_guess = Vector::Zero(steps);  // u = 0 (x0 and tf fixed)
  p.node_state_guess =
      linear_node_states(Eigen::Vector2d(0.0, 1.0), Eigen::Vector2d(0.0, -1.0), steps);
  p.reference_objective = 4.0 / (9.0 * l);
  p.relative_tolerance = 1e-4;
  p.reference_kind = "continuous optimum 4 / (9 l)";
  p.source = "Bryson & Ho, Applied Optimal Control (1975), sec. 3.11";
  return p;
}

}  // namespace updraft::reference
