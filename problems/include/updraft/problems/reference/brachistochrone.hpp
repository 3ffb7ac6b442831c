#pragma once
// Brachistochrone to (2, 2) (y downward), g = 9.8 (e.g. GPOPS-II and PSOPT examples):
//   minimize   tf
//   subject to x' = v sin(theta), y' = v cos(theta), v' = g cos(theta),
//              x(0) = y(0) = v(0) = 0, x(tf) = 2, y(tf) = 2.
// Optimum: the cycloid x = R (phi - sin phi), y = R (1 - cos phi) through (2, 2):
// phi* = 2.41201114391, R = 1.14583407506, t* = phi* sqrt(R / g) = 0.8247591431566.

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/problems/reference/reference_problem.hpp"

namespace updraft::reference {

struct BrachistochroneModel : NoPathConstraints {
  static constexpr int kNx = 3, kNu = 1, kNp = 0, kNb = 2, kNc = 0;
  double g = 9.8;
  double x_final = 2.0;
  double y_final = 2.0;
  template <class T>
  void dynamics(const T&, const Vec<T, 3>& x, const Vec<T, 1>& u, const Vec<T, 0>&,
                Vec<T, 3>& xdot) const {
    using std::cos;
    using std::sin;
    xdot(0) = x(2) * sin(u(0));
    xdot(1) = x(2) * cos(u(0));
    xdot(2) = g * cos(u(0));
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, BrachistochroneModel>& z) const {
    return z.tf;
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, BrachistochroneModel>& z, Vec<T, 2>& b) const {
    b(0) = z.xf(0) - x_final;
    b(1) = z.xf(1) - y_final;
  }
};

inline ReferenceProblem brachistochrone(int steps) {
  OcpInfo info = reference_info("brachistochrone", {"x", "y", "v"}, {"theta"});
  info.initial_state_bounds = Bounds::fixed(Eigen::Vector3d::Zero());
  info.control_bounds = Bounds{Vector::Constant(1, -0.5), Vector::Constant(1, 3.5)};
  info.boundary_bounds = Bounds{Vector::Zero(2), Vector::Zero(2)};
  info.tf_lower = 0.1;
  info.tf_upper = 5.0;
  ReferenceProblem p = reference_problem(BrachistochroneModel{}, info, steps);
  p.single_shooting_guess = Vector::Constant(steps + 1, 0.8);  // theta = 0.8 rad
  p.single_shooting_guess(steps) = 1.0;                        // tf
  p.node_state_guess = linear_node_states(Eigen::Vector3d::Zero(),
                                          Eigen::Vector3d(2.0, 2.0, std::sqrt(2 * 9.8 * 2)), steps);
  p.reference_objective = 0.8247591431566249;
  p.relative_tolerance = 1e-4;
  p.reference_kind = "continuous optimum (cycloid)";
  p.source = "Bernoulli (1696); cycloid through (2, 2) solved to 1e-15 (see header)";
  return p;
}

}  // namespace updraft::reference
