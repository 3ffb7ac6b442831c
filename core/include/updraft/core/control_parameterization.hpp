#pragma once
// Control parameterizations: the map from a parameter vector theta to the control history u(t) on
// [0, tf], written in normalized time tau = t / tf in [0, 1].
//
// Each control channel has its own kind:
//  - kConstant: one value for the whole horizon (1 parameter).
//  - kPiecewiseConstant: `segments` values on uniform intervals; within a transcription step the value
//    of the interval that holds the step's midpoint is used (so with segments == steps, step k uses
//    value k). `segments` parameters.
//  - kCubicHermite: C1 piecewise-cubic Hermite segments on uniform nodes (seed eqs 77-78). The
//    parameters are, node by node, the value u_j and the rate du/dt at the node (physical units per
//    second). Non-periodic: segments + 1 nodes; periodic: `segments` nodes, the last node being the
//    first, so u and du/dt agree at t = 0 and t = tf. 2 x nodes parameters.
//
// Parameters are laid out channel by channel. Every control is linear in theta for a fixed tf, and
// the Hermite rate terms scale with the segment duration tf / segments, so
//     u_c(tau) = sum_i (a_i + b_i tf) theta_i
// where b_i is non-zero only for rate parameters. basis() returns these terms.

#include <string>
#include <vector>

#include "updraft/core/ocp.hpp"

namespace updraft {

enum class ControlKind { kConstant, kPiecewiseConstant, kCubicHermite };

// Parses "constant", "piecewise_constant", "cubic_hermite"; throws std::invalid_argument otherwise.
ControlKind parse_control_kind(const std::string& name);
std::string to_string(ControlKind kind);

struct ControlChannelSpec {
  ControlKind kind = ControlKind::kConstant;
  int segments = 1;       // >= 1
  bool periodic = false;  // kCubicHermite only
};

// The parameters a channel takes: 1 (constant), segments (piecewise constant), 2 per Hermite node
// (value and rate; segments nodes when periodic, else segments + 1).
int channel_parameter_count(const ControlChannelSpec& c);

// One term of a control's basis expansion: u += (a + b tf) theta[index].
struct BasisTerm {
  int index = 0;
  double a = 0.0;
  double b = 0.0;
};

class ControlParameterization {
 public:
  static constexpr int kMaxTermsPerChannel = 4;

  ControlParameterization() = default;
  // control_bounds and rate_bounds have one entry per channel; rate bounds apply to Hermite rates.
  ControlParameterization(std::vector<ControlChannelSpec> channels, Bounds control_bounds,
                          Bounds rate_bounds);

  int num_controls() const { return static_cast<int>(channels_.size()); }
  int num_parameters() const { return num_parameters_; }
  const std::vector<ControlChannelSpec>& channels() const { return channels_; }
  // Offset of channel c's parameters in theta.
  int offset(int channel) const { return offsets_[channel]; }
  // Box bounds on theta: values by the control bounds, Hermite rates by the rate bounds.
  const Bounds& parameter_bounds() const { return parameter_bounds_; }
  // The per-channel bounds the parameterization was built with (values; rates in units per
  // second). Every bound holds at every instant: see updraft/core/control_bounds.hpp.
  const Bounds& control_bounds() const { return control_bounds_; }
  const Bounds& rate_bounds() const { return rate_bounds_; }
  // Human-readable names "phi.value[3]", "phi.rate[3]", "CL.value[0]" given the control names.
  std::vector<std::string> parameter_names(const std::vector<std::string>& control_names) const;

  // Basis of channel c at normalized time tau in [0, 1]. `interval_hint` picks the interval for
  // piecewise-constant channels (the interval holding tau_mid of the current step); pass a negative
  // value to use the interval containing tau (tau = 1 belongs to the last interval).
  // Writes at most kMaxTermsPerChannel terms and returns how many.
  int basis(int channel, double tau, double tau_mid, BasisTerm* terms) const;

  // u(tau) for all channels; tau_mid as in basis().
  void evaluate(const ConstVectorRef& theta, double tf, double tau, double tau_mid,
                VectorRef u) const;
  // du/dtau... not needed; rates for output: du/dt at tau (zero for piecewise-constant channels).
  void evaluate_rate(const ConstVectorRef& theta, double tf, double tau, VectorRef udot) const;

  // Parameters that reproduce a constant control u (rates zero).
  Vector constant(const Vector& u) const;

  // Writes channel c's parameters into theta (size num_parameters()) for the sine
  //     u(tau) = mean + amplitude sin(2 pi cycles tau + phase_rad)
  // sampled as the channel represents it: kConstant takes the mean; kPiecewiseConstant the
  // value at each interval's midpoint; kCubicHermite the value at each node and its rate
  // du/dt = amplitude (2 pi cycles / tf) cos(.) in units per second, for the cycle time tf > 0.
  // The other channels' parameters are left as they are; nothing is clipped to the bounds.
  void set_sine(int channel, double mean, double amplitude, int cycles, double phase_rad, double tf,
                VectorRef theta) const;

 private:
  std::vector<ControlChannelSpec> channels_;
  std::vector<int> offsets_;
  int num_parameters_ = 0;
  Bounds parameter_bounds_;
  Bounds control_bounds_;
  Bounds rate_bounds_;
};

}  // namespace updraft
