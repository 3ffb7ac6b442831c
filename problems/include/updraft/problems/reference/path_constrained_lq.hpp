#pragma once
// A scalar linear-quadratic problem whose path constraint is active along an arc, posed for the
// catalogue (its optimum derived below, analytically; the form is that of the first-order state
// constraints of Bryson & Ho, Applied Optimal Control, 1975, ch. 3):
//   minimize   J = integral_0^2 (x^2 + u^2) / 2 dt
//   subject to x' = u, x(0) = 1, x(2) = 1, and the path constraint c(x) = x >= a = 0.7.
// Without the constraint x = cosh(t - 1) / cosh(1) dips to 0.648 < a, so the constraint holds
// on an arc [t1, 2 - t1] where x = a, u = 0. Off the arc x'' = x (Euler-Lagrange), and at a
// first-order constraint's junction x' is continuous (x'(t1) = 0), so x = a cosh(t - t1) on
// [0, t1] with a cosh(t1) = 1: t1 = acosh(1 / a) = 0.8955880995... The cost of the two
// unconstrained arcs is a^2 sinh(2 t1) / 2 = sqrt(1 - a^2), that of the constrained arc
// a^2 (1 - t1), so
//   J* = sqrt(1 - a^2) + a^2 (1 - acosh(1 / a)) = 0.76530467408...
// The multiplier density of the constraint along the arc is a > 0 and the problem is convex, so
// this is the global optimum.

#include <cmath>
#include <limits>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/problems/reference/reference_problem.hpp"

namespace updraft::reference {

struct PathConstrainedLqModel {
  static constexpr int kNx = 1, kNu = 1, kNp = 0, kNb = 1, kNc = 1;
  static constexpr bool kHasRunningCost = true;
  template <class T>
  void dynamics(const T&, const Vec<T, 1>&, const Vec<T, 1>& u, const Vec<T, 0>&,
                Vec<T, 1>& xdot) const {
    xdot(0) = u(0);
  }
  template <class T>
  T running_cost(const T&, const Vec<T, 1>& x, const Vec<T, 1>& u, const Vec<T, 0>&) const {
    return 0.5 * (x(0) * x(0) + u(0) * u(0));
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, PathConstrainedLqModel>&) const {
    return T(0.0);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, PathConstrainedLqModel>& z,
                            Vec<T, 1>& b) const {
    b(0) = z.xf(0);
  }
  template <class T>
  void path_constraints(const T&, const Vec<T, 1>& x, const Vec<T, 1>&, const Vec<T, 0>&,
                        Vec<T, 1>& c) const {
    c(0) = x(0);
  }
};

inline double path_constrained_lq_optimum(double a) {
  return std::sqrt(1.0 - a * a) + a * a * (1.0 - std::acosh(1.0 / a));
}

inline ReferenceProblem path_constrained_lq(int steps) {
  const double a = 0.7;
  const double inf = std::numeric_limits<double>::infinity();
  OcpInfo info = reference_info("path-constrained-lq", {"x"}, {"u"});
  info.initial_state_bounds = Bounds::fixed(Vector::Constant(1, 1.0));
  info.boundary_bounds = Bounds{Vector::Constant(1, 1.0), Vector::Constant(1, 1.0)};
  info.path_bounds = Bounds{Vector::Constant(1, a), Vector::Constant(1, inf)};
  info.tf_lower = info.tf_upper = 2.0;
  ReferenceProblem p = reference_problem(PathConstrainedLqModel{}, info, steps);
  p.single_shooting_guess = Vector::Zero(steps);  // u = 0: x = 1 throughout (feasible)
  p.node_state_guess = Matrix::Constant(steps + 1, 1, 1.0);
  p.reference_objective = path_constrained_lq_optimum(a);
  p.relative_tolerance = 1e-4;
  p.reference_kind = "continuous optimum (path constraint active on an arc, analytic)";
  p.source = "analytic: first-order state constraint x >= 0.7, derived in the header";
  return p;
}

}  // namespace updraft::reference
