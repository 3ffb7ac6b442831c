// Builds the S1 closed-cycle problem from the public API of an installed updraft, simulates a
// banked circle, and prints its altitude change and the adjoint gradient's norm.

#include <cstdio>
#include <memory>
#include <numbers>

#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/glider.hpp"

int main() {
  using namespace updraft;
  const double deg = std::numbers::pi / 180.0;
  ClosedCycleModel model;
  model.wind.add(AllenThermal{});
  model.heading_change_rad = 2.0 * std::numbers::pi;

  OcpInfo info;
  info.state_names = glider_state_names();
  info.control_names = glider_control_names();
  info.state_bounds = Bounds::unbounded(6);
  info.initial_state_bounds = Bounds::unbounded(6);
  info.initial_state_bounds.lower(kX) = info.initial_state_bounds.upper(kX) = 0.0;
  info.initial_state_bounds.lower(kH) = info.initial_state_bounds.upper(kH) = 50.0;
  info.control_bounds = Bounds{Eigen::Vector2d(-130 * deg, -0.2), Eigen::Vector2d(130 * deg, 1.2)};
  info.control_rate_bounds = Bounds{Eigen::Vector2d(-45 * deg, -0.5), Eigen::Vector2d(45 * deg, 0.5)};
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = Bounds{Eigen::VectorXd::Zero(5), Eigen::VectorXd::Zero(5)};
  info.path_bounds = Bounds::unbounded(0);
  info.tf_lower = 2.0;
  info.tf_upper = 20.0;
  auto ocp = std::make_shared<ClosedCycleOcp>(model, info);

  ControlParameterization controls(
      {{ControlKind::kCubicHermite, 15, true}, {ControlKind::kConstant, 1, false}},
      info.control_bounds, info.control_rate_bounds);
  SingleShooting ss(ocp, controls, 200);
  Eigen::VectorXd x0(6);
  x0 << 0.0, 20.0, 50.0, 9.0, 0.0, 0.0;
  const Eigen::VectorXd v =
      ss.layout().pack(x0, controls.constant(Eigen::Vector2d(40 * deg, 1.0)), Eigen::VectorXd(), 6.0);
  const Trajectory tr = ss.simulate(v);
  auto ws = ss.make_workspace();
  Eigen::VectorXd gradient(v.size());
  ss.objective_gradient(v, gradient, ws);
  std::printf("variables %d altitude_gain_m %.6f gradient_norm %.6f\n", ss.num_variables(),
              tr.x(200, kH) - tr.x(0, kH), gradient.norm());
  return 0;
}
