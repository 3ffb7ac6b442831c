#pragma once
// The MIMO Taylor-series nonlinear model predictive control law of the seed's paper 1 (eqs 17-64)
// for outputs of relative degree rho, and its use as the attitude controller of the 6DOF glider
// (outputs heading, pitch and bank, eq 59; relative degree 2).
//
// Law. Each output y_i and its desired trajectory are expanded in a Taylor series of order R
// (eqs 18-23); the cost J = int_{T1}^{T2} e' Q e dtau (eq 26) becomes (Y_D - Y)' Pi (Y_D - Y)
// (eq 29) with the closed-form blocks (eq 35)
//     Pi_i(j, k) = q_i (T2^(j+k+1) - T1^(j+k+1)) / ((j + k + 1) j! k!),   j, k = 0..R.
// The necessary conditions (eqs 41-49) give the lower part of Y_i, Y_iL = Pi_iR2^-1 Pi_iR1'
// (Y_iDU - Y_iU) + Y_iDL; its first component, the rho-th output derivative demanded now, is
//     y_i^(rho)* = K_i (Y_iDU - Y_iU) + y_iD^(rho),   K_i = first row of Pi_iR2^-1 Pi_iR1' (eq 56),
// independent of q_i. With y^(rho) = A(x) + B(x) u (eqs 50-51) the control is eq 58,
// u = B^-1 (K_T (Y_DU - Y_U) + Y_DL - A).
//
// Attitude controller (eqs 59-64). h = (psi, theta, phi), hddot = Kdot_RM omega + K_RM omegadot.
// A and B are taken from the exact AD derivatives of the model through the core Ocp interface:
//     B = dhdot/dx * df/ddelta,   A = dhdot/dx * f(x, delta0) - B delta0,
// which is eq 61 (B = K_RM I^-1 M_c qbar S); when B is invertible this is eq 63. The 6DOF
// glider's control-moment matrix M_c (eq 9) has rank 2 (aileron gives roll and yaw in a fixed
// ratio, flap and elevator both give pitch), so B is singular by structure: the fallback is the
// least-squares solution weighted by the output weights Q of Table 1-4, minimum-norm in the
// deflections (the Moore-Penrose pseudo-inverse of Q^1/2 B with singular values below
// sigma_max / condition_max dropped), the "least magnitude best fit" of the seed.
// Deflections are finally clipped to +-deflection_max_rad.

#include <Eigen/Core>
#include <array>

#include "updraft/core/ocp.hpp"
#include "updraft/problems/sixdof.hpp"

namespace updraft::control {

// Pi and the gains K of one output (q_i = 1).
struct TaylorGains {
  Matrix pi;     // (R+1) x (R+1), eq 35 with q = 1
  Matrix pi_r1;  // rho x (R+1-rho): Pi(0:rho-1, rho:R)
  Matrix pi_r2;  // (R+1-rho) x (R+1-rho): Pi(rho:R, rho:R)
  Vector k;      // rho: K = first row of Pi_R2^-1 Pi_R1' (eq 56)
};

// Preconditions (std::invalid_argument naming the argument and value otherwise): rho >= 1,
// order >= rho, 0 <= t1 < t2 (s).
TaylorGains compute_taylor_gains(int rho, int order, double t1, double t2);

// Options of the attitude controller; defaults are Table 1-4.
struct TaylorNmpcOptions {
  std::array<double, 3> weights = {1.0, 2.0, 3.0};  // q for psi, theta, phi; > 0
  int expansion_order = 5;                          // R, >= 2 (relative degree 2)
  double horizon_start_s = 0.0;                     // T1 >= 0
  double horizon_end_s = 5.0;                       // T2 > T1
  double condition_max = 1e6;  // B (weighted) with sigma_max/sigma_min above this: pseudo-inverse
  // Throws std::invalid_argument "taylor_nmpc: <field> must be ..., got <value>".
  void validate() const;
};

// Desired outputs and their derivatives: Y_DU = (y, ydot), Y_DL(1) = yddot, for
// (psi, theta, phi) in rad, rad/s, rad/s^2.
struct AttitudeReference {
  Eigen::Vector3d angle = Eigen::Vector3d::Zero();
  Eigen::Vector3d rate = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
};

struct AttitudeCommand {
  SixDofControl deflection = SixDofControl::Zero();                 // clipped (rad)
  SixDofControl unclipped = SixDofControl::Zero();                  // before clipping (rad)
  Eigen::Vector3d demanded_acceleration = Eigen::Vector3d::Zero();  // hddot* (rad/s^2)
  double condition = 0.0;       // sigma_max / sigma_min of Q^1/2 B (inf if singular)
  bool pseudo_inverse = false;  // the fallback was used
};

// The attitude controller of eqs 59-64 on a 6DOF glider OCP. Holds a reference to the Ocp (which
// must outlive it and have the SixDofModel dimensions 12 / 3 / 0). update() does not allocate.
class TaylorAttitudeController {
 public:
  TaylorAttitudeController(const Ocp& ocp, double deflection_max_rad,
                           const TaylorNmpcOptions& options = {});

  // The deflections at time t (s), state x, for the reference; `previous` is the deflection the
  // affine decomposition is taken about (any value: h'' is affine in delta).
  AttitudeCommand update(double t, const SixDofState& x, const AttitudeReference& reference,
                         const SixDofControl& previous);

  const TaylorGains& gains() const { return gains_; }
  const TaylorNmpcOptions& options() const { return options_; }

  // hddot = A + B delta at (t, x), from the model's exact derivatives (for tests and diagnostics).
  void affine_decomposition(double t, const SixDofState& x, const SixDofControl& about,
                            Eigen::Vector3d& a, Eigen::Matrix3d& b);

 private:
  const Ocp& ocp_;
  double deflection_max_;
  TaylorNmpcOptions options_;
  TaylorGains gains_;
  Eigen::Matrix<double, 12, 1> xdot_;
  Eigen::Matrix<double, 12, 16> jacobian_;  // d f / d[t, x, u]
  Vector no_parameters_;
};

// Wraps an angle to (-pi, pi].
double wrap_angle(double a);

}  // namespace updraft::control
