#pragma once
// A periodic tracking problem with a static parameter, posed for the catalogue (no published
// value is quoted: the optimum is derived below, analytically):
//   minimize   J = integral_0^1 [ (x - sin(w t))^2 / 2 + u^2 / 2 ] dt + (p - 1)^2 / 2
//   subject to x' = u + p,  x(1) = x(0) (periodic, x(0) free),  p a free static parameter,
// with w = 2 pi. Periodicity forces the mean of u to be -p, so u = v - p with v of zero mean
// and integral u^2 = integral v^2 + p^2: p minimizes p^2 / 2 + (p - 1)^2 / 2, p* = 1/2, adding
// 1/4. The rest is the periodic tracking of sin(w t) by x' = v: with x = a sin(w t) + b cos(w t)
// (+ c, which costs nothing and is 0 at the optimum, as the mean of sin is 0), the cost is
// [(a - 1)^2 + b^2 + w^2 (a^2 + b^2)] / 4, least at b = 0, a = 1 / (1 + w^2), where it is
// w^2 / (4 (1 + w^2)). The problem is convex (linear dynamics, convex cost), so
//   J* = 1/4 + w^2 / (4 (1 + w^2)) = 0.49382423786..., p* = 1/2,
//   x*(t) = sin(w t) / (1 + w^2), u*(t) = w cos(w t) / (1 + w^2) - 1/2.

#include <cmath>
#include <limits>
#include <numbers>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/problems/reference/reference_problem.hpp"

namespace updraft::reference {

struct PeriodicTrackingModel : NoPathConstraints {
  static constexpr int kNx = 1, kNu = 1, kNp = 1, kNb = 1, kNc = 0;
  static constexpr bool kHasRunningCost = true;
  double w = 2.0 * std::numbers::pi;
  template <class T>
  void dynamics(const T&, const Vec<T, 1>&, const Vec<T, 1>& u, const Vec<T, 1>& p,
                Vec<T, 1>& xdot) const {
    xdot(0) = u(0) + p(0);
  }
  template <class T>
  T running_cost(const T& t, const Vec<T, 1>& x, const Vec<T, 1>& u, const Vec<T, 1>&) const {
    using std::sin;
    const T e = x(0) - sin(w * t);
    return 0.5 * e * e + 0.5 * u(0) * u(0);
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, PeriodicTrackingModel>& z) const {
    return 0.5 * (z.p(0) - 1.0) * (z.p(0) - 1.0);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, PeriodicTrackingModel>& z, Vec<T, 1>& b) const {
    b(0) = z.xf(0) - z.x0(0);
  }
};

inline double periodic_tracking_optimum(double w) { return 0.25 + w * w / (4.0 * (1.0 + w * w)); }

inline ReferenceProblem periodic_tracking(int steps) {
  OcpInfo info = reference_info("periodic-tracking", {"x"}, {"u"});
  info.parameter_names = {"p"};
  info.initial_state_bounds = Bounds{Vector::Constant(1, -10.0), Vector::Constant(1, 10.0)};
  info.control_bounds = Bounds{Vector::Constant(1, -20.0), Vector::Constant(1, 20.0)};
  info.parameter_bounds = Bounds{Vector::Constant(1, -10.0), Vector::Constant(1, 10.0)};
  info.boundary_bounds = Bounds{Vector::Zero(1), Vector::Zero(1)};
  info.tf_lower = info.tf_upper = 1.0;
  PeriodicTrackingModel model;
  ReferenceProblem p = reference_problem(model, info, steps);
  // v = [x0, u_0..u_{steps-1}, p]: x0 = 0, u = 0, p = 0 (tf fixed).
  p.single_shooting_guess = Vector::Zero(1 + steps + 1);
  p.node_state_guess = Matrix::Zero(steps + 1, 1);
  p.reference_objective = periodic_tracking_optimum(model.w);
  p.relative_tolerance = 1e-4;
  p.reference_kind = "continuous optimum (periodic, static parameter, analytic)";
  p.source = "analytic: periodic linear-quadratic tracking, derived in the header";
  return p;
}

}  // namespace updraft::reference
