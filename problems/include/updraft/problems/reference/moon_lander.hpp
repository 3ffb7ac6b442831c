#pragma once
// Minimum-fuel soft landing (Meditch, "On the problem of optimal thrust programming for a lunar
// soft landing", IEEE Trans. Automatic Control 9(4), 1964; also a PSOPT and GPOPS-II example):
//   minimize   J = integral_0^tf u dt
//   subject to h' = v, v' = -g + u, 0 <= u <= u_max, h >= 0,
//              h(0) = h0, v(0) = v0, h(tf) = 0, v(tf) = 0, tf free,
// here from h0 = 1000 m, v0 = -50 m/s under the Moon's g = 1.62 m/s^2 with u_max = 5 m/s^2:
// large fixed initial states and a free final time. The optimum is bang-bang: a free fall for
// s seconds, then full thrust until touchdown. With a = u_max - g, s solves
//   g u_max s^2 - 2 v0 u_max s + v0^2 - 2 a h0 = 0,
// and J* = u_max (g s - v0) / a (the burn's length times u_max), tf* = s + (g s - v0) / a.

#include <cmath>
#include <limits>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/problems/reference/reference_problem.hpp"

namespace updraft::reference {

struct MoonLanderModel : NoPathConstraints {
  static constexpr int kNx = 2, kNu = 1, kNp = 0, kNb = 2, kNc = 0;
  static constexpr bool kHasRunningCost = true;
  double g = 1.62;
  template <class T>
  void dynamics(const T&, const Vec<T, 2>& x, const Vec<T, 1>& u, const Vec<T, 0>&,
                Vec<T, 2>& xdot) const {
    xdot(0) = x(1);
    xdot(1) = u(0) - g;
  }
  template <class T>
  T running_cost(const T&, const Vec<T, 2>&, const Vec<T, 1>& u, const Vec<T, 0>&) const {
    return u(0);
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, MoonLanderModel>&) const {
    return T(0.0);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, MoonLanderModel>& z, Vec<T, 2>& b) const {
    b(0) = z.xf(0);
    b(1) = z.xf(1);
  }
};

// The analytic optimum (J*, tf*) of the landing from (h0, v0) (see the header).
struct MoonLanderOptimum {
  double fuel = 0.0;
  double tf = 0.0;
};
inline MoonLanderOptimum moon_lander_optimum(double h0, double v0, double g, double u_max) {
  const double a = u_max - g;
  const double qa = g * u_max, qb = -2.0 * v0 * u_max, qc = v0 * v0 - 2.0 * a * h0;
  const double s = (-qb + std::sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa);
  const double burn = (g * s - v0) / a;
  return {u_max * burn, s + burn};
}

inline ReferenceProblem moon_lander(int steps) {
  const double h0 = 1000.0, v0 = -50.0, g = 1.62, u_max = 5.0;
  const double inf = std::numeric_limits<double>::infinity();
  OcpInfo info = reference_info("moon-lander", {"h", "v"}, {"u"});
  info.state_bounds = Bounds{Eigen::Vector2d(0.0, -inf), Eigen::Vector2d(inf, inf)};
  info.initial_state_bounds = Bounds::fixed(Eigen::Vector2d(h0, v0));
  info.control_bounds = Bounds{Vector::Constant(1, 0.0), Vector::Constant(1, u_max)};
  info.boundary_bounds = Bounds{Vector::Zero(2), Vector::Zero(2)};
  info.tf_lower = 1.0;
  info.tf_upper = 100.0;
  MoonLanderModel model;
  model.g = g;
  ReferenceProblem p = reference_problem(model, info, steps);
  const double tf_guess = 30.0;
  p.single_shooting_guess = Vector::Constant(steps + 1, g);  // hover thrust
  p.single_shooting_guess(steps) = tf_guess;
  p.node_state_guess = linear_node_states(Eigen::Vector2d(h0, v0), Eigen::Vector2d::Zero(), steps);
  p.reference_objective = moon_lander_optimum(h0, v0, g, u_max).fuel;
  p.relative_tolerance = 1e-4;
  p.reference_kind = "continuous optimum (bang-bang, analytic)";
  p.source = "Meditch, IEEE Trans. Automatic Control 9(4), 1964 (optimum solved in the header)";
  return p;
}

}  // namespace updraft::reference
