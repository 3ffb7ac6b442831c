#pragma once
// Online estimation of a cosine thermal (MODELS.md section 3) from what a glider can measure, for
// the receding-horizon controller's wind model.
//
// The sensor (total_energy_vertical_wind): the total-energy estimate of the vertical wind,
//   w = hdot + V Vdot / g + D V / (m g)      (m/s; D from the glider's own polar at (V, CL))
// with hdot and Vdot the glider's true rates (plant) and Gaussian noise of a configurable standard
// deviation. By the energy identity of MODELS.md section 2 this is Wz + V (Wdot . e) / g: the
// estimate also carries the air mass's acceleration along the path (the thermal's gradient and,
// in M3, the horizontal wind gradient as the glider climbs), tenths of m/s in M3.
//
// The filter (ThermalEstimator): a particle filter on theta = (x_c, y_c, W_T, r_T), the centre
// (m), strength (m/s) and radius (m) of one cosine thermal whose ellipticity, decay and
// surrounding sink are known (the prior's). Measurement model: w = Wz of that thermal at the
// glider's (x, y) (the other wind components are taken to have no vertical wind, true of M1-M3's
// gradient). Each update:
//   1. every particle takes a random-walk step (standard deviations centre_walk_m_per_sqrt_s,
//      and strength_walk / radius_walk relative, times sqrt(dt)): the thermal may move or
//      change, and the cloud keeps its spread;
//   2. its log-weight adds -0.5 ((w - h(theta; x, y)) / likelihood_sigma_mps)^2, a Gaussian
//      likelihood wider than the sensor noise because of the model error above;
//   3. when the effective sample size 1 / sum(w_i^2) falls below resample_fraction * particles,
//      systematic resampling; each copy p of (x_c, y_c, log W_T, log r_T) is then replaced by
//      a p + (1 - a) mean + h L z (Liu and West's kernel shrinkage: L L' the cloud's weighted
//      covariance, z ~ N(0, I), h = (4 / (6 n))^(1/8), a = sqrt(1 - h^2)), which keeps the
//      cloud's mean and covariance and keeps it from collapsing onto a few copies.
// The estimate is the weighted mean. The prior: centre ~ N(prior centre, prior_centre_sigma_m^2)
// per axis, strength and radius the prior's times exp(N(0, sigma^2)) (prior_strength_sigma,
// prior_radius_sigma). Radii are kept >= kMinRadiusM, strengths >= 0.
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
  double likelihood_sigma_mps = 0.12;       // > 0: sensor noise plus the estimate's model error
  double prior_centre_sigma_m = 20.0;       // > 0, per axis
  double prior_strength_sigma = 0.4;        // > 0, of log(W_T)
  double prior_radius_sigma = 0.4;          // > 0, of log(r_T)
  double centre_walk_m_per_sqrt_s = 0.05;   // >= 0
  double strength_walk_per_sqrt_s = 0.005;  // >= 0, of log(W_T)
  double radius_walk_per_sqrt_s = 0.005;    // >= 0, of log(r_T)
  double resample_fraction = 0.02;          // in (0, 1]
  std::uint64_t seed = 1;
  // Throws std::invalid_argument "ThermalEstimatorOptions.<field> must be ..., got <value>".
  void validate() const;
};

struct ThermalEstimate {
  double x_center_m = 0.0, y_center_m = 0.0;
  double strength_mps = 0.0, radius_m = 0.0;
};

class ThermalEstimator {
 public:
  static constexpr double kMinRadiusM = 5.0;
  // prior: the thermal believed in (its centre, strength and radius start the particles; its
  // ellipticity, decay and surrounding sink are kept). Throws std::invalid_argument on bad
  // options or a prior with radius below kMinRadiusM or negative strength.
  ThermalEstimator(const CosineThermal& prior, const ThermalEstimatorOptions& options);

  // One measurement w_mps (m/s, up) at the glider's horizontal position (x_m, y_m), dt_s (>= 0)
  // after the previous one.
  void update(double x_m, double y_m, double w_mps, double dt_s);

  ThermalEstimate estimate() const { return estimate_; }
  // The prior with the estimated centre, strength and radius.
  CosineThermal thermal() const;
  // Effective sample size after the last update (particles before any update).
  double effective_sample_size() const { return ess_; }
  int resamplings() const { return resamplings_; }

 private:
  double predicted(int i, double x, double y) const;
  void resample();
  Eigen::Vector4d point(int i) const;
  Eigen::Matrix4d covariance() const;

  CosineThermal prior_;
  ThermalEstimatorOptions options_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::vector<double> xc_, yc_, strength_, radius_, log_weight_, weight_;
  std::vector<double> tmp_xc_, tmp_yc_, tmp_strength_, tmp_radius_;
  ThermalEstimate estimate_;
  double ess_ = 0.0;
  int resamplings_ = 0;
};

// The total-energy vertical-wind estimate hdot + V Vdot / g + D V / (m g) (m/s) from the true
// rates xdot of state x under control u (the plant's), D from `glider` (the glider's own polar).
double total_energy_vertical_wind(const GliderParameters& glider, const GliderState6& x,
                                  const GliderControl2& u, const GliderState6& xdot);

}  // namespace updraft::control
