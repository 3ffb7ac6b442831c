// The thermal estimator's exact measurement model and moving centre: the total-energy
// measurement in a wind gradient is predicted exactly once the known gradient's part is removed,
// the filter converges on it where the plain model (w = Wz) is biased, a drifting centre is
// tracked with its velocity, and in M3's closed loop the estimate recovers the gain of the
// controller told the plant's thermal.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "updraft/control/mpc.hpp"
#include "updraft/control/thermal_estimator.hpp"

namespace updraft::control {
namespace {

// M3's wind: the Table 3-6 thermal and the Table 3-8 gradient (0 -> 12 m/s over -1..100 m).
WindField m3_wind(const CosineThermal& thermal) {
  WindGradient gradient;
  gradient.h_min_m = -1.0;
  gradient.h_max_m = 100.0;
  gradient.w_min_mps = 0.0;
  gradient.w_max_mps = 12.0;
  gradient.shape = 1.0;
  WindField w;
  w.add(thermal);
  w.add(gradient);
  return w;
}

// A glider state on a climbing, banked circle of 20 m about `about` at time t (the dynamics are
// those of the plant at that state; the path itself is prescribed).
struct Point {
  GliderState6 x;
  GliderControl2 u;
};
Point on_circle(double t, const Eigen::Vector2d& about) {
  const double a = t * 12.0 / 20.0;
  Point p;
  p.x << about(0) + 20.0 * std::cos(a), about(1) + 20.0 * std::sin(a), 30.0 + 8.0 * std::sin(a),
      12.0 + 2.0 * std::cos(a), 0.15 * std::cos(a), a + 0.5 * std::numbers::pi;
  p.u << 0.6, 0.9;
  return p;
}

// The total-energy measurement (noise-free) at p in `wind`, and the exact model's measurement.
ThermalMeasurement measure(const GliderParameters& g, const WindField& wind, const Point& p,
                           double noise) {
  GliderState6 xdot;
  glider_dynamics<double>(g, wind, 0.0, p.x, p.u, xdot);
  const double w = total_energy_vertical_wind(g, p.x, p.u, xdot) + noise;
  return thermal_measurement(g, without_first_cosine_thermal(wind), p.x, xdot, w);
}

// The exact model predicts the noise-free measurement of the true thermal to rounding, where
// the plain model w = Wz misses by the gradient's and the thermal's along-path terms.
TEST(ThermalEstimatorModels, ExactMeasurementModelPredictsTheTotalEnergyEstimate) {
  const GliderParameters g;
  const CosineThermal truth{};
  const WindField wind = m3_wind(truth);
  ThermalEstimatorOptions o;
  o.prior_centre_sigma_m = 1e-9;
  o.prior_strength_sigma = 1e-9;
  o.prior_radius_sigma = 1e-9;
  o.prior_velocity_sigma_mps = 0.0;
  o.velocity_walk_mps_per_sqrt_s = 0.0;
  double exact_miss = 0.0, plain_miss = 0.0;
  for (int k = 0; k < 200; ++k) {
    const Point p = on_circle(0.05 * k, Eigen::Vector2d(8.0, 4.0));
    const ThermalMeasurement m = measure(g, wind, p, 0.0);
    const double wz = wind.evaluate<double>(p.x.head<3>(), 0.0).velocity(2);
    // A filter whose every particle is the truth predicts h(theta_true; m).
    const double slope_term =
        m.path_factor_s *
        (wind.evaluate<double>(p.x.head<3>(), 0.0).jacobian(2, 0) * m.ground_vx_mps +
         wind.evaluate<double>(p.x.head<3>(), 0.0).jacobian(2, 1) * m.ground_vy_mps);
    exact_miss = std::max(exact_miss, std::abs(m.w_mps - (wz - slope_term)));
    GliderState6 xdot;
    glider_dynamics<double>(g, wind, 0.0, p.x, p.u, xdot);
    plain_miss = std::max(plain_miss, std::abs(total_energy_vertical_wind(g, p.x, p.u, xdot) - wz));
  }
  EXPECT_LT(exact_miss, 1e-9);
  EXPECT_GT(plain_miss, 0.2);  // tenths of m/s: larger than the sensor noise
  std::printf("[estimator] exact model misses by %.2g m/s, the plain model by %.3g m/s\n",
              exact_miss, plain_miss);
}

struct Track {
  double max_error_after_30s = 0.0;
  ThermalEstimate final_estimate;
};

// A glider circling 9 m off the thermal's centre (following it if it drifts), 20 Hz, N(0, 0.1)
// noise, from a prior 15 m off; the filter fed the exact (gradient) or the plain measurement.
Track fly(const CosineThermal& truth0, const Eigen::Vector2d& drift, bool exact,
          const ThermalEstimatorOptions& o) {
  const GliderParameters g;
  CosineThermal prior = truth0;
  prior.x_center_m += 15.0;
  ThermalEstimator est(prior, o);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.1);
  Track tr;
  const double dt = 0.05;
  for (int k = 0; k <= 800; ++k) {
    const double t = k * dt;
    CosineThermal truth = truth0;
    truth.x_center_m += drift(0) * t;
    truth.y_center_m += drift(1) * t;
    const WindField wind = m3_wind(truth);
    const Point p = on_circle(t, Eigen::Vector2d(truth.x_center_m + 8.0, truth.y_center_m + 4.0));
    const ThermalMeasurement m = measure(g, wind, p, noise(rng));
    if (exact) {
      est.update(m, k == 0 ? 0.0 : dt);
    } else {
      GliderState6 xdot;
      glider_dynamics<double>(g, wind, 0.0, p.x, p.u, xdot);
      est.update(p.x(kX), p.x(kY), total_energy_vertical_wind(g, p.x, p.u, xdot) + noise(rng),
                 k == 0 ? 0.0 : dt);
    }
    const ThermalEstimate e = est.estimate();
    if (t >= 30.0) {
      tr.max_error_after_30s =
          std::max(tr.max_error_after_30s,
                   std::hypot(e.x_center_m - truth.x_center_m, e.y_center_m - truth.y_center_m));
    }
  }
  tr.final_estimate = est.estimate();
  return tr;
}

// In the gradient, from a prior 15 m off: the exact model converges, the plain one is biased.
TEST(ThermalEstimatorModels, ConvergesInTheGradientWithTheExactModel) {
  ThermalEstimatorOptions still;
  still.prior_velocity_sigma_mps = 0.0;
  still.velocity_walk_mps_per_sqrt_s = 0.0;
  const Track exact = fly(CosineThermal{}, Eigen::Vector2d::Zero(), true, still);
  const Track plain = fly(CosineThermal{}, Eigen::Vector2d::Zero(), false, still);
  std::printf(
      "[estimator] gradient, 15 m off: exact model at most %.3g m over 30-40 s, plain "
      "%.3g m\n",
      exact.max_error_after_30s, plain.max_error_after_30s);
  EXPECT_LT(exact.max_error_after_30s, 2.5);
  EXPECT_NEAR(exact.final_estimate.strength_mps, 2.0, 0.3);
  EXPECT_NEAR(exact.final_estimate.radius_m, 30.0, 4.0);
  EXPECT_GT(plain.max_error_after_30s, exact.max_error_after_30s);
}

// A centre drifting at 1 m/s (+y) in the gradient: the default filter (constant velocity) tracks
// it and estimates its velocity; told the thermal is still, it falls behind.
TEST(ThermalEstimatorModels, TracksADriftingCentre) {
  const Eigen::Vector2d drift(0.0, 1.0);
  const Track moving = fly(CosineThermal{}, drift, true, ThermalEstimatorOptions{});
  ThermalEstimatorOptions still;
  still.prior_velocity_sigma_mps = 0.0;
  still.velocity_walk_mps_per_sqrt_s = 0.0;
  const Track fixed = fly(CosineThermal{}, drift, true, still);
  std::printf(
      "[estimator] drifting at 1 m/s: at most %.3g m over 30-40 s, velocity (%.3g, %.3g) "
      "m/s; told still %.3g m\n",
      moving.max_error_after_30s, moving.final_estimate.vx_center_mps,
      moving.final_estimate.vy_center_mps, fixed.max_error_after_30s);
  EXPECT_LT(moving.max_error_after_30s, 3.0);
  EXPECT_NEAR(moving.final_estimate.vx_center_mps, 0.0, 0.2);
  EXPECT_NEAR(moving.final_estimate.vy_center_mps, 1.0, 0.2);
  EXPECT_GT(fixed.max_error_after_30s, moving.max_error_after_30s);
}

TEST(ThermalEstimatorModels, BadVelocityAndAnnealingOptionsAreRefused) {
  ThermalEstimatorOptions o;
  o.prior_velocity_sigma_mps = -1.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.velocity_walk_mps_per_sqrt_s = std::nan("");
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.initial_likelihood_sigma_mps = 0.5 * o.likelihood_sigma_mps;
  try {
    o.validate();
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("initial_likelihood_sigma_mps"), std::string::npos);
  }
  o = {};
  o.likelihood_anneal_s = -1.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  MpcOptions m;
  m.estimate_lead_s = -1.0;
  EXPECT_THROW(m.validate(), std::invalid_argument);
  EXPECT_THROW(apply_estimator_setting(m, "lead_s=nan"), std::invalid_argument);
  m = {};
  EXPECT_THROW(apply_estimator_setting(m, "no_such_key=1"), std::invalid_argument);
  EXPECT_THROW(apply_estimator_setting(m, "measurement=fuzzy"), std::invalid_argument);
  apply_estimator_setting(m, "measurement=plain");
  apply_estimator_setting(m, "prior_velocity_sigma_mps=0.25");
  EXPECT_FALSE(m.exact_measurement_model);
  EXPECT_EQ(m.estimator.prior_velocity_sigma_mps, 0.25);
}

// M3 for 60 s: with the plant's centre 30 m off, estimation gains at least 90 % of what the
// controller told the plant's thermal gains; with the thermal drifting at 1 m/s, at least 80 % of
// the nominal gain (measured: 84.6 of 86.1 m, and 89.6 of 90.3 m).
TEST(ClosedLoopWithEstimation, RecoversTheGainOfTheControllerToldTheTruth) {
  const Scenario s = load_scenario("M3");
  Scenario told = s;  // as `--set thermal.x_center_m=30`: the controller's model and the plant
  PlantModel told_model{told.glider, told.wind};
  apply_plant_setting(told_model, "thermal.x_center_m=30");
  told.wind = told_model.wind;
  PlantModel off = nominal_plant(s);
  apply_plant_setting(off, "thermal.x_center_m=30");
  MpcOptions est;
  est.estimate_thermal = true;
  const double truth_gain = run_closed_loop(told, nominal_plant(told), 60.0, {}).altitude_gain_m();
  const double est_gain = run_closed_loop(s, off, 60.0, est).altitude_gain_m();
  const double nominal = run_closed_loop(s, nominal_plant(s), 60.0, {}).altitude_gain_m();
  PlantModel drifting = nominal_plant(s);
  apply_plant_setting(drifting, "thermal.drift_y_mps=1");
  const double drift_gain = run_closed_loop(s, drifting, 60.0, est).altitude_gain_m();
  std::printf(
      "[estimation] M3 30 m off: %.2f m (told the truth %.2f m); drifting 1 m/s: %.2f m "
      "(nominal %.2f m)\n",
      est_gain, truth_gain, drift_gain, nominal);
  EXPECT_GE(est_gain, 0.9 * truth_gain);
  EXPECT_GE(drift_gain, 0.8 * nominal);
}

}  // namespace
}  // namespace updraft::control
