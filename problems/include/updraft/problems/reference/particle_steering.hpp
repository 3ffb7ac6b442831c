#pragma once
// Particle steering in its COPS form (Dolan, More & Munson, COPS 3.0, ANL/MCS-TM-273 (2004),
// problem "steering"; Bryson & Ho 1975, sec. 2.4, linear tangent steering):
//   minimize   tf
//   subject to x1' = x3, x2' = x4, x3' = a cos(u), x4' = a sin(u),  a = 100,
//              x(0) = 0, x2(tf) = 5, x3(tf) = 45, x4(tf) = 0 (x1(tf) free), |u| <= pi / 2.
// COPS reports tf = 0.554577 (nh = 200; the same to 6 digits for nh = 50..400). Guess (COPS):
// u = 0, tf = 1, node states interpolated linearly to the final values.

#include <numbers>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/problems/reference/reference_problem.hpp"

namespace updraft::reference {

struct ParticleSteeringModel : NoPathConstraints {
  static constexpr int kNx = 4, kNu = 1, kNp = 0, kNb = 3, kNc = 0;
  double a = 100.0;
  template <class T>
  void dynamics(const T&, const Vec<T, 4>& x, const Vec<T, 1>& u, const Vec<T, 0>&,
                Vec<T, 4>& xdot) const {
    using std::cos;
    using std::sin;
    xdot(0) = x(2);
    xdot(1) = x(3);
    xdot(2) = a * cos(u(0));
    xdot(3) = a * sin(u(0));
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, ParticleSteeringModel>& z) const {
    return z.tf;
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, ParticleSteeringModel>& z, Vec<T, 3>& b) const {
    b(0) = z.xf(1) - 5.0;
    b(1) = z.xf(2) - 45.0;
    b(2) = z.xf(3);
  }
};

inline ReferenceProblem particle_steering(int steps) {
  const double half_pi = std::numbers::pi / 2;
  OcpInfo info = reference_info("particle-steering", {"x1", "x2", "x3", "x4"}, {"u"});
  info.initial_state_bounds = Bounds::fixed(Eigen::Vector4d::Zero());
  info.control_bounds = Bounds{Vector::Constant(1, -half_pi), Vector::Constant(1, half_pi)};
  info.boundary_bounds = Bounds{Vector::Zero(3), Vector::Zero(3)};
  info.tf_lower = 0.05;
  info.tf_upper = 5.0;
  ReferenceProblem p = reference_problem(ParticleSteeringModel{}, info, steps);
  p.single_shooting_guess = Vector::Zero(steps + 1);
  p.single_shooting_guess(steps) = 1.0;
  p.node_state_guess =
      linear_node_states(Eigen::Vector4d::Zero(), Eigen::Vector4d(0.0, 5.0, 45.0, 0.0), steps);
  p.reference_objective = 0.554577;
  p.relative_tolerance = 1e-5;  // COPS prints 6 digits
  p.reference_kind = "COPS 3.0 value (6 digits), nh = 200";
  p.source = "Dolan, More & Munson, COPS 3.0, ANL/MCS-TM-273 (2004), particle steering";
  return p;
}

}  // namespace updraft::reference
