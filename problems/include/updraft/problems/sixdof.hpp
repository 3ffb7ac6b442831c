#pragma once
// The 12-state rigid-body glider of the seed's paper 1 (eqs 1-16) with the errata of
// ../shared/spec/MODELS.md section 6, as a model for AutoDiffOcp.
//
// Frames and units (SI, angles in radians):
//  * Inertial frame: x, y horizontal (the wind module's x, y), h altitude UP. The body kinematics
//    use the standard aerospace (north-east-down) convention, z_down = -h, so T_B/I of eq 1 maps
//    body components to (x, y, z_down) and hdot = -zdot_down.
//  * Euler angles (psi, theta, phi): 3-2-1 sequence; psi from +x toward +y.
//  * Body velocities (u, v, w): inertial velocity of the mass centre in body axes (x forward,
//    y right wing, z down). Body rates (p, q, r) in rad/s.
//  * Controls delta = (aileron, flap, elevator) in rad. Aileron > 0 rolls right (right wing
//    down); flap > 0 is a symmetric trailing-edge-down deflection of both wing flaps (more lift,
//    nose-down moment); elevator > 0 is trailing edge down (nose-down moment).
//
// Equations (errata applied):
//   (xdot, ydot, zdot_down) = T_B/I (u, v, w)                                         eq 2
//   (psidot, thetadot, phidot) = K_RM (p, q, r)                                         eq 3
//   (udot, vdot, wdot) = -omega x (u, v, w) + F / m + g (-s_theta, s_phi c_theta, c_phi c_theta)
//                                                                    eq 4 with gravity (erratum)
//   I omegadot = M - omega x (I omega)                                     eq 5 (sign erratum)
// Air data (eqs 10-13, beta erratum): the wind W (MODELS.md convention, Wz > 0 up) is rotated into
// body axes, W_b = T_B/I^T (Wx, Wy, -Wz) (eq 16), (u_r, v_r, w_r) = (u, v, w) - W_b,
//   V = |(u_r, v_r, w_r)|, alpha = atan2(w_r, u_r), beta = asin(v_r / V).
// Aerodynamics: the lumped-parameter model of eqs 6-9. Longitudinal forces either from a drag
// polar in wind axes (SixDofForceModel::kDragPolar, the default of SixDofAerodynamics) or, as the
// seed writes eqs 6-7, linear in body axes (kBodyAxisLinear; with_body_axis_forces linearizes
// the polar about trim; the static-soaring scenario's default):
//   CL = CL0 + CL_a alpha + CL_q qh + CL_f df + CL_e de,   CD = CD0 + k CL^2 + CD_f2 df^2,
//   CY = CY_b beta + CY_p ph + CY_r rh,
//   Cl = Cl_b beta + Cl_p ph + Cl_r rh + Cl_a da,
//   Cm = Cm0 + Cm_a alpha + Cm_q qh + Cm_f df + Cm_e de,
//   Cn = Cn_b beta + Cn_p ph + Cn_r rh + Cn_a da,
// with ph = p b / (2V), qh = q c / (2V), rh = r b / (2V) (the seed writes c/V for q and b/2 as
// the roll/yaw reference length; both are factors of 2 in the coefficient values). Forces
// (X, Z) = qbar S (-CD cos a + CL sin a, -CD sin a - CL cos a), Y = qbar S CY; moments
// qbar S (b Cl, c Cm, b Cn), qbar = rho V^2 / 2 (P V^2 of eq 13); with kBodyAxisLinear
// (X, Z) = qbar S (Cx, Cz) of SixDofBodyAxisForces. The coefficient set and its
// derivation for the Table 1-2 airframe are in docs/sixdof_aero.md. The linear model is meant for
// |alpha| below about 10 deg and small beta (no stall model).
//
// Wind: any WindField (the cosine thermal of eq 15 with distance decay, uniform wind of eq 14,
// ...), evaluated at the mass centre (x, y, h) and time t.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/problems/wind.hpp"

namespace updraft {

namespace sixdof {
enum State : int {
  kX = 0,
  kY = 1,
  kH = 2,
  kPsi = 3,
  kTheta = 4,
  kPhi = 5,
  kU = 6,
  kV = 7,
  kW = 8,
  kP = 9,
  kQ = 10,
  kR = 11
};
enum Control : int { kAileron = 0, kFlap = 1, kElevator = 2 };
inline constexpr int kNumStates = 12;
inline constexpr int kNumControls = 3;
}  // namespace sixdof

using SixDofState = Eigen::Matrix<double, 12, 1>;
using SixDofControl = Eigen::Matrix<double, 3, 1>;

// How the longitudinal forces X, Z are formed from the coefficients.
enum class SixDofForceModel {
  // CL and CD = CD0 + k CL^2 + CD_f2 df^2 in wind axes, rotated into body axes: the induced drag
  // of the lifting-line polar (leading-edge suction included).
  kDragPolar,
  // Eqs 6-7 as the seed writes them: body-axis coefficients linear in alpha, qh and the
  // deflections (SixDofBodyAxisForces). The drag due to lift is then the normal force tilted by
  // alpha, CD ~ CL^2 / CL_a (no leading-edge suction), whatever the coefficient values.
  kBodyAxisLinear,
};

// "drag_polar" or "body_axis_linear" (the scenario file's aerodynamics.force_model).
const char* sixdof_force_model_name(SixDofForceModel model);

// Body-axis force coefficients of eqs 6-7 (z down, per rad and per qh = q c / 2V):
//   X = qbar S (x_0 + x_alpha alpha + x_q qh + x_flap df + x_elevator de), Z likewise with z_.
// linearize_body_axis_forces derives them from a drag polar at a flight condition.
struct SixDofBodyAxisForces {
  double x_0 = 0.0;
  double x_alpha = 0.0;
  double x_q = 0.0;
  double x_flap = 0.0;
  double x_elevator = 0.0;
  double z_0 = 0.0;
  double z_alpha = 0.0;
  double z_q = 0.0;
  double z_flap = 0.0;
  double z_elevator = 0.0;
};

// One double field of a coefficient struct by name: the field name (coefficients.*member).
template <class Coefficients>
struct NamedCoefficient {
  const char* name;
  double Coefficients::*member;
};

// The body-axis force coefficients by name ("x_0", ..., "z_elevator"): summary.json's and
// validate()'s spelling ("aero.body_axis.x_0").
using SixDofBodyAxisCoefficient = NamedCoefficient<SixDofBodyAxisForces>;
// All 10 in declaration order.
const std::array<SixDofBodyAxisCoefficient, 10>& sixdof_body_axis_coefficients();

// Non-dimensional aerodynamic coefficients (per rad; rate derivatives per normalized rate ph, qh,
// rh). Defaults: the derived set of docs/sixdof_aero.md for the Table 1-2 airframe, statically
// stable (Cm_a < 0, Cn_b > 0, Cl_b < 0, Cl_p < 0) and trimmed with zero deflections at the seed's
// initial body velocities (u, w) = (12.6, -0.25) m/s.
struct SixDofAerodynamics {
  double lift_0 = 0.2768;          // CL0 (camber + wing incidence, set for trim; see docs)
  double lift_alpha = 2.697;       // CL_a: wing (Helmbold, AR 2.07) + v-tail after downwash
  double lift_q = 2.49;            // CL_q
  double lift_flap = 0.786;        // CL_f
  double lift_elevator = 0.201;    // CL_e
  double drag_0 = 0.0179;          // CD0: RG-15 profile + NACA 0009 tail + fuselage
  double drag_induced = 0.1711;    // k = 1 / (pi e AR), e = 0.90
  double drag_flap2 = 0.10;        // CD_f2, 1/rad^2
  double side_beta = -0.286;       // CY_b
  double side_p = 0.0;             // CY_p
  double side_r = 0.284;           // CY_r
  double roll_beta = -0.112;       // Cl_b (polyhedral, 8 deg effective)
  double roll_p = -0.402;          // Cl_p (roll damping)
  double roll_r = 0.080;           // Cl_r
  double roll_aileron = 0.275;     // Cl_a
  double pitch_0 = -0.00535;       // Cm0 (tail incidence for zero-deflection trim)
  double pitch_alpha = -0.2697;    // Cm_a = -CL_a * static margin 0.10
  double pitch_q = -1.59;          // Cm_q
  double pitch_flap = -0.381;      // Cm_f
  double pitch_elevator = -0.250;  // Cm_e
  double yaw_beta = 0.122;         // Cn_b (v-tail weathercock)
  double yaw_p = -0.0275;          // Cn_p
  double yaw_r = -0.175;           // Cn_r
  double yaw_aileron = -0.0123;    // Cn_a (adverse yaw)
  // Longitudinal forces: the polar above (default) or eqs 6-7's linear body-axis coefficients
  // `body_axis` (used only with kBodyAxisLinear; the lift_* and drag_* fields are then unused by
  // the dynamics).
  SixDofForceModel force_model = SixDofForceModel::kDragPolar;
  SixDofBodyAxisForces body_axis;

  // Throws std::invalid_argument naming the first non-finite coefficient (body_axis too, with
  // kBodyAxisLinear) or a violated stability sign (pitch_alpha < 0, yaw_beta > 0, roll_p < 0,
  // pitch_q < 0, yaw_r < 0, drag_0 > 0, drag_induced > 0; with kBodyAxisLinear also
  // body_axis.z_alpha < 0, i.e. lift rising with alpha).
  void validate() const;
};

// One coefficient of SixDofAerodynamics by name: the field name without the type ("drag_0"), as
// the static-soaring scenario file's [aerodynamics] keys and validate()'s messages ("aero.drag_0")
// spell it.
using SixDofCoefficient = NamedCoefficient<SixDofAerodynamics>;
// All 24 coefficients in declaration order.
const std::array<SixDofCoefficient, 24>& sixdof_aero_coefficients();

// Airframe of Table 1-2 (mass, inertia, span) with the wing area of Table 1-6.
struct SixDofParameters {
  double mass_kg = 0.9015148;
  double ixx_kgm2 = 0.074240596;
  double iyy_kgm2 = 0.039028809;
  double izz_kgm2 = 0.11019321;
  double span_m = 0.9144;
  double wing_area_m2 = 0.4044;
  double chord_m = 0.4044 / 0.9144;  // mean chord c = S / b
  double air_density_kgpm3 = 1.225;
  double gravity_mps2 = 9.81;
  double deflection_max_rad = 0.35;  // |delta_i| limit used by controllers (20 deg)
  SixDofAerodynamics aero;

  // Throws std::invalid_argument "sixdof: <field> must be ..., got <value>".
  void validate() const;
};

// Air-relative quantities at a state (diagnostics and controllers).
template <class T>
struct SixDofAirData {
  Eigen::Matrix<T, 3, 1> wind_inertial;  // W (x, y, h up), m/s
  Eigen::Matrix<T, 3, 1> wind_body;      // W_b, body axes, m/s
  T airspeed;                            // V, m/s
  T alpha;                               // rad
  T beta;                                // rad
};

namespace sixdof_detail {
template <class T>
T scalar_like(const T& x, double c) {
  return x * 0.0 + c;
}
// T_B/I of eq 1 (body -> x, y, z_down).
template <class T>
Eigen::Matrix<T, 3, 3> body_to_inertial(const T& psi, const T& theta, const T& phi) {
  using std::cos;
  using std::sin;
  const T cps = cos(psi), sps = sin(psi), cth = cos(theta), sth = sin(theta), cph = cos(phi),
          sph = sin(phi);
  Eigen::Matrix<T, 3, 3> m;
  m(0, 0) = cps * cth;
  m(0, 1) = sph * sth * cps - cph * sps;
  m(0, 2) = cph * sth * cps + sph * sps;
  m(1, 0) = sps * cth;
  m(1, 1) = cps * cph + sps * sth * sph;
  m(1, 2) = cph * sth * sps - sph * cps;
  m(2, 0) = -sth;
  m(2, 1) = sph * cth;
  m(2, 2) = cth * cph;
  return m;
}
}  // namespace sixdof_detail

// Euler-angle rates (psidot, thetadot, phidot) = K_RM (p, q, r), eq 3. Singular at theta = +-90
// deg.
template <class T>
Eigen::Matrix<T, 3, 1> sixdof_euler_rates(const Eigen::Matrix<T, 12, 1>& x) {
  using std::cos;
  using std::sin;
  const T cth = cos(x(sixdof::kTheta)), sth = sin(x(sixdof::kTheta));
  const T cph = cos(x(sixdof::kPhi)), sph = sin(x(sixdof::kPhi));
  const T& p = x(sixdof::kP);
  const T& q = x(sixdof::kQ);
  const T& r = x(sixdof::kR);
  const T qr = q * sph + r * cph;
  Eigen::Matrix<T, 3, 1> out;
  out(0) = qr / cth;
  out(1) = q * cph - r * sph;
  out(2) = p + sth * qr / cth;
  return out;
}

// Wind and air data at state x, time t (eqs 10-12, 16).
template <class T>
SixDofAirData<T> sixdof_air_data(const WindField& wind, const T& t,
                                 const Eigen::Matrix<T, 12, 1>& x) {
  using std::asin;
  using std::sqrt;
  SixDofAirData<T> a;
  const Eigen::Matrix<T, 3, 1> r = x.template head<3>();
  const WindSample<T> w = wind.evaluate<T>(r, t);
  a.wind_inertial = w.velocity;
  const Eigen::Matrix<T, 3, 3> tbi =
      sixdof_detail::body_to_inertial(x(sixdof::kPsi), x(sixdof::kTheta), x(sixdof::kPhi));
  Eigen::Matrix<T, 3, 1> w_ned;
  w_ned << w.velocity(0), w.velocity(1), -w.velocity(2);
  a.wind_body = tbi.transpose() * w_ned;
  const T ur = x(sixdof::kU) - a.wind_body(0);
  const T vr = x(sixdof::kV) - a.wind_body(1);
  const T wr = x(sixdof::kW) - a.wind_body(2);
  a.airspeed = sqrt(ur * ur + vr * vr + wr * wr);
  // alpha = atan2(w_r, u_r) through asin: Eigen's atan2 for AD scalars returns dynamic-size
  // derivatives (a heap allocation per call). Same value and derivatives.
  const T sa = wr / sqrt(ur * ur + wr * wr);
  if (value_of(ur) >= 0.0) {
    a.alpha = asin(sa);
  } else {
    a.alpha = (value_of(wr) >= 0.0 ? std::numbers::pi : -std::numbers::pi) - asin(sa);
  }
  a.beta = asin(T(vr / a.airspeed));
  return a;
}

namespace sixdof_detail {
// Body-axis force coefficients (Cx, Cz; z down) of the wind-axis drag polar at (alpha, qh, df, de).
template <class T>
void polar_force_coefficients(const SixDofAerodynamics& c, const T& alpha, const T& qh, const T& df,
                              const T& de, T& cx, T& cz) {
  using std::cos;
  using std::sin;
  const T cl =
      c.lift_0 + c.lift_alpha * alpha + c.lift_q * qh + c.lift_flap * df + c.lift_elevator * de;
  const T cd = c.drag_0 + c.drag_induced * cl * cl + c.drag_flap2 * df * df;
  const T ca = cos(alpha), sa = sin(alpha);
  cx = -cd * ca + cl * sa;
  cz = -cd * sa - cl * ca;
}
// (Cx, Cz) of the force model c.force_model.
template <class T>
void force_coefficients(const SixDofAerodynamics& c, const T& alpha, const T& qh, const T& df,
                        const T& de, T& cx, T& cz) {
  if (c.force_model == SixDofForceModel::kBodyAxisLinear) {
    const SixDofBodyAxisForces& b = c.body_axis;
    cx = b.x_0 + b.x_alpha * alpha + b.x_q * qh + b.x_flap * df + b.x_elevator * de;
    cz = b.z_0 + b.z_alpha * alpha + b.z_q * qh + b.z_flap * df + b.z_elevator * de;
    return;
  }
  polar_force_coefficients<T>(c, alpha, qh, df, de, cx, cz);
}
}  // namespace sixdof_detail

// xdot = f(t, x, delta) for any scalar type T. Precondition: airspeed > 0, |theta| < 90 deg.
template <class T>
void sixdof_dynamics(const SixDofParameters& g, const WindField& wind, const T& t,
                     const Eigen::Matrix<T, 12, 1>& x, const Eigen::Matrix<T, 3, 1>& delta,
                     Eigen::Matrix<T, 12, 1>& xdot) {
  using sixdof::kH, sixdof::kP, sixdof::kPhi, sixdof::kPsi, sixdof::kQ, sixdof::kR, sixdof::kTheta,
      sixdof::kU, sixdof::kV, sixdof::kW, sixdof::kX, sixdof::kY;
  using std::cos;
  using std::sin;
  const SixDofAerodynamics& c = g.aero;
  const Eigen::Matrix<T, 3, 3> tbi = sixdof_detail::body_to_inertial(x(kPsi), x(kTheta), x(kPhi));
  const Eigen::Matrix<T, 3, 1> vb = x.template segment<3>(kU);
  const Eigen::Matrix<T, 3, 1> om = x.template segment<3>(kP);

  // Kinematics, eqs 2-3.
  const Eigen::Matrix<T, 3, 1> rdot = tbi * vb;
  xdot(kX) = rdot(0);
  xdot(kY) = rdot(1);
  xdot(kH) = -rdot(2);
  xdot.template segment<3>(kPsi) = sixdof_euler_rates<T>(x);

  // Air data and aerodynamic coefficients, eqs 6-13.
  const SixDofAirData<T> ad = sixdof_air_data<T>(wind, t, x);
  const T& V = ad.airspeed;
  const T ph = om(0) * (g.span_m / 2.0) / V;
  const T qh = om(1) * (g.chord_m / 2.0) / V;
  const T rh = om(2) * (g.span_m / 2.0) / V;
  using sixdof::kAileron, sixdof::kElevator, sixdof::kFlap;
  const T& da = delta(kAileron);
  const T& df = delta(kFlap);
  const T& de = delta(kElevator);
  T cx, cz;
  sixdof_detail::force_coefficients<T>(c, ad.alpha, qh, df, de, cx, cz);
  const T cy = c.side_beta * ad.beta + c.side_p * ph + c.side_r * rh;
  const T croll = c.roll_beta * ad.beta + c.roll_p * ph + c.roll_r * rh + c.roll_aileron * da;
  const T cm = c.pitch_0 + c.pitch_alpha * ad.alpha + c.pitch_q * qh + c.pitch_flap * df +
               c.pitch_elevator * de;
  const T cn = c.yaw_beta * ad.beta + c.yaw_p * ph + c.yaw_r * rh + c.yaw_aileron * da;
  const T qs = (0.5 * g.air_density_kgpm3 * g.wing_area_m2) * V * V;
  const T fx = qs * cx, fy = qs * cy, fz = qs * cz;
  const T ml = qs * g.span_m * croll, mm = qs * g.chord_m * cm, mn = qs * g.span_m * cn;

  // Translational dynamics, eq 4 with gravity (erratum). Scalar arithmetic only: Eigen does not
  // mix nested AD scalars with double in vector expressions.
  const T cth = cos(x(kTheta)), sth = sin(x(kTheta)), cph = cos(x(kPhi)), sph = sin(x(kPhi));
  const T& u = vb(0);
  const T& v = vb(1);
  const T& w = vb(2);
  const T& p = om(0);
  const T& q = om(1);
  const T& r = om(2);
  const double gm = g.gravity_mps2, inv_m = 1.0 / g.mass_kg;
  xdot(kU) = r * v - q * w + fx * inv_m - gm * sth;
  xdot(kV) = p * w - r * u + fy * inv_m + gm * sph * cth;
  xdot(kW) = q * u - p * v + fz * inv_m + gm * cph * cth;

  // Rotational dynamics, eq 5 with the gyroscopic sign erratum: I omegadot = M - omega x (I omega)
  // (principal axes, I = diag(Ixx, Iyy, Izz)).
  const double ix = g.ixx_kgm2, iy = g.iyy_kgm2, iz = g.izz_kgm2;
  xdot(kP) = (ml - (iz - iy) * q * r) / ix;
  xdot(kQ) = (mm - (ix - iz) * r * p) / iy;
  xdot(kR) = (mn - (iy - ix) * p * q) / iz;
}

// The model for AutoDiffOcp: state x (12), control delta (3), no parameters. The OCP maximizes
// the final altitude h(tf) (boundary_cost = -h(tf)) with no boundary or path constraints; it is
// the interface through which solvers and the Taylor controller get f and its exact derivatives.
struct SixDofModel {
  static constexpr int kNx = 12;
  static constexpr int kNu = 3;
  static constexpr int kNp = 0;
  static constexpr int kNb = 0;
  static constexpr int kNc = 0;

  SixDofParameters glider;
  WindField wind;

  template <class T>
  void dynamics(const T& t, const Vec<T, 12>& x, const Vec<T, 3>& u, const Vec<T, 0>& /*p*/,
                Vec<T, 12>& xdot) const {
    sixdof_dynamics<T>(glider, wind, t, x, u, xdot);
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, SixDofModel>& z) const {
    return -z.xf(sixdof::kH);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, SixDofModel>&, Vec<T, 0>&) const {}
  template <class T>
  void path_constraints(const T&, const Vec<T, 12>&, const Vec<T, 3>&, const Vec<T, 0>&,
                        Vec<T, 0>&) const {}
};

using SixDofOcp = AutoDiffOcp<SixDofModel>;
// Instantiated once in sixdof.cpp (the second-order jets are expensive to compile).
extern template class AutoDiffOcp<SixDofModel>;

// The OCP (an AutoDiffOcp<SixDofModel>) over [0, tf] with the initial state fixed at x0,
// deflections bounded by deflection_max_rad. Throws std::invalid_argument for invalid parameters
// or wind.
std::unique_ptr<Ocp> make_sixdof_ocp(const SixDofParameters& glider, const WindField& wind,
                                     const SixDofState& x0, double tf);

// Steady wings-level glide in still air at a given airspeed: Newton on the steady-glide
// conditions udot = wdot = qdot = 0 (v = p = q = r = 0, phi = 0, aileron = 0, flap fixed) for the
// unknowns (alpha, gamma, elevator).
struct TrimOptions {
  double airspeed_mps = 12.6025;  // V (m/s), > 0; default |(12.6, -0.25)| of the seed's start
  double flap_rad = 0.0;          // fixed symmetric flap (rad)
  double tolerance = 1e-12;       // on the max-norm of the residual (m/s^2, rad/s^2), > 0
  int max_iterations = 50;        // > 0
  // Throws std::invalid_argument naming the field and its value.
  void validate() const;
};

struct TrimResult {
  SixDofState state;  // at x = y = 0, h = 0, psi = 0
  SixDofControl control;
  double alpha_rad = 0.0;
  double gamma_rad = 0.0;  // flight-path angle (negative = descending)
  double sink_rate_mps = 0.0;
  double lift_coefficient = 0.0;
  double lift_to_drag = 0.0;
  double residual = 0.0;  // max-norm of (udot, wdot, qdot) at the solution
  int iterations = 0;
};

// Throws std::runtime_error if Newton does not converge within max_iterations.
TrimResult trim_sixdof(const SixDofParameters& glider, const TrimOptions& options = {});

// Eqs 6-7's body-axis coefficients as the first-order Taylor expansion of the drag polar of
// `polar` (its lift_* and drag_* fields) about (alpha, qh = 0, flap, elevator): the same forces
// and force derivatives there. Angles in rad.
SixDofBodyAxisForces linearize_body_axis_forces(const SixDofAerodynamics& polar, double alpha_rad,
                                                double flap_rad, double elevator_rad);
// `glider` (whose force_model must be kDragPolar) switched to kBodyAxisLinear with the body-axis
// coefficients linearized about its steady wings-level glide trim_sixdof(glider, at): the trim
// point and its force derivatives are kept; away from it the drag due to lift is eqs 6-7's.
SixDofParameters with_body_axis_forces(const SixDofParameters& glider, const TrimOptions& at = {});

const std::vector<std::string>& sixdof_state_names();    // "x", "y", "h", "psi", ... "r"
const std::vector<std::string>& sixdof_control_names();  // "aileron", "flap", "elevator"

}  // namespace updraft
