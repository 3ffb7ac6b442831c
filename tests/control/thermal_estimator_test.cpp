// The thermal estimator on synthetic measurements: a glider circling at 10 m/s measures the true
// cosine thermal's vertical wind with N(0, 0.1 m/s) noise at 20 Hz; the filter starts from a wrong
// prior (centre 15 m or 30 m off, strength x 0.5 or x 1.25, radius x 0.5).

#include "updraft/control/thermal_estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "updraft/control/mpc.hpp"

namespace updraft::control {
namespace {

struct Flight {
  double max_error_after_30s = 0.0;  // centre error (m) over [30, 40] s
  double error_at_start = 0.0;
  double first_below_2m_s = INFINITY;  // the first instant the centre error is below 2 m
  ThermalEstimate final_estimate;
};

// Circles of radius 20 m at 10 m/s about (8, 4) m, i.e. not about the true centre (the origin).
Flight fly(const CosineThermal& truth, const CosineThermal& prior, double noise_mps,
           std::uint64_t seed, ThermalEstimatorOptions o = {}) {
  o.seed = seed;
  ThermalEstimator est(prior, o);
  std::mt19937_64 rng(seed + 100);
  std::normal_distribution<double> noise(0.0, noise_mps);
  WindField wind;
  wind.add(truth);
  Flight f;
  f.error_at_start =
      std::hypot(prior.x_center_m - truth.x_center_m, prior.y_center_m - truth.y_center_m);
  const double dt = 0.05;
  for (int k = 1; k <= 800; ++k) {
    const double t = k * dt, a = t * 10.0 / 20.0;
    const double x = 8.0 + 20.0 * std::cos(a), y = 4.0 + 20.0 * std::sin(a);
    const double w =
        wind.evaluate<double>(Eigen::Vector3d(x, y, 0.0), 0.0).velocity(2) + noise(rng);
    est.update(x, y, w, dt);
    const ThermalEstimate e = est.estimate();
    const double error =
        std::hypot(e.x_center_m - truth.x_center_m, e.y_center_m - truth.y_center_m);
    if (error < 2.0 && !std::isfinite(f.first_below_2m_s)) f.first_below_2m_s = t;
    if (t >= 30.0) f.max_error_after_30s = std::max(f.max_error_after_30s, error);
  }
  f.final_estimate = est.estimate();
  return f;
}

// The filter told the thermal is still (no centre velocity) with the exact model's likelihood at
// the sensor noise.
ThermalEstimatorOptions still_thermal() {
  ThermalEstimatorOptions o;
  o.prior_velocity_sigma_mps = 0.0;
  o.velocity_walk_mps_per_sqrt_s = 0.0;
  o.initial_likelihood_sigma_mps = o.likelihood_sigma_mps;
  return o;
}

TEST(ThermalEstimator, ConvergesFromAWrongPriorWithin30s) {
  const CosineThermal truth{};  // Table 3-6: origin, r_T = 30 m, W_T = 2 m/s
  struct Case {
    const char* name;
    double dx, strength, radius;
  };
  for (const Case c :
       {Case{"centre 15 m off", 15.0, 1.0, 1.0}, Case{"centre 30 m off", 30.0, 1.0, 1.0},
        Case{"strength x0.5", 0.0, 0.5, 1.0}, Case{"strength x1.25", 0.0, 1.25, 1.0},
        Case{"radius x0.5", 0.0, 1.0, 0.5}}) {
    CosineThermal prior = truth;
    prior.x_center_m += c.dx;
    prior.strength_mps *= c.strength;
    prior.radius_m *= c.radius;
    const Flight f = fly(truth, prior, 0.1, 1, still_thermal());
    // Below 2 m within 30 s; afterwards it stays within 2.5 m (measured at most 1.03-2.14 m over
    // 30-40 s: strength x1.25 ends 2.14 m off).
    EXPECT_LE(f.first_below_2m_s, 30.0) << c.name;
    EXPECT_LT(f.max_error_after_30s, 2.5) << c.name;
    // The default filter (a moving centre, annealed likelihood) also falls below 2 m within 30 s.
    const Flight d = fly(truth, prior, 0.1, 1);
    EXPECT_LE(d.first_below_2m_s, 30.0) << c.name << " (defaults)";
    EXPECT_NEAR(f.final_estimate.strength_mps, truth.strength_mps, 0.3) << c.name;
    EXPECT_NEAR(f.final_estimate.radius_m, truth.radius_m, 4.0) << c.name;
    std::printf(
        "[estimator] %s: centre error %.3g m at t = 0, below 2 m from %.3g s, at most %.3g m over "
        "30-40 s; W_T %.3g m/s, r_T %.3g m; defaults: below 2 m from %.3g s, at most %.3g m over "
        "30-40 s\n",
        c.name, f.error_at_start, f.first_below_2m_s, f.max_error_after_30s,
        f.final_estimate.strength_mps, f.final_estimate.radius_m, d.first_below_2m_s,
        d.max_error_after_30s);
  }
}

TEST(ThermalEstimator, IsDeterministicForASeed) {
  CosineThermal prior{};
  prior.x_center_m = 15.0;
  const Flight a = fly(CosineThermal{}, prior, 0.1, 3), b = fly(CosineThermal{}, prior, 0.1, 3);
  EXPECT_EQ(a.final_estimate.x_center_m, b.final_estimate.x_center_m);
  EXPECT_EQ(a.final_estimate.strength_mps, b.final_estimate.strength_mps);
}

TEST(ThermalEstimator, BadOptionsAndPriorsAreRefused) {
  ThermalEstimatorOptions o;
  o.particles = 5;
  EXPECT_THROW(ThermalEstimator(CosineThermal{}, o), std::invalid_argument);
  o = {};
  o.likelihood_sigma_mps = 0.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.resample_fraction = 1.5;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  CosineThermal tiny{};
  tiny.radius_m = 1.0;
  EXPECT_THROW(ThermalEstimator(tiny, ThermalEstimatorOptions{}), std::invalid_argument);
}

// The total-energy estimate equals Wz where the air mass does not accelerate along the path
// (a uniform updraft).
TEST(ThermalEstimator, TotalEnergyEstimateIsTheVerticalWindInSteadyAir) {
  GliderParameters g;
  WindField wind;
  CosineThermal wide{};
  wide.radius_m = 1e6;
  wide.decay = 0.0;
  wide.surrounding_sink_mps = 0.0;
  wind.add(wide);
  GliderState6 x;
  x << 10.0, -5.0, 30.0, 11.0, 0.05, 0.3;
  GliderControl2 u(0.4, 0.7);
  GliderState6 xdot;
  glider_dynamics<double>(g, wind, 0.0, x, u, xdot);
  EXPECT_NEAR(total_energy_vertical_wind(g, x, u, xdot), 2.0, 1e-9);
}

}  // namespace
}  // namespace updraft::control

namespace updraft::control {
namespace {

// M3 with the plant's thermal 15 m off the controller's model and estimation on: deterministic,
// one estimate per update against the plant's thermal, and the written plant trajectory
// re-integrated exactly.
TEST(ClosedLoopWithEstimation, IsDeterministicAndReintegrates) {
  const Scenario s = load_scenario("M3");
  PlantModel plant = nominal_plant(s);
  apply_plant_setting(plant, "thermal.x_center_m=15");
  MpcOptions o;
  o.estimate_thermal = true;
  const ClosedLoopResult a = run_closed_loop(s, plant, 10.0, o);
  const ClosedLoopResult b = run_closed_loop(s, plant, 10.0, o);
  ASSERT_EQ(a.estimates.size(), 200u);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t k = 0; k < a.samples.size(); ++k) EXPECT_EQ(a.samples[k].x, b.samples[k].x);
  EXPECT_EQ(a.estimates.back().estimate.x_center_m, b.estimates.back().estimate.x_center_m);
  for (const EstimateSample& e : a.estimates) {
    EXPECT_EQ(e.truth.x_center_m, 15.0);
    EXPECT_TRUE(std::isfinite(e.centre_error_m));
  }
  std::printf("[estimation] M3, centre 15 m off: error %.3g m at t = 0, %.3g m at t = %.3g s\n",
              a.estimates.front().centre_error_m, a.estimates.back().centre_error_m,
              a.estimates.back().t);
  const GliderStepModel step(plant.glider, plant.wind, a.dt, a.plant_substeps);
  double err = 0.0;
  for (std::size_t k = 0; k + 1 < a.samples.size(); ++k) {
    GliderState6 xn;
    step.step(a.samples[k].x, a.samples[k].u, xn);
    err = std::max(err, (xn - a.samples[k + 1].x).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(err, 1e-12);
  // Without estimation the flight differs (the controller keeps the wrong thermal).
  const ClosedLoopResult c = run_closed_loop(s, plant, 10.0, MpcOptions{});
  EXPECT_TRUE(c.estimates.empty());
  EXPECT_GT((c.samples.back().x - a.samples.back().x).norm(), 1e-3);
}

// The plant's thermal drifts at 1 m/s along +y: its truth in the estimates moves with time.
TEST(ClosedLoopWithEstimation, DriftingThermalMovesWithTime) {
  const Scenario s = load_scenario("M1");
  PlantModel plant = nominal_plant(s);
  apply_plant_setting(plant, "thermal.drift_y_mps=1");
  EXPECT_EQ(plant.thermal_drift_mps, Eigen::Vector2d(0.0, 1.0));
  MpcOptions o;
  o.estimate_thermal = true;
  const ClosedLoopResult a = run_closed_loop(s, plant, 2.0, o);
  ASSERT_EQ(a.estimates.size(), 40u);
  EXPECT_NEAR(a.estimates[0].truth.y_center_m, 0.025, 1e-12);
  EXPECT_NEAR(a.estimates.back().truth.y_center_m, 1.975, 1e-12);
  EXPECT_THROW(apply_plant_setting(plant, "thermal.drift_y_mps=nan"), std::invalid_argument);
}

// A leaning thermal (eq 165): the plant's centre is offset by lean * h at the glider's altitude,
// in the estimates' truth too; out-of-range and non-finite leans are refused.
TEST(ClosedLoopWithEstimation, LeaningThermalMovesWithAltitude) {
  const Scenario s = load_scenario("M1");
  PlantModel plant = nominal_plant(s);
  apply_plant_setting(plant, "thermal.lean_x=0.5");
  apply_plant_setting(plant, "thermal.lean_y=-0.25");
  EXPECT_EQ(plant.thermal_lean, Eigen::Vector2d(0.5, -0.25));
  MpcOptions o;
  o.estimate_thermal = true;
  const ClosedLoopResult a = run_closed_loop(s, plant, 3.0, o);
  ASSERT_EQ(a.estimates.size(), 60u);
  double h_range = 0.0;
  for (std::size_t k = 0; k < a.estimates.size(); ++k) {
    const double h = a.samples[k].x(kH);
    h_range = std::max(h_range, std::abs(h));
    EXPECT_DOUBLE_EQ(a.estimates[k].truth.x_center_m, 0.5 * h);
    EXPECT_DOUBLE_EQ(a.estimates[k].truth.y_center_m, -0.25 * h);
  }
  EXPECT_GT(h_range, 0.1);  // the glider changed altitude: the centre moved
  // The plant flies the leaning thermal: not the upright one's flight.
  const ClosedLoopResult upright = run_closed_loop(s, nominal_plant(s), 3.0, o);
  EXPECT_GT((a.samples.back().x - upright.samples.back().x).norm(), 1e-6);
  EXPECT_THROW(apply_plant_setting(plant, "thermal.lean_x=5.5"), std::invalid_argument);
  EXPECT_THROW(apply_plant_setting(plant, "thermal.lean_y=nan"), std::invalid_argument);
  EXPECT_EQ(plant.thermal_lean, Eigen::Vector2d(0.5, -0.25));
}

TEST(ClosedLoopWithEstimation, BadSettingsAreRefused) {
  MpcOptions o;
  o.sensor_noise_mps = -0.1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.estimator.particles = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace updraft::control
