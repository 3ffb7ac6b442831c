#pragma once
// The point-mass glider of ../shared/spec/MODELS.md section 2 and the closed-cycle soaring problem
// of section 4, as models for AutoDiffOcp.
//
// State x = [x, y, h, V, gamma, psi]: inertial position (m, h up), airspeed V (m/s), air-relative
// flight-path angle gamma (rad, positive climbing), air-relative heading psi (rad, from +x toward +y).
// Control u = [phi, CL]: bank angle (rad, positive turns toward increasing psi), lift coefficient.

#include <cmath>
#include <memory>
#include <type_traits>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/core/fast_math.hpp"
#include "updraft/problems/wind.hpp"

namespace updraft {

enum GliderState : int { kX = 0, kY = 1, kH = 2, kV = 3, kGamma = 4, kPsi = 5 };
enum GliderControl : int { kPhi = 0, kCL = 1 };

struct GliderParameters {
  double mass_kg = 1.55;
  double wing_area_m2 = 0.3406;
  double cd0 = 0.010;
  double lift_to_drag_max = 38.0;
  double air_density_kgpm3 = 1.225;
  double gravity_mps2 = 9.81;

  // Induced-drag factor k = 1 / (4 CD0 (L/D)max^2).
  double induced_drag_factor() const {
    return 1.0 / (4.0 * cd0 * lift_to_drag_max * lift_to_drag_max);
  }
  // Throws std::invalid_argument naming the first non-positive or non-finite field.
  void validate() const;
};

// xdot = f(t, x, u) of MODELS.md section 2 with the bank angle's cosine and sine given (callers
// that hold u fixed over several evaluations, as RK4 does, compute them once).
template <class T>
void glider_dynamics(const GliderParameters& g, const WindField& wind, const T& t,
                     const Eigen::Matrix<T, 6, 1>& x, const Eigen::Matrix<T, 2, 1>& u,
                     const T& cphi, const T& sphi, Eigen::Matrix<T, 6, 1>& xdot) {
  using std::cos;
  using std::sin;
  const T& V = x(kV);
  T cg, sg, cp, sp;
  const Eigen::Matrix<T, 3, 1> r = x.template head<3>();
  WindSample<T> w;
  if constexpr (std::is_same_v<T, double>) {
    // One sincos4 for the flight-path angle, the heading and the first two cosine thermals'
    // phases.
    const CosineThermal* thermal[2];
    double phase[2];
    wind.cosine_phases(r, thermal, phase);
    const double angle[4] = {x(kGamma), x(kPsi), phase[0], phase[1]};
    double s[4], c[4];
    sincos4(angle, s, c);
    cg = c[0], sg = s[0], cp = c[1], sp = s[1];
    w = wind.evaluate_with_phases(r, t, thermal, {c[2], c[3]}, {s[2], s[3]});
  } else {
    cg = cos(x(kGamma)), sg = sin(x(kGamma));
    cp = cos(x(kPsi)), sp = sin(x(kPsi));
    w = wind.evaluate<T>(r, t);
  }

  Eigen::Matrix<T, 3, 1> e;
  e << cg * cp, cg * sp, sg;
  const Eigen::Matrix<T, 3, 1> rdot = V * e + w.velocity;
  const Eigen::Matrix<T, 3, 1> wdot = w.jacobian * rdot + w.time_derivative;

  const double k = g.induced_drag_factor();
  const T qs = (0.5 * g.air_density_kgpm3 * g.wing_area_m2) * V * V;
  const T lift_over_m = qs * u(kCL) / g.mass_kg;
  const T drag_over_m = qs * (g.cd0 + k * u(kCL) * u(kCL)) / g.mass_kg;

  xdot.template head<3>() = rdot;
  xdot(kV) = -drag_over_m - g.gravity_mps2 * sg - wdot.dot(e);
  xdot(kGamma) = (lift_over_m * cphi - g.gravity_mps2 * cg + wdot(0) * sg * cp +
                  wdot(1) * sg * sp - wdot(2) * cg) /
                 V;
  xdot(kPsi) = (lift_over_m * sphi + wdot(0) * sp - wdot(1) * cp) / (V * cg);
}

// xdot = f(t, x, u) of MODELS.md section 2, for any scalar type T.
template <class T>
void glider_dynamics(const GliderParameters& g, const WindField& wind, const T& t,
                     const Eigen::Matrix<T, 6, 1>& x, const Eigen::Matrix<T, 2, 1>& u,
                     Eigen::Matrix<T, 6, 1>& xdot) {
  using std::cos;
  using std::sin;
  glider_dynamics<T>(g, wind, t, x, u, T(cos(u(kPhi))), T(sin(u(kPhi))), xdot);
}

// Specific air-relative energy E = g h + V^2 / 2 (J/kg) and its rate by the identity of MODELS.md
// section 2, Edot = -D V / m + g Wz - V (Wdot . e); for tests and diagnostics.
struct GliderEnergy {
  double energy;
  double rate_by_identity;
};
GliderEnergy glider_energy(const GliderParameters& g, const WindField& wind, double t,
                           const Eigen::Matrix<double, 6, 1>& x,
                           const Eigen::Matrix<double, 2, 1>& u);

enum class CycleObjective { kAltitudeGain, kClimbRate };

// The closed-cycle problem of MODELS.md section 4: minimize -(h(tf) - h(0)) (or its rate) subject to
// periodicity b = [x(tf) - x(0), y(tf) - y(0), V(tf) - V(0), gamma(tf) - gamma(0),
// psi(tf) - psi(0) - heading_change] = 0. Control periodicity is structural (periodic Hermite
// parameterization); the airspeed path bound is a state bound in OcpInfo.
struct ClosedCycleModel {
  static constexpr int kNx = 6;
  static constexpr int kNu = 2;
  static constexpr int kNp = 0;
  static constexpr int kNb = 5;
  static constexpr int kNc = 0;

  GliderParameters glider;
  WindField wind;
  double heading_change_rad = 0.0;
  CycleObjective objective = CycleObjective::kAltitudeGain;

  template <class T>
  void dynamics(const T& t, const Vec<T, 6>& x, const Vec<T, 2>& u, const Vec<T, 0>& /*p*/,
                Vec<T, 6>& xdot) const {
    glider_dynamics<T>(glider, wind, t, x, u, xdot);
  }

  template <class T>
  T boundary_cost(const BoundaryPoint<T, ClosedCycleModel>& z) const {
    const T gain = z.xf(kH) - z.x0(kH);
    if (objective == CycleObjective::kClimbRate) return -gain / z.tf;
    return -gain;
  }

  template <class T>
  void boundary_constraints(const BoundaryPoint<T, ClosedCycleModel>& z, Vec<T, 5>& b) const {
    b(0) = z.xf(kX) - z.x0(kX);
    b(1) = z.xf(kY) - z.x0(kY);
    b(2) = z.xf(kV) - z.x0(kV);
    b(3) = z.xf(kGamma) - z.x0(kGamma);
    b(4) = z.xf(kPsi) - z.x0(kPsi) - heading_change_rad;
  }

  template <class T>
  void path_constraints(const T&, const Vec<T, 6>&, const Vec<T, 2>&, const Vec<T, 0>&,
                        Vec<T, 0>&) const {}
};

// f and its Jacobian with respect to z = [t, x, u] (6 x 9), analytically: the wind and its
// derivatives up to second order in (r, t) come from one forward-mode pass of the wind model over
// (x, y, h, t); everything else is differentiated by hand. Equal to the automatic-differentiation
// Jacobian to rounding (tested) and several times faster.
void glider_dynamics_jacobian(const GliderParameters& g, const WindField& wind, double t,
                              const Eigen::Matrix<double, 6, 1>& x,
                              const Eigen::Matrix<double, 2, 1>& u,
                              Eigen::Ref<Eigen::Matrix<double, 6, 1>> xdot,
                              Eigen::Ref<Eigen::Matrix<double, 6, 9>> jacobian);

// The glider dynamics at one point with exact first AND second derivatives, analytically.
//
// evaluate() computes f, its Jacobian with respect to z = [t, x, y, h, V, gamma, psi, phi, CL]
// (6 x 9) and caches what hessian() needs; hessian(mu) then returns the Hessian of mu' f with
// respect to z (9 x 9, symmetric) for any weights mu, so a caller that learns mu only later (the
// RK4 second-order adjoint) pays for the point once. The wind W, dW/dr and their derivatives in r
// up to second order (i.e. W up to third order) come from one HyperDual<3> pass of the wind model
// (exact, the models' own analytic Jacobians differentiated forward); everything else is
// differentiated by hand (the derivation is in glider.cpp). The cosine thermal with exp(f rg^2)
// decay, the wind gradient (both exact or smoothed) and uniform wind have hand-derived fast paths
// (tested equal to the HyperDual pass); other components use the HyperDual pass.
//
// Precondition: a steady wind field. Every component of wind.hpp is steady (dW/dt = 0, a
// compile-time check in glider.cpp fails when a new component type is added), so f does not
// depend on t and the t row / column of the Jacobian and Hessian are exactly zero. V != 0 and
// cos(gamma) != 0 (the model's own singularities). Units: SI, radians. No allocation.
class GliderPointDerivatives {
 public:
  using Vec3 = Eigen::Vector3d;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat69 = Eigen::Matrix<double, 6, 9>;
  using Mat99 = Eigen::Matrix<double, 9, 9>;
  using Mat88 = Eigen::Matrix<double, 8, 8>;

  void evaluate(const GliderParameters& g, const WindField& wind,
                const Eigen::Matrix<double, 6, 1>& x, const Eigen::Matrix<double, 2, 1>& u);
  // The same with cos(phi) and sin(phi) given (RK4 holds u over its four stage points).
  void evaluate(const GliderParameters& g, const WindField& wind,
                const Eigen::Matrix<double, 6, 1>& x, const Eigen::Matrix<double, 2, 1>& u,
                double cos_bank, double sin_bank);
  const Vec6& xdot() const { return xdot_; }
  const Mat69& jacobian() const { return jac_; }
  // Hessian of mu' f with respect to z (requires evaluate() first).
  void hessian(const Vec6& mu, Mat99& h) const;
  // The same without the (zero) row and column of t: variables [x, u]; h equals
  // hessian()'s bottom-right 8 x 8 block to the last bit.
  void hessian_xu(const Vec6& mu, Mat88& h) const;

 private:
  template <int kT>
  void hessian_impl(const Vec6& mu, Eigen::Matrix<double, 8 + kT, 8 + kT>& h) const;
  // Point and intermediates (see glider.cpp), like everything below left uninitialized until
  // evaluate(): a step's RK4 workspace holds up to kMaxStagePoints of these and touches only the
  // substeps' own, so a default-constructed point must not write its memory.
  double v_, cg_, sg_, cp_, sp_, cphi_, sphi_, cl_;
  double c0_, k_, cd0_, gr_;
  Vec3 e_, e_g_, e_p_, b_, rdot_, m_, je_, jeg_, jep_;
  // The wind model's analytic Jacobian J = dW/dr (in m = Wdot = J rdot) and, from the HyperDual
  // pass, the derivatives of W itself (in rdot): wg_ = dW/dr, w2_[k] = d2 W_k / dr2 (packed
  // upper triangle, 6), and of J: j1_[k][j][l] = d J_kj / dr_l, j2_[k][j] = d2 J_kj / dr2
  // (packed). Left uninitialized until evaluate() (no zeroing cost in the RK4 loops).
  Eigen::Matrix3d jw_, wg_;
  double w2_[3][6];
  double j1_[3][3][3];
  double j2_[3][3][6];
  Eigen::Matrix3d dm_r_;  // dm/dr
  Vec6 xdot_;
  Mat69 jac_;
};

// f, its Jacobian and the Hessian of mu' f with respect to z = [t, x, u] in one call (t unused:
// steady wind). Equal to the nested-AD Hessian of AutoDiffOcp to rounding (tested).
void glider_dynamics_hessian(const GliderParameters& g, const WindField& wind, double t,
                             const Eigen::Matrix<double, 6, 1>& x,
                             const Eigen::Matrix<double, 2, 1>& u,
                             const Eigen::Matrix<double, 6, 1>& mu,
                             Eigen::Ref<Eigen::Matrix<double, 6, 1>> xdot,
                             Eigen::Ref<Eigen::Matrix<double, 6, 9>> jacobian,
                             Eigen::Ref<Eigen::Matrix<double, 9, 9>> hessian);

// The closed-cycle OCP: AutoDiffOcp<ClosedCycleModel> with the analytic dynamics Jacobian and
// Hessian (GliderPointDerivatives; the boundary terms stay with automatic differentiation).
class ClosedCycleOcp : public AutoDiffOcp<ClosedCycleModel> {
 public:
  using AutoDiffOcp<ClosedCycleModel>::AutoDiffOcp;
  void dynamics_jacobian(double t, const ConstVectorRef& x, const ConstVectorRef& u,
                         const ConstVectorRef& p, VectorRef xdot,
                         MatrixRef jacobian) const override;
  void dynamics_hessian(double t, const ConstVectorRef& x, const ConstVectorRef& u,
                        const ConstVectorRef& p, const ConstVectorRef& mu,
                        MatrixRef hessian) const override;
};

// State and control names in the order of GliderState / GliderControl.
const std::vector<std::string>& glider_state_names();
const std::vector<std::string>& glider_control_names();

}  // namespace updraft
