#pragma once
// Online estimation of a cosine thermal (MODELS.md section 3) from what a glider can measure, for
// the receding-horizon controller's wind model.
//
// The sensor (total_energy_vertical_wind): the total-energy estimate of the vertical wind,
//   w = hdot + V Vdot / g + D V / (m g)      (m/s; D from the glider's own polar at (V, CL))
// with hdot and Vdot the glider's true rates (plant) and Gaussian noise of a configurable standard
// deviation. By the energy identity of MODELS.md section 2 this is Wz - V (Wdot . e) / g: the
// estimate also carries the air mass's acceleration along the path, Wdot = (dW/dr) rdot, tenths
// of m/s in M3 (the horizontal wind gradient as the glider climbs, and the thermal's own slope
// along the ground track).
//
// The exact measurement model (thermal_measurement): the wind other than the thermal (in M1-M3
// the gradient) is stated as known, so its part Wz_known - V (J_known rdot) . e / g is removed
// from w with the glider's measured ground velocity rdot = (xdot, ydot, hdot) and attitude e;
// what remains is the thermal's Wz - (V sin(gamma) / g) (grad Wz . (xdot, ydot)) (the thermal's
// W has only a vertical component, a function of (x, y)) plus the sensor noise. Each particle
// predicts that exactly (ThermalMeasurement), so the likelihood's sigma can be near the noise.
//
// The filter (ThermalEstimator): a particle filter on theta = (x_c, y_c, v_x, v_y, W_T, r_T), the
// centre (m), the centre's velocity (m/s), strength (m/s) and radius (m) of one cosine thermal
// whose ellipticity, decay and surrounding sink are known (the prior's). Each update:
//   1. every particle moves its centre by v dt (a constant-velocity model) and takes a
//      random-walk step: velocity velocity_walk_mps_per_sqrt_s, centre centre_walk_m_per_sqrt_s,
//      strength_walk / radius_walk relative, each times sqrt(dt): the thermal may move or change,
//      and the cloud keeps its spread;
//   2. its log-weight adds -0.5 ((w - h(theta; measurement)) / sigma(t))^2, the likelihood's sigma
//      annealed from initial_likelihood_sigma_mps toward likelihood_sigma_mps,
//      sigma(t) = s + (s0 - s) exp(-t / likelihood_anneal_s), t the time since the first update:
//      a wide likelihood while the cloud is far from the truth keeps it from collapsing onto the
//      few particles near a wrong prior's best guess, a narrow one later gives the accuracy;
//   3. when the effective sample size 1 / sum(w_i^2) falls below resample_fraction * particles,
//      systematic resampling; each copy p of (x_c, y_c, v_x, v_y, log W_T, log r_T) is then
//      replaced by a p + (1 - a) mean + h L z (Liu and West's kernel shrinkage: L L' the cloud's
//      weighted covariance, z ~ N(0, I), h = (4 / (n (d + 2)))^(1 / (d + 4)) with d = 6,
//      a = sqrt(1 - h^2)), which keeps the cloud's mean and covariance and keeps it from
//      collapsing onto a few copies.
// The estimate is the weighted mean. The prior: centre ~ N(prior centre, prior_centre_sigma_m^2)
// and velocity ~ N(0, prior_velocity_sigma_mps^2) per axis, strength and radius the prior's times
// exp(N(0, sigma^2)) (prior_strength_sigma, prior_radius_sigma). prior_velocity_sigma_mps = 0
// and velocity_walk_mps_per_sqrt_s = 0 give a still thermal (velocity held at 0). Radii are kept
// >= kMinRadiusM, strengths >= 0.
//
// Tuning (the defaults; measured in docs/receding_horizon.md, Thermal estimation): 4000
// particles; likelihood sigma annealed from 0.2 m/s to 0.11 m/s with a 10 s time constant,
// against the closed loop's 0.1 m/s sensor noise (the model is exact; without the annealing a
// prior with half the radius loses the thermal in M3); centre velocity prior 0.7 m/s per axis
// (a drift of 1 m/s is inside 1.5 sigma) and walk 0.02 m/s per sqrt(s); centre walk
// 0.05 m/sqrt(s); strength and radius walks 0.005 /sqrt(s).
//
// Deterministic: the particles' random numbers come from one std::mt19937_64 seeded with `seed`.
// No allocation after construction. Not thread-safe (one estimator per loop).

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

#include "updraft/problems/glider.hpp"
#include "updraft/problems/receding_horizon.hpp"
#include "updraft/problems/wind.hpp"

namespace updraft::control {

struct ThermalEstimatorOptions {
  int particles = 4000;
  double likelihood_sigma_mps = 0.11;  // > 0: sensor noise plus the model's error
  // The likelihood's sigma anneals from this (>= likelihood_sigma_mps) toward
  // likelihood_sigma_mps with time constant likelihood_anneal_s (>= 0; 0: no annealing).
  double initial_likelihood_sigma_mps = 0.2;
  double likelihood_anneal_s = 10.0;
  double prior_centre_sigma_m = 20.0;          // > 0, per axis
  double prior_velocity_sigma_mps = 0.7;       // >= 0, per axis, of the centre's velocity
  double velocity_walk_mps_per_sqrt_s = 0.02;  // >= 0, of the centre's velocity
  double prior_strength_sigma = 0.4;           // > 0, of log(W_T)
  double prior_radius_sigma = 0.4;             // > 0, of log(r_T)
  double centre_walk_m_per_sqrt_s = 0.05;      // >= 0
  double strength_walk_per_sqrt_s = 0.005;     // >= 0, of log(W_T)
  double radius_walk_per_sqrt_s = 0.005;       // >= 0, of log(r_T)
  double resample_fraction = 0.02;             // in (0, 1]
  std::uint64_t seed = 1;
  // Throws std::invalid_argument "ThermalEstimatorOptions.<field> must be ..., got <value>".
  void validate() const;
};

struct ThermalEstimate {
  double x_center_m = 0.0, y_center_m = 0.0;
  double strength_mps = 0.0, radius_m = 0.0;
  double vx_center_mps = 0.0, vy_center_mps = 0.0;  // the centre's velocity (0 for the truth
                                                    // of a still thermal)
};

// One measurement for the exact model: the particle of thermal theta predicts
//   h = Wz_theta(x, y) - path_factor_s (dWz_theta/dx ground_vx + dWz_theta/dy ground_vy).
// Built from the glider's state by thermal_measurement(); ground velocity and path factor 0 give
// the plain model h = Wz_theta(x, y).
struct ThermalMeasurement {
  double x_m = 0.0, y_m = 0.0;  // the glider's horizontal position (m)
  double w_mps = 0.0;           // the vertical wind measured, the known wind's part removed (m/s)
  double ground_vx_mps = 0.0, ground_vy_mps = 0.0;  // the glider's ground velocity (m/s)
  double path_factor_s = 0.0;                       // V sin(gamma) / g (s)
};

class ThermalEstimator {
 public:
  static constexpr double kMinRadiusM = 5.0;
  // prior: the thermal believed in (its centre, strength and radius start the particles; its
  // ellipticity, decay and surrounding sink are kept). Throws std::invalid_argument on bad
  // options or a prior with radius below kMinRadiusM or negative strength.
  ThermalEstimator(const CosineThermal& prior, const ThermalEstimatorOptions& options);

  // One measurement, dt_s (>= 0) after the previous one.
  void update(const ThermalMeasurement& m, double dt_s);
  // The plain model: w_mps (m/s, up) at the glider's horizontal position (x_m, y_m).
  void update(double x_m, double y_m, double w_mps, double dt_s) {
    update(ThermalMeasurement{x_m, y_m, w_mps, 0.0, 0.0, 0.0}, dt_s);
  }

  ThermalEstimate estimate() const { return estimate_; }
  // The prior with the estimated centre, strength and radius.
  CosineThermal thermal() const { return thermal_at(0.0); }
  // The same with the centre predicted lead_s (s, finite) ahead at the estimated velocity.
  CosineThermal thermal_at(double lead_s) const;
  // Effective sample size after the last update (particles before any update).
  double effective_sample_size() const { return ess_; }
  int resamplings() const { return resamplings_; }

 private:
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  double predicted(int i, const ThermalMeasurement& m) const;
  void resample();
  Vector6 point(int i) const;
  Matrix6 covariance(const Vector6& mean) const;
  bool moving() const {
    return options_.prior_velocity_sigma_mps > 0.0 || options_.velocity_walk_mps_per_sqrt_s > 0.0;
  }

  CosineThermal prior_;
  ThermalEstimatorOptions options_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::vector<double> xc_, yc_, vx_, vy_, strength_, radius_, log_weight_, weight_;
  std::vector<double> tmp_xc_, tmp_yc_, tmp_vx_, tmp_vy_, tmp_strength_, tmp_radius_;
  ThermalEstimate estimate_;
  double ess_ = 0.0;
  double elapsed_s_ = 0.0;  // time since the first update
  int resamplings_ = 0;
};

// The total-energy vertical-wind estimate hdot + V Vdot / g + D V / (m g) (m/s) from the true
// rates xdot of state x under control u (the plant's), D from `glider` (the glider's own polar).
double total_energy_vertical_wind(const GliderParameters& glider, const GliderState6& x,
                                  const GliderControl2& u, const GliderState6& xdot);

// The exact model's measurement from a total-energy estimate w_mps (m/s) taken at state x with
// rates xdot (the glider's measured position, airspeed, attitude and rates): the known wind's part
// Wz_known - V (J_known rdot) . e / g removed from w_mps, rdot = xdot's (x, y, h) rows, and the
// thermal's ground velocity and path factor V sin(gamma) / g (g from `glider`). known_wind: the
// wind without the estimated thermal (without_first_cosine_thermal), stated as known.
ThermalMeasurement thermal_measurement(const GliderParameters& glider, const WindField& known_wind,
                                       const GliderState6& x, const GliderState6& xdot,
                                       double w_mps);

// `wind` without its first cosine thermal (the part of the wind stated as known).
WindField without_first_cosine_thermal(const WindField& wind);

}  // namespace updraft::control
