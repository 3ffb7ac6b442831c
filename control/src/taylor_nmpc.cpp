// Taylor-series predictive control law: gains in closed form and the glider attitude controller.

#include "updraft/control/taylor_nmpc.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace updraft::control {

namespace {

[[noreturn]] void fail(const std::string& field, const std::string& requirement, double value) {
  throw std::invalid_argument("taylor_nmpc: " + field + " must be " + requirement + ", got " +
                              wind_detail::format_value(value));
}

double factorial(int n) {
  double f = 1.0;
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}

}  // namespace

double wrap_angle(double a) {
  const double two_pi = 2.0 * std::numbers::pi;
  a = std::fmod(a, two_pi);
  if (a > std::numbers::pi) a -= two_pi;
  if (a <= -std::numbers::pi) a += two_pi;
  return a;
}

TaylorGains compute_taylor_gains(int rho, int order, double t1, double t2) {
  if (rho < 1) fail("rho", ">= 1", rho);
  if (order < rho) fail("expansion_order", ">= the relative degree " + std::to_string(rho), order);
  if (!(std::isfinite(t1) && t1 >= 0.0)) fail("horizon_start_s", ">= 0", t1);
  if (!(std::isfinite(t2) && t2 > t1)) fail("horizon_end_s", "> horizon_start_s", t2);
  const int n = order + 1;
  TaylorGains g;
  g.pi.resize(n, n);
  // Pi(j, k) = int_{t1}^{t2} tau^(j+k) / (j! k!) dtau (eq 35 with q = 1).
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < n; ++k) {
      const int e = j + k + 1;
      g.pi(j, k) = (std::pow(t2, e) - std::pow(t1, e)) / (e * factorial(j) * factorial(k));
    }
  }
  const int m = n - rho;
  g.pi_r1 = g.pi.block(0, rho, rho, m);
  g.pi_r2 = g.pi.block(rho, rho, m, m);
  const Matrix sol = g.pi_r2.fullPivLu().solve(Matrix(g.pi_r1.transpose()));  // m x rho
  g.k = sol.row(0).transpose();
  return g;
}

void TaylorNmpcOptions::validate() const {
  const char* names[3] = {"weights[0] (psi)", "weights[1] (theta)", "weights[2] (phi)"};
  for (int i = 0; i < 3; ++i) {
    if (!(std::isfinite(weights[i]) && weights[i] > 0.0)) fail(names[i], "> 0", weights[i]);
  }
  if (expansion_order < 2) fail("expansion_order", ">= 2 (relative degree 2)", expansion_order);
  if (!(std::isfinite(horizon_start_s) && horizon_start_s >= 0.0)) {
    fail("horizon_start_s", ">= 0", horizon_start_s);
  }
  if (!(std::isfinite(horizon_end_s) && horizon_end_s > horizon_start_s)) {
    fail("horizon_end_s", "> horizon_start_s", horizon_end_s);
  }
  if (!(std::isfinite(condition_max) && condition_max > 1.0)) {
    fail("condition_max", "> 1", condition_max);
  }
}

TaylorAttitudeController::TaylorAttitudeController(const Ocp& ocp, double deflection_max_rad,
                                                   const TaylorNmpcOptions& options)
    : ocp_(ocp), deflection_max_(deflection_max_rad), options_(options) {
  options_.validate();
  const OcpDimensions& d = ocp.dimensions();
  if (d.nx != 12 || d.nu != 3 || d.np != 0) {
    throw std::invalid_argument(
        "taylor_nmpc: the OCP must have 12 states, 3 controls, 0 parameters");
  }
  if (!(std::isfinite(deflection_max_rad) && deflection_max_rad > 0.0)) {
    fail("deflection_max_rad", "> 0", deflection_max_rad);
  }
  gains_ = compute_taylor_gains(2, options_.expansion_order, options_.horizon_start_s,
                                options_.horizon_end_s);
  no_parameters_.resize(0);
}

void TaylorAttitudeController::affine_decomposition(double t, const SixDofState& x,
                                                    const SixDofControl& about, Eigen::Vector3d& a,
                                                    Eigen::Matrix3d& b) {
  ocp_.dynamics_jacobian(t, x, about, no_parameters_, xdot_, jacobian_);
  // dhdot/dx (3 x 12) of hdot = K_RM omega (eq 3), by forward AD.
  using J = Jet<12>;
  Eigen::Matrix<J, 12, 1> xj;
  for (int i = 0; i < 12; ++i) xj(i) = make_variable<12>(x(i), i);
  const Eigen::Matrix<J, 3, 1> hdot = sixdof_euler_rates<J>(xj);
  Eigen::Matrix<double, 3, 12> dh;
  for (int i = 0; i < 3; ++i) dh.row(i) = hdot(i).derivatives().transpose();
  // Columns 1..12 of the Jacobian are d/dx, 13..15 d/du (column 0 is d/dt).
  b = dh * jacobian_.block<12, 3>(0, 13);
  a = dh * xdot_ - b * about;
}

AttitudeCommand TaylorAttitudeController::update(double t, const SixDofState& x,
                                                 const AttitudeReference& ref,
                                                 const SixDofControl& previous) {
  AttitudeCommand cmd;
  Eigen::Vector3d a;
  Eigen::Matrix3d b;
  affine_decomposition(t, x, previous, a, b);

  // Y_U = (h, hdot) and the demanded second derivative, eqs 49 and 56-58.
  const Eigen::Vector3d hdot = sixdof_euler_rates<double>(x);
  Eigen::Vector3d e0(wrap_angle(ref.angle(0) - x(sixdof::kPsi)), ref.angle(1) - x(sixdof::kTheta),
                     ref.angle(2) - x(sixdof::kPhi));
  const Eigen::Vector3d e1 = ref.rate - hdot;
  cmd.demanded_acceleration = gains_.k(0) * e0 + gains_.k(1) * e1 + ref.acceleration;
  const Eigen::Vector3d rhs = cmd.demanded_acceleration - a;

  // Weighted solve; exact inverse when well conditioned (then the weights do not matter).
  Eigen::Vector3d sw;
  for (int i = 0; i < 3; ++i) sw(i) = std::sqrt(options_.weights[i]);
  const Eigen::Matrix3d bw = sw.asDiagonal() * b;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(bw, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d s = svd.singularValues();
  cmd.condition = s(2) > 0.0 ? s(0) / s(2) : std::numeric_limits<double>::infinity();
  const Eigen::Vector3d rw = sw.cwiseProduct(rhs);
  if (cmd.condition <= options_.condition_max) {
    cmd.unclipped = b.partialPivLu().solve(rhs);
  } else {
    cmd.pseudo_inverse = true;
    const double cut = s(0) / options_.condition_max;
    Eigen::Vector3d c = svd.matrixU().transpose() * rw;
    for (int i = 0; i < 3; ++i) c(i) = s(i) > cut ? c(i) / s(i) : 0.0;
    cmd.unclipped = svd.matrixV() * c;
  }
  for (int i = 0; i < 3; ++i) {
    cmd.deflection(i) = std::clamp(cmd.unclipped(i), -deflection_max_, deflection_max_);
  }
  return cmd;
}

}  // namespace updraft::control
