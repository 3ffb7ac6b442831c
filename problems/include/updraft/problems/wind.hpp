#pragma once
// Wind models of ../shared/spec/MODELS.md section 3: a WindField is a sum of components (Allen
// thermal, cosine thermal, Zhao horizontal wind gradient, uniform wind).
//
// Units and frames: SI throughout. Positions r = (x, y, h) in metres in the inertial frame, x and y
// horizontal, h altitude UP; time t in seconds. W = (Wx, Wy, Wz) is the velocity of the air mass in
// the inertial frame (m/s), Wz > 0 is an updraft. jacobian(i, j) = dW_i / dr_j (1/s) and
// time_derivative = dW/dt (m/s^2, zero for every model here: all are steady). Directions chi are
// the direction the air moves TOWARD, in radians from +x toward +y.
//
// Every component is a template on the scalar type T (double, Jet<N>, Jet2<N>) and returns W and an
// ANALYTIC (hand-derived, computed in T) Jacobian, so that nested AD of W reproduces the Jacobian
// and second derivatives of the dynamics are consistent. Branches test value_of(.) only.
//
// Kinks and smoothing. smoothing_m = 0 is the exact model of MODELS.md. smoothing_m = w > 0
// replaces every kink (and the downdraft's jumps) by a C2 blend over a band of half-width w metres
// in the variable where the kink sits; outside the bands W and dW/dr equal the exact model (to
// rounding, ~1e-14).
// Blends (q(s) = (s + 1)^3 (3 - s) / 16 is the C2 quartic of smooth_positive_part in autodiff.hpp):
//  * distance to a thermal centre: for rho < w, r = w p(rho^2 / w^2) with
//    p(z) = 1 + (z - 1)/2 - (z - 1)^2/8 (matches value, slope, curvature of rho at rho = w and is a
//    polynomial in dx^2 + dy^2, hence smooth at the centre). 0 <= r - rho <= 3w/8. (MODELS.md
//    suggests sqrt(rho^2 + w^2); that form would perturb the model everywhere, this one only
//    inside.) Exact model at rho = 0: the Jacobian of r is taken as 0 (a subgradient of the cone).
//  * Allen |k1 r/r2 + k3|: smooth_abs with band k1 w / r2 in its argument (= w metres in r). Note
//    that with k2 > 1, |u|^k2 is already C1 (C2 if k2 > 2); the blend is applied anyway.
//  * Allen max(ws, 0): smooth_positive_part with band w / r2 in ws units (ws is dimensionless,
//    its slope d ws / d(r/r2) is O(0.1..1); for Table 2-8 the zero crossing is at r ~ 57.6 m with
//    slope ~0.17, so the band spans ~ w / 0.17 metres in r). Shift of Wz <= (w_peak - we) 3w/(16
//    r2).
//  * Allen downdraft windows (r1 < r < r2, 0.5 < h/hi < 0.9): C2 quintic smoothstep over +-w metres
//    at each edge (these are jumps in value, not just kinks, at r1 and at h = 0.9 hi).
//  * cosine-thermal cut-off at rg^2 = 3 rT^2: cos(3 pi / 2) = 0, so the value is continuous but the
//    slope jumps (dT/drg = WT pi sqrt(3)/rT exp(3 f rT^2) just inside, 0 outside). Near the cut
//    the factor cos(.) equals min(cos(.), 0), smoothed as -smooth_positive_part(-cos, b) with
//    b = w pi sqrt(3) / rT (= w metres in rg). Shift of Wz <= WT exp(3 f rT^2) 3b/16.
//    For decay_form kDistance, exp(f rg) has a cone at the centre: rg is blended as r above.
//  * gradient clamps at h_min, h_max: w(h) = w_min + P(smooth_clamp(h - h_min, 0, D, w)) with
//    P the exact quadratic profile, D = h_max - h_min (needs w <= D/2). Shift of w(h) <=
//    |wg| max(A, 2 - A) 3w/16.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "updraft/core/autodiff.hpp"

namespace updraft {

template <class T>
struct WindSample {
  Eigen::Matrix<T, 3, 1> velocity;         // W (m/s), inertial frame, (x, y, h) with h up
  Eigen::Matrix<T, 3, 3> jacobian;         // dW/dr, jacobian(i, j) = dW_i / dr_j (1/s)
  Eigen::Matrix<T, 3, 1> time_derivative;  // dW/dt (m/s^2); zero for the steady models here
};

namespace wind_detail {

template <class T>
T zero_like(const T& x) {
  return x * 0.0;
}
template <class T>
T constant_like(const T& x, double c) {
  return x * 0.0 + c;
}

// d/da smooth_positive_part(a, w).
template <class T>
T smooth_positive_part_slope(const T& a, double w) {
  const double av = value_of(a);
  if (w <= 0.0) return constant_like(a, av > 0.0 ? 1.0 : 0.0);
  if (av >= w) return constant_like(a, 1.0);
  if (av <= -w) return zero_like(a);
  const T s = a / w;
  const T sp1 = s + 1.0;
  return 0.25 * sp1 * sp1 * (2.0 - s);
}

// d/da smooth_abs(a, w).
template <class T>
T smooth_abs_slope(const T& a, double w) {
  return smooth_positive_part_slope(a, w) - smooth_positive_part_slope(T(-a), w);
}

// Heaviside step H(a) (H(0) = 0); for w > 0 the C2 quintic smoothstep over -w < a < w.
template <class T>
struct Step {
  T value;
  T slope;
};
template <class T>
Step<T> step(const T& a, double w) {
  const double av = value_of(a);
  if (w <= 0.0 || av >= w || av <= -w) {
    return {constant_like(a, av > 0.0 ? 1.0 : 0.0), zero_like(a)};
  }
  const T s = 0.5 * (a / w + 1.0);
  const T one_minus = 1.0 - s;
  return {s * s * s * (10.0 - 15.0 * s + 6.0 * s * s),
          (30.0 / (2.0 * w)) * s * s * one_minus * one_minus};
}

// Distance r(q) from a squared distance q, with its slope dr/dq; C2 blend inside q < w^2 (see the
// header comment). Exact model at q = 0: r = 0 and dr/dq = 0 (the caller multiplies by dq/dx = 0).
template <class T>
struct Radial {
  T r;
  T dr_dq;
};
template <class T>
Radial<T> radial(const T& q, double w) {
  using std::sqrt;
  const double qv = value_of(q);
  if (w > 0.0 && qv < w * w) {
    const T z = q / (w * w) - 1.0;
    return {w * (1.0 + 0.5 * z - 0.125 * z * z), (0.5 - 0.25 * z) / w};
  }
  if (qv > 0.0) {
    const T r = sqrt(q);
    return {r, 0.5 / r};
  }
  return {zero_like(q), zero_like(q)};
}

inline std::string format_value(double v) {
  std::ostringstream s;
  s << std::setprecision(10) << v;
  return s.str();
}

[[noreturn]] inline void fail(const char* type, const char* field, const std::string& requirement,
                              double value) {
  throw std::invalid_argument(std::string(type) + ": " + field + " must be " + requirement +
                              ", got " + format_value(value));
}

inline void require_finite(const char* type, const char* field, double v) {
  if (!std::isfinite(v)) fail(type, field, "finite", v);
}
inline void require_positive(const char* type, const char* field, double v) {
  require_finite(type, field, v);
  if (!(v > 0.0)) fail(type, field, "> 0", v);
}
inline void require_non_negative(const char* type, const char* field, double v) {
  require_finite(type, field, v);
  if (!(v >= 0.0)) fail(type, field, ">= 0", v);
}

}  // namespace wind_detail

enum class CosineDecay {
  kDistanceSquared,
  kDistance
};  // exp(f rg^2) (paper 3) or exp(f rg) (paper 1)

// Allen thermal (paper 2, eqs 98-101), Table 2-8 defaults. With r the horizontal distance to the
// centre (x_center_m, y_center_m):
//   ws = max(1 / (1 + |k1 r/r2 + k3|^k2) + k4 r/r2 + wD, 0),  Wz = (w_peak - we) ws + we.
// Downdraft (eqs 99-100, off by default): wD = w1(r) g(h) with w1 = -pi/6 sin(pi r/r2) for
// r1 < r < r2 and g = 2.5 (h/hi - 0.5) for 0.5 < h/hi < 0.9 (0 elsewhere). The seed does not give
// r1: our choice is r1 = downdraft_inner_ratio r2 with default ratio 0.36 (between the thermal core
// and the outer radius; a user-settable parameter, not a value from the seed).
struct AllenThermal {
  static constexpr const char* kTypeName = "allen_thermal";
  double x_center_m = 0.0;
  double y_center_m = 0.0;
  double peak_mps = 1.55;        // w_peak
  double outer_radius_m = 41.2;  // r2, >= kMinThermalRadiusM (1 m)
  double k1 = 1.93;              // must be > 0
  double k2 = 2.63;              // must be >= 1 (finite slope of |.|^k2)
  double k3 = -0.015;
  double k4 = -0.050;
  double environmental_sink_mps = -0.10;  // we, must be < peak_mps
  bool downdraft = false;
  double thermal_height_m = 0.0;        // hi, must be > 0 when downdraft is on
  double downdraft_inner_ratio = 0.36;  // r1 / r2 in [0, 1), our choice (see above)
  double smoothing_m = 0.0;             // 0 = exact model

  template <class T>
  void accumulate(const Eigen::Matrix<T, 3, 1>& r, const T& t, WindSample<T>& out) const;
  void validate() const;
};

// Cosine thermal (paper 3, eqs 165-166; paper 1, eq 15), Table 3-6 defaults:
//   rg^2 = (e (x - xT))^2 + ((y - yT)/e)^2,
//   T = WT cos(pi rg^2 / (2 rT^2)) D  if rg^2 <= 3 rT^2 else 0,  Wz = T + wd,
// with D = exp(f rg^2) (kDistanceSquared, f in 1/m^2) or exp(f rg) (kDistance, f in 1/m).
struct CosineThermal {
  static constexpr const char* kTypeName = "cosine_thermal";
  double x_center_m = 0.0;
  double y_center_m = 0.0;
  double radius_m = 30.0;              // rT, >= kMinThermalRadiusM (1 m)
  double strength_mps = 2.0;           // WT
  double surrounding_sink_mps = -0.1;  // wd (negative = sink)
  double ellipticity = 1.0;            // e
  double decay = -0.0015;              // f, must be <= 0
  CosineDecay decay_form = CosineDecay::kDistanceSquared;
  double smoothing_m = 0.0;  // 0 = exact model; must be < radius_m / (pi sqrt(3))

  template <class T>
  void accumulate(const Eigen::Matrix<T, 3, 1>& r, const T& t, WindSample<T>& out) const;
  // The cosine's argument pi rg^2 / (2 rT^2) at r (rad).
  template <class T>
  T phase(const Eigen::Matrix<T, 3, 1>& r) const {
    const double kq = std::numbers::pi / (2.0 * radius_m * radius_m);
    const T ex = ellipticity * (r(0) - x_center_m);
    const T ey = (r(1) - y_center_m) / ellipticity;
    return kq * (ex * ex + ey * ey);
  }
  // accumulate() with cos and sin of phase(r) given (callers that compute them together with
  // other angles).
  template <class T>
  void accumulate_with_phase(const Eigen::Matrix<T, 3, 1>& r, const T& cos_phase,
                             const T& sin_phase, WindSample<T>& out) const;
  void validate() const;
};

// Zhao horizontal wind gradient (paper 2, eq 102; w_min outside the bracket), Table 2-11 defaults:
//   wg = (w_max - w_min)/(h_max - h_min),
//   w(h) = wg [A (h - h_min) + (1 - A)/(h_max - h_min) (h - h_min)^2] + w_min on [h_min, h_max],
//   w_min below, w_max above;  W = w(h) (cos chi, sin chi, 0).
// At h = h_max the bracket is wg (h_max - h_min), so w(h_max) = w_max for EVERY A (continuous);
// the slopes are wg A at h_min and wg (2 - A) at h_max, so the clamps are kinks unless A = 0 (at
// h_min) or A = 2 (at h_max).
struct WindGradient {
  static constexpr const char* kTypeName = "wind_gradient";
  double h_min_m = 40.0;
  double h_max_m = 70.0;
  double w_min_mps = 4.0;
  double w_max_mps = 9.0;
  double shape = 1.0;                       // A in [0, 2]
  double direction_rad = std::numbers::pi;  // chi; default: air moves toward -x
  double smoothing_m = 0.0;                 // 0 = exact model; must be <= (h_max - h_min) / 2

  template <class T>
  void accumulate(const Eigen::Matrix<T, 3, 1>& r, const T& t, WindSample<T>& out) const {
    accumulate_toward(r, t, std::cos(direction_rad), std::sin(direction_rad), out);
  }
  // The same with cos(chi) and sin(chi) given (WindField computes them once).
  template <class T>
  void accumulate_toward(const Eigen::Matrix<T, 3, 1>& r, const T& t, double cos_chi,
                         double sin_chi, WindSample<T>& out) const;
  void validate() const;
};

// Uniform wind (paper 1, eq 14): W = Vw (cos chi, sin chi, 0).
struct UniformWind {
  static constexpr const char* kTypeName = "uniform_wind";
  double speed_mps = 0.0;  // Vw >= 0
  double direction_rad = 0.0;

  template <class T>
  void accumulate(const Eigen::Matrix<T, 3, 1>& r, const T& t, WindSample<T>& out) const {
    accumulate_toward(r, t, std::cos(direction_rad), std::sin(direction_rad), out);
  }
  // The same with cos(chi) and sin(chi) given (WindField computes them once).
  template <class T>
  void accumulate_toward(const Eigen::Matrix<T, 3, 1>& r, const T& t, double cos_chi,
                         double sin_chi, WindSample<T>& out) const;
  void validate() const;
};

using WindComponent = std::variant<AllenThermal, CosineThermal, WindGradient, UniformWind>;

// A sum of components. Copyable; concurrent evaluate() on an unmodified field is thread-safe.
class WindField {
 public:
  WindField() = default;
  explicit WindField(std::vector<WindComponent> components) : components_(std::move(components)) {
    for (const WindComponent& c : components_) directions_.push_back(direction_of(c));
  }
  void add(WindComponent c) {
    directions_.push_back(direction_of(c));
    components_.push_back(std::move(c));
  }
  const std::vector<WindComponent>& components() const { return components_; }
  bool empty() const { return components_.empty(); }
  // cos and sin of component i's direction_rad ({1, 0} for a component without a direction),
  // computed once when the component was added.
  const std::array<double, 2>& direction(std::size_t i) const { return directions_[i]; }

  // The first (up to) two cosine thermals with exp(f rg^2) decay and their phases at r (m), for
  // callers that compute the phases' cosines and sines together with their own angles (the
  // glider model's four-lane sincos); unused entries are nullptr and 0. Returns how many.
  int cosine_phases(const Eigen::Vector3d& r, const CosineThermal* (&thermal)[2],
                    double (&phase)[2]) const {
    int n = 0;
    thermal[0] = thermal[1] = nullptr;
    phase[0] = phase[1] = 0.0;
    for (const WindComponent& c : components_) {
      const auto* ct = std::get_if<CosineThermal>(&c);
      if (n < 2 && ct && ct->decay_form == CosineDecay::kDistanceSquared) {
        phase[n] = ct->phase(r);
        thermal[n++] = ct;
      }
    }
    return n;
  }
  // evaluate<double> with the cosines and sines of those thermals' phases given.
  WindSample<double> evaluate_with_phases(const Eigen::Vector3d& r, double t,
                                          const CosineThermal* const (&thermal)[2],
                                          const double (&cos_phase)[2],
                                          const double (&sin_phase)[2]) const {
    WindSample<double> out;
    out.velocity.setZero();
    out.jacobian.setZero();
    out.time_derivative.setZero();
    for (std::size_t i = 0; i < components_.size(); ++i) {
      if (const auto* ct = std::get_if<CosineThermal>(&components_[i]);
          ct && (ct == thermal[0] || ct == thermal[1])) {
        const int n = ct == thermal[0] ? 0 : 1;
        ct->accumulate_with_phase<double>(r, cos_phase[n], sin_phase[n], out);
        continue;
      }
      accumulate_component(i, r, t, out);
    }
    return out;
  }

  // The sum of all components at position r (m) and time t (s); zero wind if empty.
  template <class T>
  WindSample<T> evaluate(const Eigen::Matrix<T, 3, 1>& r, const T& t) const {
    WindSample<T> out;
    const T zero = wind_detail::zero_like(r(0));
    out.velocity.setConstant(zero);
    out.jacobian.setConstant(zero);
    out.time_derivative.setConstant(zero);
    for (std::size_t i = 0; i < components_.size(); ++i) accumulate_component(i, r, t, out);
    return out;
  }

  // Throws std::invalid_argument "wind component i (type): field must be ..., got v".
  void validate() const {
    for (std::size_t i = 0; i < components_.size(); ++i) {
      std::visit(
          [&](const auto& m) {
            try {
              m.validate();
            } catch (const std::invalid_argument& e) {
              const std::string type = std::decay_t<decltype(m)>::kTypeName;
              std::string what = e.what();
              if (what.rfind(type + ": ", 0) == 0) what = what.substr(type.size() + 2);
              throw std::invalid_argument("wind component " + std::to_string(i) + " (" + type +
                                          "): " + what);
            }
          },
          components_[i]);
    }
  }

 private:
  template <class T>
  void accumulate_component(std::size_t i, const Eigen::Matrix<T, 3, 1>& r, const T& t,
                            WindSample<T>& out) const {
    std::visit(
        [&](const auto& m) {
          if constexpr (requires { m.direction_rad; }) {
            m.template accumulate_toward<T>(r, t, directions_[i][0], directions_[i][1], out);
          } else {
            m.template accumulate<T>(r, t, out);
          }
        },
        components_[i]);
  }
  static std::array<double, 2> direction_of(const WindComponent& c) {
    return std::visit(
        [](const auto& m) -> std::array<double, 2> {
          if constexpr (requires { m.direction_rad; }) {
            return {std::cos(m.direction_rad), std::sin(m.direction_rad)};
          } else {
            return {1.0, 0.0};
          }
        },
        c);
  }
  std::vector<WindComponent> components_;
  std::vector<std::array<double, 2>> directions_;  // parallel to components_
};

// A copy of `wind` with every component's smoothing_m set to smoothing_m (m; the blends of the
// header comment, 0 = the exact model). Call validate() on the result: a blend must fit its
// component (e.g. a cosine thermal needs smoothing_m < radius_m / (pi sqrt(3))).
inline WindField with_smoothing(const WindField& wind, double smoothing_m) {
  std::vector<WindComponent> components = wind.components();
  for (WindComponent& c : components) {
    std::visit(
        [&](auto& m) {
          if constexpr (requires { m.smoothing_m; }) m.smoothing_m = smoothing_m;
        },
        c);
  }
  return WindField(std::move(components));
}

// ---------------------------------------------------------------------------------------------
// Implementation.

template <class T>
void AllenThermal::accumulate(const Eigen::Matrix<T, 3, 1>& r, const T& /*t*/,
                              WindSample<T>& out) const {
  using std::cos;
  using std::exp;
  using std::log;
  using std::sin;
  using wind_detail::zero_like;
  const double w = smoothing_m;
  const double r2 = outer_radius_m;
  const T dx = r(0) - x_center_m;
  const T dy = r(1) - y_center_m;
  const wind_detail::Radial<T> rad = wind_detail::radial(T(dx * dx + dy * dy), w);
  const T rho = rad.r / r2;

  // Core profile 1 / (1 + |u|^k2) + k4 r/r2, u = k1 r/r2 + k3.
  const T u = k1 * rho + k3;
  const double band_u = k1 * w / r2;
  const T au = smooth_abs(u, band_u);
  const T dau_du = wind_detail::smooth_abs_slope(u, band_u);
  T p = zero_like(au);
  T dp_dau = wind_detail::constant_like(au, k2 == 1.0 ? 1.0 : 0.0);
  if (value_of(au) > 0.0) {
    // au^k2 as exp(k2 log au): Eigen's pow(AutoDiffScalar, double) does not compile for Jet2.
    p = exp(k2 * log(au));
    dp_dau = k2 * p / au;
  }
  const T denom = 1.0 + p;
  T ws = 1.0 / denom + k4 * rho;
  T dws_dr = -(dp_dau * dau_du * (k1 / r2)) / (denom * denom) + k4 / r2;
  T dws_dh = zero_like(ws);

  if (downdraft) {
    const double pi = std::numbers::pi;
    const double hi = thermal_height_m;
    const wind_detail::Step<T> in_r1 = wind_detail::step(T(rad.r - downdraft_inner_ratio * r2), w);
    const wind_detail::Step<T> out_r2 = wind_detail::step(T(rad.r - r2), w);
    const T win_r = in_r1.value * (1.0 - out_r2.value);
    const T dwin_r = in_r1.slope * (1.0 - out_r2.value) - in_r1.value * out_r2.slope;
    const T sr = sin(pi * rho);
    const T w1 = (-pi / 6.0) * sr * win_r;
    const T dw1_dr = (-pi / 6.0) * ((pi / r2) * cos(pi * rho) * win_r + sr * dwin_r);
    const T& h = r(2);
    const wind_detail::Step<T> in_h = wind_detail::step(T(h - 0.5 * hi), w);
    const wind_detail::Step<T> out_h = wind_detail::step(T(h - 0.9 * hi), w);
    const T win_h = in_h.value * (1.0 - out_h.value);
    const T dwin_h = in_h.slope * (1.0 - out_h.value) - in_h.value * out_h.slope;
    const T lin = 2.5 * (h / hi - 0.5);
    const T g = lin * win_h;
    const T dg_dh = (2.5 / hi) * win_h + lin * dwin_h;
    ws = ws + w1 * g;
    dws_dr = dws_dr + dw1_dr * g;
    dws_dh = dws_dh + w1 * dg_dh;
  }

  const double band_ws = w / r2;
  const T slope = wind_detail::smooth_positive_part_slope(ws, band_ws);
  const T ws_clipped = smooth_positive_part(ws, band_ws);
  const double scale = peak_mps - environmental_sink_mps;
  out.velocity(2) += scale * ws_clipped + environmental_sink_mps;
  const T dwz_dq = scale * slope * dws_dr * rad.dr_dq;
  out.jacobian(2, 0) += 2.0 * dwz_dq * dx;
  out.jacobian(2, 1) += 2.0 * dwz_dq * dy;
  out.jacobian(2, 2) += scale * slope * dws_dh;
}

template <class T>
void CosineThermal::accumulate(const Eigen::Matrix<T, 3, 1>& r, const T& /*t*/,
                               WindSample<T>& out) const {
  using std::cos;
  using std::sin;
  const T p = phase<T>(r);
  if (value_of(p) < 2.0 * std::numbers::pi) {  // rg^2 < 4 rT^2: inside the cut-off band's end
    accumulate_with_phase<T>(r, cos(p), sin(p), out);
  } else {
    const T zero = wind_detail::zero_like(p);  // outside: the trigonometry is unused
    accumulate_with_phase<T>(r, zero, zero, out);
  }
}

template <class T>
void CosineThermal::accumulate_with_phase(const Eigen::Matrix<T, 3, 1>& r, const T& cos_phase,
                                          const T& sin_phase, WindSample<T>& out) const {
  using std::exp;
  using wind_detail::zero_like;
  const double e = ellipticity;
  const double rt2 = radius_m * radius_m;
  const double kq = std::numbers::pi / (2.0 * rt2);
  const T ex = e * (r(0) - x_center_m);
  const T ey = (r(1) - y_center_m) / e;
  const T q = ex * ex + ey * ey;  // rg^2
  const T dq_dx = 2.0 * e * ex;
  const T dq_dy = (2.0 / e) * ey;
  const double qv = value_of(q);

  // Angular factor g(q) = cos(kq q) with the cut-off at q = 3 rT^2.
  T g = zero_like(q);
  T dg_dq = zero_like(q);
  if (qv < 2.0 * rt2) {
    g = cos_phase;
    dg_dq = -kq * sin_phase;
  } else if (qv < 4.0 * rt2) {
    // Here cos(.) <= 0 up to the cut, so the exact factor is min(cos(.), 0) = -max(-cos(.), 0).
    const double band_c = smoothing_m * std::numbers::pi * std::sqrt(3.0) / radius_m;
    const T c = cos_phase;
    g = -smooth_positive_part(T(-c), band_c);
    dg_dq = wind_detail::smooth_positive_part_slope(T(-c), band_c) * (-kq * sin_phase);
  }

  T d, dd_dq;
  if (decay_form == CosineDecay::kDistanceSquared) {
    d = exp(decay * q);
    dd_dq = decay * d;
  } else {
    const wind_detail::Radial<T> rad = wind_detail::radial(q, smoothing_m);
    d = exp(decay * rad.r);
    dd_dq = decay * d * rad.dr_dq;
  }
  out.velocity(2) += strength_mps * g * d + surrounding_sink_mps;
  const T dwz_dq = strength_mps * (dg_dq * d + g * dd_dq);
  out.jacobian(2, 0) += dwz_dq * dq_dx;
  out.jacobian(2, 1) += dwz_dq * dq_dy;
}

template <class T>
void WindGradient::accumulate_toward(const Eigen::Matrix<T, 3, 1>& r, const T& /*t*/,
                                     double cx, double cy, WindSample<T>& out) const {
  using wind_detail::constant_like;
  const double span = h_max_m - h_min_m;
  const double wg = (w_max_mps - w_min_mps) / span;
  const T s = r(2) - h_min_m;
  const double sv = value_of(s);
  T sc, dsc_ds;
  if (smoothing_m > 0.0) {
    sc = smooth_clamp(s, 0.0, span, smoothing_m);
    dsc_ds = wind_detail::smooth_positive_part_slope(s, smoothing_m) -
             wind_detail::smooth_positive_part_slope(T(s - span), smoothing_m);
  } else if (sv <= 0.0) {
    sc = constant_like(s, 0.0);
    dsc_ds = constant_like(s, 0.0);
  } else if (sv >= span) {
    sc = constant_like(s, span);
    dsc_ds = constant_like(s, 0.0);
  } else {
    sc = s;
    dsc_ds = constant_like(s, 1.0);
  }
  const double a = shape;
  const T speed = wg * (a * sc + ((1.0 - a) / span) * sc * sc) + w_min_mps;
  const T dspeed_dh = wg * (a + (2.0 * (1.0 - a) / span) * sc) * dsc_ds;
  out.velocity(0) += cx * speed;
  out.velocity(1) += cy * speed;
  out.jacobian(0, 2) += cx * dspeed_dh;
  out.jacobian(1, 2) += cy * dspeed_dh;
}

template <class T>
void UniformWind::accumulate_toward(const Eigen::Matrix<T, 3, 1>& /*r*/, const T& /*t*/,
                                    double cos_chi, double sin_chi, WindSample<T>& out) const {
  out.velocity(0) += speed_mps * cos_chi;
  out.velocity(1) += speed_mps * sin_chi;
}

// ---------------------------------------------------------------------------------------------
// Validation: throws std::invalid_argument "type: field must be ..., got value".
//
// Thermal radii (AllenThermal::outer_radius_m, CosineThermal::radius_m) are at least
// kMinThermalRadiusM: a thermal much narrower than the glider is outside the models' scope, and
// the wind's derivatives overflow below it (a radius of 1e-9 m made the penalized problem of the
// box solvers non-finite while the NLP backends converged on it).
inline constexpr double kMinThermalRadiusM = 1.0;

namespace wind_detail {
// A thermal's radius `field`: positive and at least kMinThermalRadiusM.
inline void require_thermal_radius(const char* type, const char* field, double radius_m) {
  require_positive(type, field, radius_m);
  if (!(radius_m >= kMinThermalRadiusM)) {
    fail(type, field, ">= " + format_value(kMinThermalRadiusM) + " m", radius_m);
  }
}
}  // namespace wind_detail

inline void AllenThermal::validate() const {
  using namespace wind_detail;
  const char* n = kTypeName;
  require_finite(n, "x_center_m", x_center_m);
  require_finite(n, "y_center_m", y_center_m);
  require_positive(n, "peak_mps", peak_mps);
  require_thermal_radius(n, "outer_radius_m", outer_radius_m);
  require_positive(n, "k1", k1);
  require_finite(n, "k2", k2);
  if (!(k2 >= 1.0)) fail(n, "k2", ">= 1", k2);
  require_finite(n, "k3", k3);
  require_finite(n, "k4", k4);
  require_finite(n, "environmental_sink_mps", environmental_sink_mps);
  if (!(environmental_sink_mps < peak_mps)) {
    fail(n, "environmental_sink_mps", "< peak_mps (" + format_value(peak_mps) + ")",
         environmental_sink_mps);
  }
  require_non_negative(n, "smoothing_m", smoothing_m);
  if (downdraft) {
    require_positive(n, "thermal_height_m", thermal_height_m);
    require_finite(n, "downdraft_inner_ratio", downdraft_inner_ratio);
    if (!(downdraft_inner_ratio >= 0.0 && downdraft_inner_ratio < 1.0)) {
      fail(n, "downdraft_inner_ratio", "in [0, 1)", downdraft_inner_ratio);
    }
    const double max_w =
        std::min(0.5 * (1.0 - downdraft_inner_ratio) * outer_radius_m, 0.2 * thermal_height_m);
    if (!(smoothing_m <= max_w)) {
      fail(n, "smoothing_m", "<= " + format_value(max_w) + " with the downdraft on", smoothing_m);
    }
  }
}

inline void CosineThermal::validate() const {
  using namespace wind_detail;
  const char* n = kTypeName;
  require_finite(n, "x_center_m", x_center_m);
  require_finite(n, "y_center_m", y_center_m);
  require_thermal_radius(n, "radius_m", radius_m);
  require_positive(n, "strength_mps", strength_mps);
  require_finite(n, "surrounding_sink_mps", surrounding_sink_mps);
  require_positive(n, "ellipticity", ellipticity);
  require_finite(n, "decay", decay);
  if (!(decay <= 0.0)) fail(n, "decay", "<= 0", decay);
  if (decay_form != CosineDecay::kDistanceSquared && decay_form != CosineDecay::kDistance) {
    fail(n, "decay_form", "distance_squared or distance", static_cast<double>(decay_form));
  }
  require_non_negative(n, "smoothing_m", smoothing_m);
  const double max_w = radius_m / (std::numbers::pi * std::sqrt(3.0));
  if (!(smoothing_m < max_w)) fail(n, "smoothing_m", "< " + format_value(max_w), smoothing_m);
}

inline void WindGradient::validate() const {
  using namespace wind_detail;
  const char* n = kTypeName;
  require_finite(n, "h_min_m", h_min_m);
  require_finite(n, "h_max_m", h_max_m);
  if (!(h_max_m > h_min_m)) {
    fail(n, "h_max_m", "> h_min_m (" + format_value(h_min_m) + ")", h_max_m);
  }
  require_finite(n, "w_min_mps", w_min_mps);
  require_finite(n, "w_max_mps", w_max_mps);
  require_finite(n, "shape", shape);
  if (!(shape >= 0.0 && shape <= 2.0)) fail(n, "shape", "in [0, 2]", shape);
  require_finite(n, "direction_rad", direction_rad);
  require_non_negative(n, "smoothing_m", smoothing_m);
  const double max_w = 0.5 * (h_max_m - h_min_m);
  if (!(smoothing_m <= max_w)) fail(n, "smoothing_m", "<= " + format_value(max_w), smoothing_m);
}

inline void UniformWind::validate() const {
  using namespace wind_detail;
  const char* n = kTypeName;
  require_non_negative(n, "speed_mps", speed_mps);
  require_finite(n, "direction_rad", direction_rad);
}

}  // namespace updraft
