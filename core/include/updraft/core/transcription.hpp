#pragma once
// Common pieces of the direct transcriptions: the time grid, the decision-variable layout of the
// non-state unknowns (free initial states, control parameters, free static parameters, free final
// time) and the simulated trajectory.

#include <memory>
#include <string>
#include <vector>

#include "updraft/core/control_parameterization.hpp"
#include "updraft/core/ocp.hpp"

namespace updraft {

// A trajectory on the transcription grid t_k = k tf / N, k = 0..N.
struct Trajectory {
  Vector t;   // N + 1 times (s)
  Matrix x;   // (N + 1) x nx states
  Matrix u;   // (N + 1) x nu controls in force at t_k (at t_N: the value at the end of the last step)
  Vector p;   // static parameters
  double tf = 0.0;
  double running_cost = 0.0;  // integral of L by RK4
};

// Indices of the components of a box whose lower bound is below the upper bound.
std::vector<int> free_indices(const Bounds& bounds);

// The unknowns of a shooting transcription other than the node states:
//   v = [x0 (free components), theta, p (free components), tf (if free)].
class ShootingLayout {
 public:
  ShootingLayout() = default;
  ShootingLayout(const Ocp& ocp, const ControlParameterization& controls);

  int size() const { return size_; }
  int num_free_initial_states() const { return static_cast<int>(free_x0_.size()); }
  int theta_offset() const { return theta_offset_; }
  int num_theta() const { return num_theta_; }
  int p_offset() const { return p_offset_; }
  bool tf_free() const { return tf_free_; }
  int tf_index() const { return tf_index_; }  // -1 if fixed
  const std::vector<int>& free_initial_states() const { return free_x0_; }
  const std::vector<int>& free_parameters() const { return free_p_; }

  const Bounds& bounds() const { return bounds_; }
  const std::vector<std::string>& names() const { return names_; }

  // Full x0, theta, p and tf from v (fixed components from the OCP's bounds).
  void unpack(const ConstVectorRef& v, VectorRef x0, VectorRef theta, VectorRef p,
              double& tf) const;
  Vector pack(const Vector& x0, const Vector& theta, const Vector& p, double tf) const;

 private:
  std::vector<int> free_x0_;
  std::vector<int> free_p_;
  Vector fixed_x0_;
  Vector fixed_p_;
  double fixed_tf_ = 0.0;
  int theta_offset_ = 0;
  int num_theta_ = 0;
  int p_offset_ = 0;
  int tf_index_ = -1;
  bool tf_free_ = false;
  int size_ = 0;
  Bounds bounds_;
  std::vector<std::string> names_;
};

}  // namespace updraft
