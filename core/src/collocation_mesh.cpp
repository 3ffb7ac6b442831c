// Collocation's mesh error estimate and mesh refinement (collocation.hpp).

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "collocation_schemes.hpp"
#include "updraft/core/collocation.hpp"

namespace updraft {

using collocation_detail::lagrange_basis;

Collocation::ErrorEstimate Collocation::estimate_error(
    const ConstVectorRef& z, const AdaptiveIntegrationOptions& options) const {
  std::vector<double> l;
  const double tf = z(tf_index());
  const IntervalControl control = [&](int k, double t, VectorRef u) {
    const Scheme& s = *schemes_[k];
    const int m = static_cast<int>(s.tau.size());
    const double s0 = mesh_.breaks[k], ds = mesh_.breaks[k + 1] - s0;
    const double tau = std::clamp((t / tf - s0) / ds, 0.0, 1.0);
    l.resize(m);
    lagrange_basis(s.tau, tau, l.data(), nullptr);
    u.setZero();
    for (int q = 0; q < m; ++q) u += l[q] * z.segment(control_index(first_point_[k] + q), nu_);
  };
  return estimate_error(z, control, options);
}

Collocation::ErrorEstimate Collocation::estimate_error(
    const ConstVectorRef& z, const IntervalControl& control,
    const AdaptiveIntegrationOptions& options) const {
  ErrorEstimate est;
  const int K = intervals();
  est.interval_error = Vector::Zero(K);
  const double tf = z(tf_index());
  const Vector p = z.segment(p_offset(), np_);
  Vector scale = Vector::Ones(nx_);
  for (int j = 0; j < num_points_; ++j)
    for (int i = 0; i < nx_; ++i)
      scale(i) = std::max(scale(i), 1.0 + std::abs(z(state_index(j) + i)));
  for (int k = 0; k < K; ++k) {
    const Scheme& s = *schemes_[k];
    const int m = static_cast<int>(s.tau.size());
    const int first = first_point_[k], last = first + m - 1;
    const std::vector<double> breaks = {mesh_.breaks[k] * tf, mesh_.breaks[k + 1] * tf};
    const PieceControl piece_control = [&](double t, int, VectorRef u) { control(k, t, u); };
    const AdaptiveIntegrationResult r = integrate_adaptive_pieces(
        *ocp_, breaks, piece_control, p, z.segment(state_index(first), nx_), options);
    if (!r.ok) {
      est.ok = false;
      est.message = "interval " + std::to_string(k) + ": " + r.message;
      est.interval_error(k) = std::numeric_limits<double>::infinity();
      continue;
    }
    double e = 0.0;
    for (int i = 0; i < nx_; ++i)
      e = std::max(e, std::abs(r.x_final(i) - z(state_index(last) + i)) / scale(i));
    est.interval_error(k) = e;
  }
  est.max_error = 0.0;
  for (int k = 0; k < K; ++k) est.max_error = std::max(est.max_error, est.interval_error(k));
  return est;
}

CollocationMesh Collocation::refined_mesh(const ErrorEstimate& estimate, double tolerance,
                                          int max_split) const {
  if (!(tolerance > 0.0) || max_split < 2)
    throw std::invalid_argument(
        "Collocation::refined_mesh: tolerance must be > 0 and max_split >= 2");
  if (estimate.interval_error.size() != intervals())
    throw std::invalid_argument("Collocation::refined_mesh: the estimate is of another mesh");
  CollocationMesh out;
  out.breaks.push_back(0.0);
  for (int k = 0; k < intervals(); ++k) {
    const double e = estimate.interval_error(k);
    const int n_points = method_ == CollocationMethod::kRadau ? mesh_.points[k] : 0;
    int parts = 1;
    if (!(e <= tolerance)) {
      const int order = collocation_order(method_, n_points);
      const double want = std::isfinite(e) ? std::ceil(std::pow(e / tolerance, 1.0 / (order + 1)))
                                           : static_cast<double>(max_split);
      parts = static_cast<int>(std::clamp(want, 2.0, static_cast<double>(max_split)));
    }
    const double s0 = mesh_.breaks[k], ds = mesh_.breaks[k + 1] - s0;
    for (int i = 1; i <= parts; ++i) {
      out.breaks.push_back(i == parts ? mesh_.breaks[k + 1] : s0 + ds * i / parts);
      if (method_ == CollocationMethod::kRadau) out.points.push_back(n_points);
    }
  }
  out.breaks.back() = 1.0;
  return out;
}

}  // namespace updraft
