#include "updraft/control/thermal_estimator.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace updraft::control {

namespace {

[[noreturn]] void bad(const char* field, const char* req, double v) {
  std::ostringstream s;
  s << "ThermalEstimatorOptions." << field << " must be " << req << ", got " << v;
  throw std::invalid_argument(s.str());
}

bool positive(double v) { return v > 0.0 && std::isfinite(v); }
bool non_negative(double v) { return v >= 0.0 && std::isfinite(v); }

}  // namespace

void ThermalEstimatorOptions::validate() const {
  if (particles < 10 || particles > 1000000) bad("particles", "in [10, 1000000]", particles);
  if (!positive(likelihood_sigma_mps))
    bad("likelihood_sigma_mps", "finite and > 0", likelihood_sigma_mps);
  if (!positive(prior_centre_sigma_m))
    bad("prior_centre_sigma_m", "finite and > 0", prior_centre_sigma_m);
  if (!positive(prior_strength_sigma))
    bad("prior_strength_sigma", "finite and > 0", prior_strength_sigma);
  if (!positive(prior_radius_sigma))
    bad("prior_radius_sigma", "finite and > 0", prior_radius_sigma);
  if (!non_negative(centre_walk_m_per_sqrt_s))
    bad("centre_walk_m_per_sqrt_s", "finite and >= 0", centre_walk_m_per_sqrt_s);
  if (!non_negative(strength_walk_per_sqrt_s))
    bad("strength_walk_per_sqrt_s", "finite and >= 0", strength_walk_per_sqrt_s);
  if (!non_negative(radius_walk_per_sqrt_s))
    bad("radius_walk_per_sqrt_s", "finite and >= 0", radius_walk_per_sqrt_s);
  if (!(resample_fraction > 0.0 && resample_fraction <= 1.0))
    bad("resample_fraction", "in (0, 1]", resample_fraction);
}

ThermalEstimator::ThermalEstimator(const CosineThermal& prior,
                                   const ThermalEstimatorOptions& options)
    : prior_(prior), options_(options), rng_(options.seed) {
  options_.validate();
  prior_.validate();
  if (!(prior_.radius_m >= kMinRadiusM) || !(prior_.strength_mps >= 0.0)) {
    std::ostringstream s;
    s << "ThermalEstimator: the prior thermal needs radius_m >= " << kMinRadiusM
      << " and strength_mps >= 0, got " << prior_.radius_m << " and " << prior_.strength_mps;
    throw std::invalid_argument(s.str());
  }
  const int n = options_.particles;
  for (auto* v : {&xc_, &yc_, &strength_, &radius_, &log_weight_, &weight_, &tmp_xc_, &tmp_yc_,
                  &tmp_strength_, &tmp_radius_}) {
    v->assign(n, 0.0);
  }
  for (int i = 0; i < n; ++i) {
    xc_[i] = prior_.x_center_m + options_.prior_centre_sigma_m * normal_(rng_);
    yc_[i] = prior_.y_center_m + options_.prior_centre_sigma_m * normal_(rng_);
    strength_[i] = prior_.strength_mps * std::exp(options_.prior_strength_sigma * normal_(rng_));
    radius_[i] = std::max(kMinRadiusM,
                          prior_.radius_m * std::exp(options_.prior_radius_sigma * normal_(rng_)));
    weight_[i] = 1.0 / n;
  }
  estimate_ = {prior_.x_center_m, prior_.y_center_m, prior_.strength_mps, prior_.radius_m};
  ess_ = n;
}

// Wz of particle i's thermal at (x, y) (MODELS.md section 3, exact, with the prior's e, f, wd).
double ThermalEstimator::predicted(int i, double x, double y) const {
  const double e = prior_.ellipticity;
  const double dx = e * (x - xc_[i]), dy = (y - yc_[i]) / e;
  const double rg2 = dx * dx + dy * dy;
  const double rt2 = radius_[i] * radius_[i];
  double t = 0.0;
  if (rg2 <= 3.0 * rt2) {
    const double decay = prior_.decay_form == CosineDecay::kDistanceSquared
                             ? std::exp(prior_.decay * rg2)
                             : std::exp(prior_.decay * std::sqrt(rg2));
    t = strength_[i] * std::cos(std::numbers::pi * rg2 / (2.0 * rt2)) * decay;
  }
  return t + prior_.surrounding_sink_mps;
}

void ThermalEstimator::update(double x_m, double y_m, double w_mps, double dt_s) {
  const int n = options_.particles;
  const double sq = std::sqrt(std::max(0.0, dt_s));
  const double sc = options_.centre_walk_m_per_sqrt_s * sq;
  const double ss = options_.strength_walk_per_sqrt_s * sq;
  const double sr = options_.radius_walk_per_sqrt_s * sq;
  const double inv_var = 1.0 / (options_.likelihood_sigma_mps * options_.likelihood_sigma_mps);
  double max_log = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    if (sc > 0.0) {
      xc_[i] += sc * normal_(rng_);
      yc_[i] += sc * normal_(rng_);
    }
    if (ss > 0.0) strength_[i] *= std::exp(ss * normal_(rng_));
    if (sr > 0.0) radius_[i] = std::max(kMinRadiusM, radius_[i] * std::exp(sr * normal_(rng_)));
    const double r = w_mps - predicted(i, x_m, y_m);
    log_weight_[i] = std::log(weight_[i]) - 0.5 * r * r * inv_var;
    max_log = std::max(max_log, log_weight_[i]);
  }
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    weight_[i] = std::exp(log_weight_[i] - max_log);
    sum += weight_[i];
  }
  double sum2 = 0.0;
  for (int i = 0; i < n; ++i) {
    weight_[i] /= sum;
    sum2 += weight_[i] * weight_[i];
  }
  ess_ = 1.0 / sum2;
  ThermalEstimate e{0.0, 0.0, 0.0, 0.0};
  for (int i = 0; i < n; ++i) {
    e.x_center_m += weight_[i] * xc_[i];
    e.y_center_m += weight_[i] * yc_[i];
    e.strength_mps += weight_[i] * strength_[i];
    e.radius_m += weight_[i] * radius_[i];
  }
  estimate_ = e;
  if (ess_ < options_.resample_fraction * n) resample();
}

// The weighted covariance of (x_c, y_c, log W_T, log r_T), for the resampling kernel.
Eigen::Matrix4d ThermalEstimator::covariance() const {
  const int n = options_.particles;
  Eigen::Vector4d mean = Eigen::Vector4d::Zero();
  for (int i = 0; i < n; ++i) mean += weight_[i] * point(i);
  Eigen::Matrix4d c = Eigen::Matrix4d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector4d d = point(i) - mean;
    c.noalias() += weight_[i] * d * d.transpose();
  }
  return c;
}

Eigen::Vector4d ThermalEstimator::point(int i) const {
  return {xc_[i], yc_[i], std::log(std::max(strength_[i], 1e-6)), std::log(radius_[i])};
}

// Systematic resampling: one uniform offset, n equally spaced points through the cumulative
// weights.
void ThermalEstimator::resample() {
  const int n = options_.particles;
  // Regularized particle filter: after resampling every particle moves by a draw from a
  // Gaussian kernel of the cloud's covariance times h^2, h = (4 / (n (d + 2)))^(1 / (d + 4))
  // (d = 4), which keeps the cloud from collapsing onto a few copies.
  Eigen::Vector4d mean = Eigen::Vector4d::Zero();
  for (int i = 0; i < n; ++i) mean += weight_[i] * point(i);
  const Eigen::Matrix4d cov = covariance();
  Eigen::LLT<Eigen::Matrix4d> llt(cov + 1e-12 * Eigen::Matrix4d::Identity());
  const double h = std::pow(4.0 / (n * 6.0), 1.0 / 8.0);
  const double shrink = std::sqrt(1.0 - h * h);  // Liu and West: the cloud's covariance is kept
  const Eigen::Matrix4d kernel = llt.info() == Eigen::Success
                                     ? Eigen::Matrix4d(h * Eigen::Matrix4d(llt.matrixL()))
                                     : Eigen::Matrix4d::Zero();
  std::uniform_real_distribution<double> uniform(0.0, 1.0 / n);
  const double u0 = uniform(rng_);
  double cumulative = weight_[0];
  int j = 0;
  for (int i = 0; i < n; ++i) {
    const double u = u0 + static_cast<double>(i) / n;
    while (u > cumulative && j + 1 < n) cumulative += weight_[++j];
    const Eigen::Vector4d z(normal_(rng_), normal_(rng_), normal_(rng_), normal_(rng_));
    const Eigen::Vector4d p = shrink * point(j) + (1.0 - shrink) * mean + kernel * z;
    tmp_xc_[i] = p(0);
    tmp_yc_[i] = p(1);
    tmp_strength_[i] = std::exp(p(2));
    tmp_radius_[i] = std::max(kMinRadiusM, std::exp(p(3)));
  }
  xc_.swap(tmp_xc_);
  yc_.swap(tmp_yc_);
  strength_.swap(tmp_strength_);
  radius_.swap(tmp_radius_);
  std::fill(weight_.begin(), weight_.end(), 1.0 / n);
  ++resamplings_;
}

CosineThermal ThermalEstimator::thermal() const {
  CosineThermal t = prior_;
  t.x_center_m = estimate_.x_center_m;
  t.y_center_m = estimate_.y_center_m;
  t.strength_mps = estimate_.strength_mps;
  t.radius_m = estimate_.radius_m;
  return t;
}

double total_energy_vertical_wind(const GliderParameters& glider, const GliderState6& x,
                                  const GliderControl2& u, const GliderState6& xdot) {
  const double g = glider.gravity_mps2, v = x(kV), cl = u(kCL);
  const double drag = 0.5 * glider.air_density_kgpm3 * v * v * glider.wing_area_m2 *
                      (glider.cd0 + glider.induced_drag_factor() * cl * cl);
  return xdot(kH) + v * xdot(kV) / g + drag * v / (glider.mass_kg * g);
}

}  // namespace updraft::control
