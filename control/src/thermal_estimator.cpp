#include "updraft/control/thermal_estimator.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <variant>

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
  if (!(initial_likelihood_sigma_mps >= likelihood_sigma_mps) ||
      !std::isfinite(initial_likelihood_sigma_mps))
    bad("initial_likelihood_sigma_mps", "finite and >= likelihood_sigma_mps",
        initial_likelihood_sigma_mps);
  if (!non_negative(likelihood_anneal_s))
    bad("likelihood_anneal_s", "finite and >= 0", likelihood_anneal_s);
  if (!non_negative(prior_velocity_sigma_mps))
    bad("prior_velocity_sigma_mps", "finite and >= 0", prior_velocity_sigma_mps);
  if (!non_negative(velocity_walk_mps_per_sqrt_s))
    bad("velocity_walk_mps_per_sqrt_s", "finite and >= 0", velocity_walk_mps_per_sqrt_s);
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
  prior_.smoothing_m = 0.0;  // the particles predict the exact thermal
  for (auto* v : {&xc_, &yc_, &vx_, &vy_, &strength_, &radius_, &log_weight_, &weight_, &tmp_xc_,
                  &tmp_yc_, &tmp_vx_, &tmp_vy_, &tmp_strength_, &tmp_radius_}) {
    v->assign(n, 0.0);
  }
  for (int i = 0; i < n; ++i) {
    xc_[i] = prior_.x_center_m + options_.prior_centre_sigma_m * normal_(rng_);
    yc_[i] = prior_.y_center_m + options_.prior_centre_sigma_m * normal_(rng_);
    strength_[i] = prior_.strength_mps * std::exp(options_.prior_strength_sigma * normal_(rng_));
    radius_[i] = std::max(kMinRadiusM,
                          prior_.radius_m * std::exp(options_.prior_radius_sigma * normal_(rng_)));
    if (options_.prior_velocity_sigma_mps > 0.0) {
      vx_[i] = options_.prior_velocity_sigma_mps * normal_(rng_);
      vy_[i] = options_.prior_velocity_sigma_mps * normal_(rng_);
    }
    weight_[i] = 1.0 / n;
  }
  estimate_ = {prior_.x_center_m, prior_.y_center_m, prior_.strength_mps, prior_.radius_m};
  ess_ = n;
}

// The measurement particle i predicts (ThermalMeasurement): Wz of its thermal (MODELS.md
// section 3, exact, with the prior's e, f, wd) less the path factor times its slope along the
// ground velocity.
double ThermalEstimator::predicted(int i, const ThermalMeasurement& m) const {
  CosineThermal t = prior_;
  t.x_center_m = xc_[i];
  t.y_center_m = yc_[i];
  t.strength_mps = strength_[i];
  t.radius_m = radius_[i];
  WindSample<double> w;
  w.velocity.setZero();
  w.jacobian.setZero();
  w.time_derivative.setZero();
  t.accumulate<double>(Eigen::Vector3d(m.x_m, m.y_m, 0.0), 0.0, w);
  const double slope = w.jacobian(2, 0) * m.ground_vx_mps + w.jacobian(2, 1) * m.ground_vy_mps;
  return w.velocity(2) - m.path_factor_s * slope;
}

void ThermalEstimator::update(const ThermalMeasurement& m, double dt_s) {
  const int n = options_.particles;
  dt_s = std::max(0.0, dt_s);
  const double sq = std::sqrt(dt_s);
  const double sv = options_.velocity_walk_mps_per_sqrt_s * sq;
  const double sc = options_.centre_walk_m_per_sqrt_s * sq;
  const double ss = options_.strength_walk_per_sqrt_s * sq;
  const double sr = options_.radius_walk_per_sqrt_s * sq;
  elapsed_s_ += dt_s;
  const double s_end = options_.likelihood_sigma_mps;
  const double sigma = options_.likelihood_anneal_s > 0.0
                           ? s_end + (options_.initial_likelihood_sigma_mps - s_end) *
                                         std::exp(-elapsed_s_ / options_.likelihood_anneal_s)
                           : s_end;
  const double inv_var = 1.0 / (sigma * sigma);
  double max_log = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    if (sv > 0.0) {
      vx_[i] += sv * normal_(rng_);
      vy_[i] += sv * normal_(rng_);
    }
    xc_[i] += vx_[i] * dt_s;
    yc_[i] += vy_[i] * dt_s;
    if (sc > 0.0) {
      xc_[i] += sc * normal_(rng_);
      yc_[i] += sc * normal_(rng_);
    }
    if (ss > 0.0) strength_[i] *= std::exp(ss * normal_(rng_));
    if (sr > 0.0) radius_[i] = std::max(kMinRadiusM, radius_[i] * std::exp(sr * normal_(rng_)));
    const double r = m.w_mps - predicted(i, m);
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
  ThermalEstimate e;
  for (int i = 0; i < n; ++i) {
    e.x_center_m += weight_[i] * xc_[i];
    e.y_center_m += weight_[i] * yc_[i];
    e.vx_center_mps += weight_[i] * vx_[i];
    e.vy_center_mps += weight_[i] * vy_[i];
    e.strength_mps += weight_[i] * strength_[i];
    e.radius_m += weight_[i] * radius_[i];
  }
  estimate_ = e;
  if (ess_ < options_.resample_fraction * n) resample();
}

// The weighted covariance of (x_c, y_c, v_x, v_y, log W_T, log r_T) about their weighted mean,
// for the resampling kernel.
ThermalEstimator::Matrix6 ThermalEstimator::covariance(const Vector6& mean) const {
  const int n = options_.particles;
  Matrix6 c = Matrix6::Zero();
  for (int i = 0; i < n; ++i) {
    const Vector6 d = point(i) - mean;
    c.noalias() += weight_[i] * d * d.transpose();
  }
  return c;
}

ThermalEstimator::Vector6 ThermalEstimator::point(int i) const {
  Vector6 p;
  p << xc_[i], yc_[i], vx_[i], vy_[i], std::log(std::max(strength_[i], 1e-6)), std::log(radius_[i]);
  return p;
}

// Systematic resampling: one uniform offset, n equally spaced points through the cumulative
// weights.
void ThermalEstimator::resample() {
  const int n = options_.particles;
  // Regularized particle filter: after resampling every particle moves by a draw from a
  // Gaussian kernel of the cloud's covariance times h^2, h = (4 / (n (d + 2)))^(1 / (d + 4))
  // (d = 6), which keeps the cloud from collapsing onto a few copies.
  Vector6 mean = Vector6::Zero();
  for (int i = 0; i < n; ++i) mean += weight_[i] * point(i);
  const Matrix6 cov = covariance(mean);
  Eigen::LLT<Matrix6> llt(cov + 1e-12 * Matrix6::Identity());
  const double h = std::pow(4.0 / (n * 8.0), 1.0 / 10.0);
  const double shrink = std::sqrt(1.0 - h * h);  // Liu and West: the cloud's covariance is kept
  Matrix6 kernel =
      llt.info() == Eigen::Success ? Matrix6(h * Matrix6(llt.matrixL())) : Matrix6::Zero();
  const bool moving_centre = moving();
  if (!moving_centre) kernel.middleRows<2>(2).setZero();  // still: no velocity spread
  std::uniform_real_distribution<double> uniform(0.0, 1.0 / n);
  const double u0 = uniform(rng_);
  double cumulative = weight_[0];
  int j = 0;
  for (int i = 0; i < n; ++i) {
    const double u = u0 + static_cast<double>(i) / n;
    while (u > cumulative && j + 1 < n) cumulative += weight_[++j];
    Vector6 z;
    for (int d = 0; d < 6; ++d) z(d) = normal_(rng_);
    const Vector6 p = shrink * point(j) + (1.0 - shrink) * mean + kernel * z;
    tmp_xc_[i] = p(0);
    tmp_yc_[i] = p(1);
    tmp_vx_[i] = moving_centre ? p(2) : 0.0;
    tmp_vy_[i] = moving_centre ? p(3) : 0.0;
    tmp_strength_[i] = std::exp(p(4));
    tmp_radius_[i] = std::max(kMinRadiusM, std::exp(p(5)));
  }
  xc_.swap(tmp_xc_);
  yc_.swap(tmp_yc_);
  vx_.swap(tmp_vx_);
  vy_.swap(tmp_vy_);
  strength_.swap(tmp_strength_);
  radius_.swap(tmp_radius_);
  std::fill(weight_.begin(), weight_.end(), 1.0 / n);
  ++resamplings_;
}

CosineThermal ThermalEstimator::thermal_at(double lead_s) const {
  CosineThermal t = prior_;
  t.x_center_m = estimate_.x_center_m + lead_s * estimate_.vx_center_mps;
  t.y_center_m = estimate_.y_center_m + lead_s * estimate_.vy_center_mps;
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

ThermalMeasurement thermal_measurement(const GliderParameters& glider, const WindField& known_wind,
                                       const GliderState6& x, const GliderState6& xdot,
                                       double w_mps) {
  const double g = glider.gravity_mps2, v = x(kV);
  const double cg = std::cos(x(kGamma)), sg = std::sin(x(kGamma));
  const Eigen::Vector3d e(cg * std::cos(x(kPsi)), cg * std::sin(x(kPsi)), sg);
  const Eigen::Vector3d rdot = xdot.head<3>();
  const WindSample<double> known = known_wind.evaluate<double>(x.head<3>(), 0.0);
  const double known_part = known.velocity(2) - v * (known.jacobian * rdot).dot(e) / g;
  return {x(kX), x(kY), w_mps - known_part, rdot(0), rdot(1), v * sg / g};
}

WindField without_first_cosine_thermal(const WindField& wind) {
  std::vector<WindComponent> rest;
  bool removed = false;
  for (const WindComponent& c : wind.components()) {
    if (!removed && std::holds_alternative<CosineThermal>(c)) {
      removed = true;
      continue;
    }
    rest.push_back(c);
  }
  return WindField(std::move(rest));
}

}  // namespace updraft::control
