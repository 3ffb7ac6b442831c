#include "updraft/core/transcription.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace updraft {

std::vector<int> free_indices(const Bounds& bounds) {
  std::vector<int> idx;
  for (int i = 0; i < bounds.size(); ++i)
    if (bounds.lower(i) < bounds.upper(i)) idx.push_back(i);
  return idx;
}

ShootingLayout::ShootingLayout(const Ocp& ocp, const ControlParameterization& controls) {
  const auto& d = ocp.dimensions();
  const auto& info = ocp.info();
  if (controls.num_controls() != d.nu)
    throw std::invalid_argument("ShootingLayout: the control parameterization has " +
                                std::to_string(controls.num_controls()) +
                                " channels, the OCP has " + std::to_string(d.nu) + " controls");
  // Initial states: the initial box intersected with the path box.
  Bounds x0b = info.initial_state_bounds;
  x0b.lower = x0b.lower.cwiseMax(info.state_bounds.lower);
  x0b.upper = x0b.upper.cwiseMin(info.state_bounds.upper);
  free_x0_ = free_indices(x0b);
  fixed_x0_ = x0b.lower;
  free_p_ = free_indices(info.parameter_bounds);
  fixed_p_ = info.parameter_bounds.lower;
  tf_free_ = info.tf_lower < info.tf_upper;
  fixed_tf_ = info.tf_lower;

  const int nfx = static_cast<int>(free_x0_.size());
  theta_offset_ = nfx;
  num_theta_ = controls.num_parameters();
  p_offset_ = theta_offset_ + num_theta_;
  size_ = p_offset_ + static_cast<int>(free_p_.size()) + (tf_free_ ? 1 : 0);
  tf_index_ = tf_free_ ? size_ - 1 : -1;

  bounds_.lower.resize(size_);
  bounds_.upper.resize(size_);
  names_.clear();
  auto name_of = [](const std::vector<std::string>& names, int i, const char* prefix) {
    return i < static_cast<int>(names.size()) ? names[i] : std::string(prefix) + std::to_string(i);
  };
  for (int i = 0; i < nfx; ++i) {
    bounds_.lower(i) = x0b.lower(free_x0_[i]);
    bounds_.upper(i) = x0b.upper(free_x0_[i]);
    names_.push_back(name_of(info.state_names, free_x0_[i], "x") + "(0)");
  }
  bounds_.lower.segment(theta_offset_, num_theta_) = controls.parameter_bounds().lower;
  bounds_.upper.segment(theta_offset_, num_theta_) = controls.parameter_bounds().upper;
  for (auto& n : controls.parameter_names(info.control_names)) names_.push_back(n);
  for (int i = 0; i < static_cast<int>(free_p_.size()); ++i) {
    bounds_.lower(p_offset_ + i) = info.parameter_bounds.lower(free_p_[i]);
    bounds_.upper(p_offset_ + i) = info.parameter_bounds.upper(free_p_[i]);
    names_.push_back(name_of(info.parameter_names, free_p_[i], "p"));
  }
  if (tf_free_) {
    bounds_.lower(tf_index_) = info.tf_lower;
    bounds_.upper(tf_index_) = info.tf_upper;
    names_.push_back("tf");
  }
}

void ShootingLayout::unpack(const ConstVectorRef& v, VectorRef x0, VectorRef theta, VectorRef p,
                            double& tf) const {
  x0 = fixed_x0_;
  for (int i = 0; i < static_cast<int>(free_x0_.size()); ++i) x0(free_x0_[i]) = v(i);
  theta = v.segment(theta_offset_, num_theta_);
  p = fixed_p_;
  for (int i = 0; i < static_cast<int>(free_p_.size()); ++i) p(free_p_[i]) = v(p_offset_ + i);
  tf = tf_free_ ? v(tf_index_) : fixed_tf_;
}

Vector ShootingLayout::pack(const Vector& x0, const Vector& theta, const Vector& p,
                            double tf) const {
  Vector v(size_);
  for (int i = 0; i < static_cast<int>(free_x0_.size()); ++i) v(i) = x0(free_x0_[i]);
  v.segment(theta_offset_, num_theta_) = theta;
  for (int i = 0; i < static_cast<int>(free_p_.size()); ++i) v(p_offset_ + i) = p(free_p_[i]);
  if (tf_free_) v(tf_index_) = tf;
  return v;
}

}  // namespace updraft
