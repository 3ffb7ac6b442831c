#pragma once
// The closed-cycle glider OCPs of MODELS.md section 4 built directly (without scenario files), for
// tests and benchmarks.

#include <cmath>
#include <memory>
#include <numbers>

#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/glider.hpp"

namespace updraft::testing {

inline double deg(double d) { return d * std::numbers::pi / 180.0; }

inline OcpInfo closed_cycle_info() {
  const double inf = std::numeric_limits<double>::infinity();
  OcpInfo info;
  info.name = "closed cycle";
  info.state_names = glider_state_names();
  info.control_names = glider_control_names();
  info.state_bounds = Bounds::unbounded(6);
  info.state_bounds.lower(kV) = 3.0;
  info.state_bounds.upper(kV) = 30.0;
  info.initial_state_bounds.lower.resize(6);
  info.initial_state_bounds.upper.resize(6);
  info.initial_state_bounds.lower << 0.0, 0.0, 50.0, 3.0, deg(-50), deg(-90);
  info.initial_state_bounds.upper << 0.0, 80.0, 50.0, 30.0, deg(50), deg(90);
  info.control_bounds = Bounds{Eigen::Vector2d(deg(-130), -0.2), Eigen::Vector2d(deg(130), 1.2)};
  info.control_rate_bounds = Bounds{Eigen::Vector2d(deg(-45), -0.5), Eigen::Vector2d(deg(45), 0.5)};
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = Bounds{Vector::Zero(5), Vector::Zero(5)};
  info.path_bounds = Bounds::unbounded(0);
  info.tf_lower = 2.0;
  info.tf_upper = 20.0;
  (void)inf;
  return info;
}

// S1 (single Allen thermal, dpsi = 2 pi) or S2 (plus the Zhao gradient, dpsi = 0).
inline std::shared_ptr<const ClosedCycleOcp> make_cycle_ocp(bool with_gradient,
                                                            double smoothing_m = 0.0) {
  ClosedCycleModel m;
  AllenThermal thermal;
  thermal.smoothing_m = smoothing_m;
  m.wind.add(thermal);
  if (with_gradient) {
    WindGradient gradient;
    gradient.smoothing_m = smoothing_m;
    m.wind.add(gradient);
  }
  m.heading_change_rad = with_gradient ? 0.0 : 2.0 * std::numbers::pi;
  return std::make_shared<ClosedCycleOcp>(m, closed_cycle_info());
}

inline ControlParameterization cycle_controls(bool s2) {
  const OcpInfo info = closed_cycle_info();
  ControlChannelSpec bank{ControlKind::kCubicHermite, 15, true};
  ControlChannelSpec lift = s2 ? ControlChannelSpec{ControlKind::kCubicHermite, 10, true}
                               : ControlChannelSpec{ControlKind::kConstant, 1, false};
  return ControlParameterization({bank, lift}, info.control_bounds, info.control_rate_bounds);
}

// A banked-circle guess: y0 = 20 m, V0 = 9 m/s, level, heading 0, tf = 6 s, bank 40 deg with a
// small sinusoidal variation, CL 1.0.
inline Vector cycle_guess(const SingleShooting& ss, bool s2) {
  Vector x0(6);
  x0 << 0.0, 20.0, 50.0, 9.0, 0.0, 0.0;
  Vector theta(ss.controls().num_parameters());
  const int nb = 15;
  for (int j = 0; j < nb; ++j) {
    theta(2 * j) = deg(40) + deg(5) * std::sin(2 * std::numbers::pi * j / nb);
    theta(2 * j + 1) = deg(3) * std::cos(2 * std::numbers::pi * j / nb);
  }
  if (s2) {
    for (int j = 0; j < 10; ++j) {
      theta(2 * nb + 2 * j) = 1.0 - 0.05 * std::cos(2 * std::numbers::pi * j / 10);
      theta(2 * nb + 2 * j + 1) = 0.02;
    }
  } else {
    theta(2 * nb) = 1.0;
  }
  return ss.layout().pack(x0, theta, Vector(), 6.0);
}

// The guesses measured best for the solvers (docs/best_cycles.md): S1 a level circle of constant
// 20 deg bank from y0 = 0 (V0 = 9 m/s, psi0 = 0, CL 1.0, tf = 2 pi V0 / (g tan 20 deg) = 15.83 s,
// so the heading change is 2 pi); S2 a figure eight, bank 45 deg sin(2 pi t / tf) with
// tf = 12 s, y0 = 40 m, V0 = 10 m/s, CL 1.0 (heading change 0).
inline Vector soaring_guess(const SingleShooting& ss, bool s2) {
  const int nb = 15;
  Vector theta = Vector::Zero(ss.controls().num_parameters());
  Vector x0(6);
  double tf;
  if (s2) {
    tf = 12.0;
    x0 << 0.0, 40.0, 50.0, 10.0, 0.0, 0.0;
    for (int j = 0; j < nb; ++j) {
      const double a = 2 * std::numbers::pi * j / nb;
      theta(2 * j) = deg(45) * std::sin(a);
      theta(2 * j + 1) = deg(45) * 2 * std::numbers::pi / tf * std::cos(a);
    }
    for (int j = 0; j < 10; ++j) theta(2 * nb + 2 * j) = 1.0;
  } else {
    const double v0 = 9.0;
    tf = 2 * std::numbers::pi * v0 / (9.81 * std::tan(deg(20)));
    x0 << 0.0, 0.0, 50.0, v0, 0.0, 0.0;
    for (int j = 0; j < nb; ++j) theta(2 * j) = deg(20);
    theta(2 * nb) = 1.0;
  }
  return ss.layout().pack(x0, theta, Vector(), tf);
}

}  // namespace updraft::testing
