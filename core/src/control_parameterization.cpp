#include "updraft/core/control_parameterization.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace updraft {

ControlKind parse_control_kind(const std::string& name) {
  if (name == "constant") return ControlKind::kConstant;
  if (name == "piecewise_constant") return ControlKind::kPiecewiseConstant;
  if (name == "cubic_hermite") return ControlKind::kCubicHermite;
  throw std::invalid_argument("unknown control kind '" + name +
                              "' (expected constant, piecewise_constant, cubic_hermite)");
}

std::string to_string(ControlKind kind) {
  switch (kind) {
    case ControlKind::kConstant:
      return "constant";
    case ControlKind::kPiecewiseConstant:
      return "piecewise_constant";
    case ControlKind::kCubicHermite:
      return "cubic_hermite";
  }
  return "unknown";
}

int channel_parameter_count(const ControlChannelSpec& c) {
  switch (c.kind) {
    case ControlKind::kConstant:
      return 1;
    case ControlKind::kPiecewiseConstant:
      return c.segments;
    case ControlKind::kCubicHermite:
      return 2 * (c.periodic ? c.segments : c.segments + 1);
  }
  return 0;
}

namespace {
int interval_of(double tau, int n) {
  return std::clamp(static_cast<int>(std::floor(tau * n)), 0, n - 1);
}
}  // namespace

ControlParameterization::ControlParameterization(std::vector<ControlChannelSpec> channels,
                                                 Bounds control_bounds, Bounds rate_bounds)
    : channels_(std::move(channels)),
      control_bounds_(std::move(control_bounds)),
      rate_bounds_(std::move(rate_bounds)) {
  const int nu = static_cast<int>(channels_.size());
  if (control_bounds_.size() != nu || rate_bounds_.size() != nu)
    throw std::invalid_argument("ControlParameterization: bounds must have one entry per channel");
  offsets_.resize(nu);
  num_parameters_ = 0;
  for (int c = 0; c < nu; ++c) {
    const auto& ch = channels_[c];
    if (ch.segments < 1) {
      std::ostringstream os;
      os << "ControlParameterization: channel " << c << " segments must be >= 1, got "
         << ch.segments;
      throw std::invalid_argument(os.str());
    }
    if (ch.periodic && ch.kind != ControlKind::kCubicHermite)
      throw std::invalid_argument("ControlParameterization: channel " + std::to_string(c) +
                                  " periodic applies to cubic_hermite only");
    offsets_[c] = num_parameters_;
    num_parameters_ += channel_parameter_count(ch);
  }
  parameter_bounds_.lower.resize(num_parameters_);
  parameter_bounds_.upper.resize(num_parameters_);
  for (int c = 0; c < nu; ++c) {
    const auto& ch = channels_[c];
    const int n = channel_parameter_count(ch);
    for (int i = 0; i < n; ++i) {
      const bool is_rate = ch.kind == ControlKind::kCubicHermite && (i % 2 == 1);
      const Bounds& b = is_rate ? rate_bounds_ : control_bounds_;
      parameter_bounds_.lower(offsets_[c] + i) = b.lower(c);
      parameter_bounds_.upper(offsets_[c] + i) = b.upper(c);
    }
  }
}

std::vector<std::string> ControlParameterization::parameter_names(
    const std::vector<std::string>& control_names) const {
  std::vector<std::string> names;
  for (int c = 0; c < num_controls(); ++c) {
    const std::string base =
        c < static_cast<int>(control_names.size()) ? control_names[c] : "u" + std::to_string(c);
    const auto& ch = channels_[c];
    const int n = channel_parameter_count(ch);
    for (int i = 0; i < n; ++i) {
      if (ch.kind == ControlKind::kCubicHermite)
        names.push_back(base + (i % 2 == 0 ? ".value[" : ".rate[") + std::to_string(i / 2) + "]");
      else
        names.push_back(base + "[" + std::to_string(i) + "]");
    }
  }
  return names;
}

int ControlParameterization::basis(int channel, double tau, double tau_mid,
                                   BasisTerm* terms) const {
  const auto& ch = channels_[channel];
  const int off = offsets_[channel];
  switch (ch.kind) {
    case ControlKind::kConstant:
      terms[0] = {off, 1.0, 0.0};
      return 1;
    case ControlKind::kPiecewiseConstant: {
      const int j = interval_of(tau_mid >= 0.0 ? tau_mid : tau, ch.segments);
      terms[0] = {off + j, 1.0, 0.0};
      return 1;
    }
    case ControlKind::kCubicHermite: {
      const int n = ch.segments;
      const int j = interval_of(tau, n);
      const double s = tau * n - j;
      const double s2 = s * s, s3 = s2 * s;
      const int j1 = ch.periodic ? (j + 1) % n : j + 1;
      const double inv_n = 1.0 / n;  // segment duration = tf / n
      terms[0] = {off + 2 * j, 2 * s3 - 3 * s2 + 1, 0.0};
      terms[1] = {off + 2 * j + 1, 0.0, (s3 - 2 * s2 + s) * inv_n};
      terms[2] = {off + 2 * j1, -2 * s3 + 3 * s2, 0.0};
      terms[3] = {off + 2 * j1 + 1, 0.0, (s3 - s2) * inv_n};
      return 4;
    }
  }
  return 0;
}

void ControlParameterization::evaluate(const ConstVectorRef& theta, double tf, double tau,
                                       double tau_mid, VectorRef u) const {
  BasisTerm terms[kMaxTermsPerChannel];
  for (int c = 0; c < num_controls(); ++c) {
    const int n = basis(c, tau, tau_mid, terms);
    double v = 0.0;
    for (int i = 0; i < n; ++i) v += (terms[i].a + terms[i].b * tf) * theta(terms[i].index);
    u(c) = v;
  }
}

void ControlParameterization::evaluate_rate(const ConstVectorRef& theta, double tf, double tau,
                                            VectorRef udot) const {
  for (int c = 0; c < num_controls(); ++c) {
    const auto& ch = channels_[c];
    if (ch.kind != ControlKind::kCubicHermite) {
      udot(c) = 0.0;
      continue;
    }
    const int n = ch.segments;
    const int off = offsets_[c];
    const int j = interval_of(tau, n);
    const double s = tau * n - j;
    const int j1 = ch.periodic ? (j + 1) % n : j + 1;
    const double dt_seg = tf / n;
    const double d00 = 6 * s * s - 6 * s, d10 = 3 * s * s - 4 * s + 1;
    const double d01 = -6 * s * s + 6 * s, d11 = 3 * s * s - 2 * s;
    udot(c) = (d00 * theta(off + 2 * j) + d01 * theta(off + 2 * j1)) / dt_seg +
              d10 * theta(off + 2 * j + 1) + d11 * theta(off + 2 * j1 + 1);
  }
}

Vector ControlParameterization::constant(const Vector& u) const {
  Vector theta = Vector::Zero(num_parameters_);
  for (int c = 0; c < num_controls(); ++c) {
    const auto& ch = channels_[c];
    const int n = channel_parameter_count(ch);
    for (int i = 0; i < n; ++i) {
      const bool is_rate = ch.kind == ControlKind::kCubicHermite && (i % 2 == 1);
      theta(offsets_[c] + i) = is_rate ? 0.0 : u(c);
    }
  }
  return theta;
}

void ControlParameterization::set_sine(int channel, double mean, double amplitude, int cycles,
                                       double phase_rad, double tf, VectorRef theta) const {
  const auto& ch = channels_[channel];
  const int off = offsets_[channel];
  const double w = 2.0 * std::numbers::pi * cycles;
  switch (ch.kind) {
    case ControlKind::kConstant:
      theta(off) = mean;
      return;
    case ControlKind::kPiecewiseConstant:
      for (int j = 0; j < ch.segments; ++j) {
        const double tau = (j + 0.5) / ch.segments;
        theta(off + j) = mean + amplitude * std::sin(w * tau + phase_rad);
      }
      return;
    case ControlKind::kCubicHermite: {
      const int nodes = ch.periodic ? ch.segments : ch.segments + 1;
      for (int j = 0; j < nodes; ++j) {
        const double tau = static_cast<double>(j) / ch.segments;
        const double angle = w * tau + phase_rad;
        theta(off + 2 * j) = mean + amplitude * std::sin(angle);
        theta(off + 2 * j + 1) = amplitude * w / tf * std::cos(angle);
      }
      return;
    }
  }
}

}  // namespace updraft
