#pragma once
// Goddard rocket in its COPS form (Dolan, More & Munson, "Benchmarking optimization software with
// COPS 3.0", ANL/MCS-TM-273, 2004, problem "goddard"; Bryson, Dynamic Optimization, 1999):
//   maximize   h(tf)                  (here: minimize J = -h(tf))
//   subject to h' = v, v' = (T - D(h, v)) / m - g(h), m' = -T / c,
//              D = Dc v^2 exp(-hc (h - h0) / h0), g = g0 (h0 / h)^2,
//              h(0) = 1, v(0) = 0, m(0) = 1, m(tf) = mf = 0.6, 0 <= T <= Tmax = 3.5,
//              h >= h0, v >= 0, mf <= m <= m0, tf free;
//   g0 = 1, hc = 500, c = 0.5 sqrt(g0 h0), Dc = 0.5 vc m0 / g0 with vc = 620.
// COPS reports h(tf) = 1.01283 for nh = 50..400 (the thrust has a singular arc; the optimum is
// insensitive to the mesh at this precision). Guess as COPS: h = 1, v = s (1 - s), m linear,
// T = Tmax / 2 with s = t / tf, tf = 1 (COPS: step = 1 / nh).

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/problems/reference/reference_problem.hpp"

namespace updraft::reference {

struct GoddardModel : NoPathConstraints {
  static constexpr int kNx = 3, kNu = 1, kNp = 0, kNb = 1, kNc = 0;
  double h0 = 1.0, g0 = 1.0, hc = 500.0, c = 0.5, dc = 310.0, mf = 0.6;
  template <class T>
  void dynamics(const T&, const Vec<T, 3>& x, const Vec<T, 1>& u, const Vec<T, 0>&,
                Vec<T, 3>& xdot) const {
    using std::exp;
    const T drag = dc * x(1) * x(1) * exp(-hc * (x(0) - h0) / h0);
    const T gravity = g0 * (h0 / x(0)) * (h0 / x(0));
    xdot(0) = x(1);
    xdot(1) = (u(0) - drag) / x(2) - gravity;
    xdot(2) = -u(0) / c;
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, GoddardModel>& z) const {
    return -z.xf(0);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, GoddardModel>& z, Vec<T, 1>& b) const {
    b(0) = z.xf(2) - mf;
  }
};

inline ReferenceProblem goddard(int steps) {
  const double inf = std::numeric_limits<double>::infinity();
  GoddardModel model;
  const double tmax = 3.5;
  OcpInfo info = reference_info("goddard", {"h", "v", "m"}, {"T"});
  info.state_bounds = Bounds{Eigen::Vector3d(1.0, 0.0, model.mf), Eigen::Vector3d(inf, inf, 1.0)};
  info.initial_state_bounds = Bounds::fixed(Eigen::Vector3d(1.0, 0.0, 1.0));
  info.control_bounds = Bounds{Vector::Constant(1, 0.0), Vector::Constant(1, tmax)};
  info.boundary_bounds = Bounds{Vector::Zero(1), Vector::Zero(1)};
  info.tf_lower = 0.01;
  info.tf_upper = 1.0;
  ReferenceProblem p = reference_problem(model, info, steps);
  p.single_shooting_guess = Vector::Constant(steps + 1, tmax / 2);
  p.single_shooting_guess(steps) = 1.0;
  p.node_state_guess.resize(steps + 1, 3);
  for (int k = 0; k <= steps; ++k) {
    const double s = static_cast<double>(k) / steps;
    p.node_state_guess.row(k) << 1.0, s * (1.0 - s), (model.mf - 1.0) * s + 1.0;
  }
  p.reference_objective = -1.01283;
  p.relative_tolerance = 1e-5;  // COPS prints 6 digits
  p.reference_kind = "COPS 3.0 value (6 digits), nh = 400";
  p.source = "Dolan, More & Munson, COPS 3.0, ANL/MCS-TM-273 (2004), Goddard rocket";
  return p;
}

}  // namespace updraft::reference
