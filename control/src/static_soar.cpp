// Circle guidance, the two-thermal mission and the trade studies.

#include "updraft/control/static_soar.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "updraft/core/stop_request.hpp"

namespace updraft::control {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

[[noreturn]] void fail(const char* field, const std::string& requirement, double value) {
  throw std::invalid_argument(std::string("guidance: ") + field + " must be " + requirement +
                              ", got " + wind_detail::format_value(value));
}

// One RK4 step of the 6DOF model in double with the deflections held.
void rk4_step(const SixDofModel& m, double t, double h, const SixDofControl& d, SixDofState& x) {
  const Vec<double, 0> p;
  SixDofState k1, k2, k3, k4;
  m.dynamics<double>(t, x, d, p, k1);
  m.dynamics<double>(t + 0.5 * h, SixDofState(x + 0.5 * h * k1), d, p, k2);
  m.dynamics<double>(t + 0.5 * h, SixDofState(x + 0.5 * h * k2), d, p, k3);
  m.dynamics<double>(t + h, SixDofState(x + h * k3), d, p, k4);
  x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace

void GuidanceOptions::validate() const {
  if (!(std::isfinite(circle_radius_m) && circle_radius_m > 0.0)) {
    fail("circle_radius_m", "> 0", circle_radius_m);
  }
  if (!(std::isfinite(bank_max_rad) && bank_max_rad > 0.0 && bank_max_rad < 80.0 * kDeg)) {
    fail("bank_max_rad", "in (0, 80 deg)", bank_max_rad);
  }
  if (!(std::isfinite(pitch_rad) && std::abs(pitch_rad) < 45.0 * kDeg)) {
    fail("pitch_rad", "within +-45 deg", pitch_rad);
  }
  if (!(std::isfinite(convergence_gain) && convergence_gain > 0.0)) {
    fail("convergence_gain", "> 0", convergence_gain);
  }
  if (!(std::isfinite(heading_gain_per_s) && heading_gain_per_s > 0.0)) {
    fail("heading_gain_per_s", "> 0", heading_gain_per_s);
  }
  if (!(std::isfinite(heading_error_max_rad) && heading_error_max_rad > 0.0 &&
        heading_error_max_rad <= std::numbers::pi)) {
    fail("heading_error_max_rad", "in (0, pi]", heading_error_max_rad);
  }
  if (turn_direction != 1 && turn_direction != -1)
    fail("turn_direction", "+1 or -1", turn_direction);
}

GuidanceOutput circle_guidance(const GuidanceOptions& g, double gravity, const Eigen::Vector2d& c,
                               const SixDofState& x, const Eigen::Vector3d& vel) {
  using sixdof::kH, sixdof::kP, sixdof::kPhi, sixdof::kPsi, sixdof::kQ, sixdof::kR, sixdof::kTheta,
      sixdof::kU, sixdof::kV, sixdof::kW, sixdof::kX, sixdof::kY;
  GuidanceOutput out;
  const double s = g.turn_direction;
  const double r = g.circle_radius_m;
  const Eigen::Vector2d dvec(c(0) - x(kX), c(1) - x(kY));
  const Eigen::Vector2d ddot(-vel(0), -vel(1));  // d/dt (centre - position)
  const double d = std::max(dvec.norm(), 1e-6);
  out.distance_m = d;
  const double bearing = std::atan2(dvec(1), dvec(0));  // eq 65
  const double bearing_rate = (dvec(0) * ddot(1) - dvec(1) * ddot(0)) / (d * d);
  const double d_rate = dvec.dot(ddot) / d;
  const double z = g.convergence_gain * (d - r) / r;
  const double a = 0.5 * std::numbers::pi - std::atan(z);
  const double a_prime = -(g.convergence_gain / r) / (1.0 + z * z);
  const double psi_d = wrap_angle(bearing - s * a);
  const double psi_d_rate = bearing_rate - s * a_prime * d_rate;  // = s V_xy / r_dc on the circle

  const double vxy = std::hypot(vel(0), vel(1));
  const double psi_cmd_rate = psi_d_rate + g.heading_gain_per_s * wrap_angle(psi_d - x(kPsi));
  out.heading_desired_rad = psi_d;
  const double phi_d =
      std::clamp(std::atan(vxy * psi_cmd_rate / gravity), -g.bank_max_rad, g.bank_max_rad);
  const double e = wrap_angle(psi_d - x(kPsi));
  const double psi_ref =
      wrap_angle(x(kPsi) + std::clamp(e, -g.heading_error_max_rad, g.heading_error_max_rad));
  out.reference.angle = Eigen::Vector3d(psi_ref, g.pitch_rad, phi_d);
  out.reference.rate = Eigen::Vector3d(psi_d_rate, 0.0, 0.0);
  out.reference.acceleration.setZero();
  return out;
}

double fitted_climb_rate(const std::vector<StaticSoarSample>& samples, double t0, double t1) {
  double n = 0, st = 0, sh = 0, stt = 0, sth = 0;
  for (const StaticSoarSample& s : samples) {
    if (s.t < t0 || s.t > t1) continue;
    n += 1;
    st += s.t;
    sh += s.x(sixdof::kH);
    stt += s.t * s.t;
    sth += s.t * s.x(sixdof::kH);
  }
  if (n < 2) return 0.0;
  const double den = n * stt - st * st;
  return den > 0.0 ? (n * sth - st * sh) / den : 0.0;
}

StaticSoarResult run_static_soar(const StaticSoarScenario& sc, bool single_thermal) {
  using sixdof::kH, sixdof::kP, sixdof::kPhi, sixdof::kPsi, sixdof::kQ, sixdof::kR, sixdof::kTheta,
      sixdof::kU, sixdof::kV, sixdof::kW, sixdof::kX, sixdof::kY;
  sc.guidance.validate();
  const double dt = sc.time_step_s;
  if (!(dt > 0.0 && sc.duration_s > 0.0)) {
    throw std::invalid_argument("static_soar: time_step_s and duration_s must be > 0");
  }
  const int steps = static_cast<int>(std::llround(sc.duration_s / dt));
  const int control_every = std::max(1, static_cast<int>(std::llround(sc.control_interval_s / dt)));
  const int output_every = std::max(1, static_cast<int>(std::llround(sc.output_interval_s / dt)));

  const std::unique_ptr<Ocp> ocp =
      make_sixdof_ocp(sc.glider, sc.wind, sc.initial_state, sc.duration_s);
  const SixDofModel model{sc.glider, sc.wind};
  TaylorAttitudeController controller(*ocp, sc.glider.deflection_max_rad, sc.controller);
  const double g = sc.glider.gravity_mps2;
  const double enter_radius = 1.5 * sc.guidance.circle_radius_m;

  StaticSoarResult res;
  res.samples.reserve(static_cast<std::size_t>(steps / output_every + 2));
  SixDofState x = sc.initial_state;
  SixDofControl delta = SixDofControl::Zero();
  int phase = 0;
  double t = 0.0;
  double psi_unwrapped = x(kPsi), psi_prev = x(kPsi), psi_at_enter1 = 0.0, t_switch = -1.0;
  double h_switch = 0.0;
  GuidanceOutput guide;
  for (int k = 0; k <= steps; ++k) {
    t = k * dt;
    if (stop_requested()) {
      throw StopRequested("static soaring stopped at t = " + wind_detail::format_value(t) +
                          " s of " + wind_detail::format_value(steps * dt) + " s");
    }
    if (!x.allFinite()) {
      throw std::runtime_error(
          "static_soar: the state became non-finite at t = " + wind_detail::format_value(t) + " s");
    }
    // Phase logic: leave thermal 1 at the target altitude.
    if (phase == 0 && !single_thermal && x(kH) >= sc.target_altitude_m) {
      phase = 1;
      t_switch = t;
      h_switch = x(kH);
      res.time_to_target_s = t;
      res.circles_to_target =
          res.time_enter_thermal1_s >= 0.0
              ? std::abs(psi_unwrapped - psi_at_enter1) / (2.0 * std::numbers::pi)
              : 0.0;
    }
    const CosineThermal& target = sc.thermals[phase];
    const Eigen::Vector2d centre(target.x_center_m, target.y_center_m);
    const Eigen::Matrix3d tbi =
        sixdof_detail::body_to_inertial<double>(x(kPsi), x(kTheta), x(kPhi));
    Eigen::Vector3d vel = tbi * x.segment<3>(kU);  // (xdot, ydot, zdot_down)

    if (k % control_every == 0) {
      guide = circle_guidance(sc.guidance, g, centre, x, vel);
      const AttitudeCommand cmd = controller.update(t, x, guide.reference, delta);
      delta = cmd.deflection;
      ++res.control_updates;
      if (cmd.pseudo_inverse) ++res.pseudo_inverse_updates;
    }
    const double dist = std::hypot(centre(0) - x(kX), centre(1) - x(kY));
    if (phase == 0 && res.time_enter_thermal1_s < 0.0 && dist <= enter_radius) {
      res.time_enter_thermal1_s = t;
      psi_at_enter1 = psi_unwrapped;
    }
    if (phase == 1 && res.time_enter_thermal2_s < 0.0 && dist <= enter_radius) {
      res.time_enter_thermal2_s = t;
    }
    if (k % output_every == 0) {
      const SixDofAirData<double> ad = sixdof_air_data<double>(sc.wind, t, x);
      StaticSoarSample s;
      s.t = t;
      s.x = x;
      s.delta = delta;
      s.wind = ad.wind_inertial;
      s.airspeed_mps = ad.airspeed;
      s.alpha_rad = ad.alpha;
      s.beta_rad = ad.beta;
      s.psi_desired_rad = guide.heading_desired_rad;
      s.phi_desired_rad = guide.reference.angle(2);
      s.phase = phase;
      res.samples.push_back(s);
    }
    if (k == steps) break;
    rk4_step(model, t, dt, delta, x);
    psi_unwrapped += wrap_angle(x(kPsi) - psi_prev);
    psi_prev = x(kPsi);
  }

  // Summary.
  res.duration_s = steps * dt;
  res.final_altitude_m = res.samples.back().x(kH);
  res.min_altitude_m = std::numeric_limits<double>::infinity();
  res.min_airspeed_mps = std::numeric_limits<double>::infinity();
  res.max_airspeed_mps = 0.0;
  double h_min_after_switch = std::numeric_limits<double>::infinity();
  for (const StaticSoarSample& s : res.samples) {
    res.min_altitude_m = std::min(res.min_altitude_m, s.x(kH));
    res.max_abs_bank_rad = std::max(res.max_abs_bank_rad, std::abs(s.x(kPhi)));
    res.min_airspeed_mps = std::min(res.min_airspeed_mps, s.airspeed_mps);
    res.max_airspeed_mps = std::max(res.max_airspeed_mps, s.airspeed_mps);
    if (t_switch >= 0.0 && s.t >= t_switch)
      h_min_after_switch = std::min(h_min_after_switch, s.x(kH));
  }
  if (res.time_enter_thermal1_s >= 0.0) {
    const double t_end1 = t_switch >= 0.0 ? t_switch : res.duration_s;
    const double t0 = std::min(res.time_enter_thermal1_s + sc.settle_s,
                               0.5 * (res.time_enter_thermal1_s + t_end1));
    res.climb_rate_thermal1_mps = fitted_climb_rate(res.samples, t0, t_end1);
    if (t_switch < 0.0) {
      res.circles_to_target = std::abs(psi_unwrapped - psi_at_enter1) / (2.0 * std::numbers::pi);
    }
  }
  if (t_switch >= 0.0) res.altitude_lost_in_transit_m = h_switch - h_min_after_switch;
  if (res.time_enter_thermal2_s >= 0.0) {
    const double t0 = std::min(res.time_enter_thermal2_s + sc.settle_s,
                               0.5 * (res.time_enter_thermal2_s + res.duration_s));
    res.climb_rate_thermal2_mps = fitted_climb_rate(res.samples, t0, res.duration_s);
  }
  return res;
}

}  // namespace updraft::control
