// 6DOF glider (problems/sixdof.hpp) and the Taylor-series NMPC (control/taylor_nmpc.hpp) (issue 6);
// the two-thermal mission and its command line are in static_soar_test.cpp.

#include "updraft/problems/sixdof.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "control/allocation_count.hpp"
#include "updraft/control/taylor_nmpc.hpp"
#include "updraft/problems/wind.hpp"

namespace updraft {
namespace {

using namespace updraft::control;
namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;

// The two Table 1-1 thermals (distance decay) plus a uniform wind, as in the builtin scenario.
WindField test_wind() {
  CosineThermal t1;
  t1.x_center_m = 340.0;
  t1.y_center_m = 250.0;
  t1.radius_m = 180.0;
  t1.strength_mps = 2.5;
  t1.surrounding_sink_mps = 0.0;
  t1.decay = -0.005;
  t1.decay_form = CosineDecay::kDistance;
  CosineThermal t2 = t1;
  t2.x_center_m = 690.0;
  UniformWind u;
  u.speed_mps = 1.5;
  u.direction_rad = -17.0 * kDeg;
  return WindField({u, t1, t2});
}

// A generic state: inside thermal 1 on its slope, all angles, velocities and rates non-zero.
SixDofState generic_state() {
  SixDofState x;
  x << 300.0, 230.0, 55.0, 0.7, -0.08, 0.3, 11.5, 0.4, 0.6, 0.05, 0.12, 0.25;
  return x;
}

// ------------------------------------------------------------------------------------------------
// Model

// The derived airframe with each force model (the drag polar, and eqs 6-7's body-axis
// coefficients linearized about its trim).
std::vector<SixDofParameters> both_force_models() {
  return {SixDofParameters{}, with_body_axis_forces(SixDofParameters{})};
}

TEST(SixDof, AutodiffJacobianMatchesCentralDifferences) {
  for (const SixDofParameters& g : both_force_models()) {
    SCOPED_TRACE(sixdof_force_model_name(g.aero.force_model));
    const WindField wind = test_wind();
    const SixDofState x = generic_state();
    const auto ocp = make_sixdof_ocp(g, wind, x, 10.0);
    SixDofControl d(0.03, -0.02, 0.05);
    const Vector p(0);
    const double t = 3.0;
    Eigen::Matrix<double, 12, 1> f;
    Eigen::Matrix<double, 12, 16> jac;
    ocp->dynamics_jacobian(t, x, d, p, f, jac);

    // z = [t, x, u]: central differences, step 1e-6 relative.
    Eigen::Matrix<double, 16, 1> z;
    z << t, x, d;
    auto eval = [&](const Eigen::Matrix<double, 16, 1>& zz) {
      Eigen::Matrix<double, 12, 1> out;
      ocp->dynamics(zz(0), zz.segment<12>(1), zz.segment<3>(13), p, out);
      return out;
    };
    EXPECT_LT((eval(z) - f).cwiseAbs().maxCoeff(), 1e-13);
    for (int j = 0; j < 16; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(z(j)));
      Eigen::Matrix<double, 16, 1> zp = z, zm = z;
      zp(j) += h;
      zm(j) -= h;
      const Eigen::Matrix<double, 12, 1> fd = (eval(zp) - eval(zm)) / (2.0 * h);
      for (int i = 0; i < 12; ++i) {
        EXPECT_NEAR(jac(i, j), fd(i), 1e-6 * std::max(1.0, std::abs(fd(i))))
            << "d f_" << i << " / d z_" << j;
      }
    }
  }
}

TEST(SixDof, AutodiffHessianMatchesDifferencesOfTheJacobian) {
  for (const SixDofParameters& g : both_force_models()) {
    SCOPED_TRACE(sixdof_force_model_name(g.aero.force_model));
    const SixDofState x = generic_state();
    const auto ocp = make_sixdof_ocp(g, test_wind(), x, 10.0);
    const SixDofControl d(0.03, -0.02, 0.05);
    const Vector p(0);
    Eigen::Matrix<double, 12, 1> mu;
    mu << 0.3, -0.2, 0.5, 1.0, -1.0, 0.7, 0.2, -0.4, 0.9, 1.1, -0.6, 0.8;
    Eigen::Matrix<double, 16, 16> hess;
    ocp->dynamics_hessian(1.0, x, d, p, mu, hess);
    Eigen::Matrix<double, 16, 1> z;
    z << 1.0, x, d;
    auto grad = [&](const Eigen::Matrix<double, 16, 1>& zz) {
      Eigen::Matrix<double, 12, 1> f;
      Eigen::Matrix<double, 12, 16> j;
      ocp->dynamics_jacobian(zz(0), zz.segment<12>(1), zz.segment<3>(13), p, f, j);
      return Eigen::Matrix<double, 16, 1>(j.transpose() * mu);
    };
    for (int k = 0; k < 16; ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(z(k)));
      Eigen::Matrix<double, 16, 1> zp = z, zm = z;
      zp(k) += h;
      zm(k) -= h;
      const Eigen::Matrix<double, 16, 1> fd = (grad(zp) - grad(zm)) / (2.0 * h);
      for (int i = 0; i < 16; ++i) {
        EXPECT_NEAR(hess(i, k), fd(i), 2e-5 * std::max(1.0, std::abs(fd(i)))) << i << "," << k;
      }
    }
  }
}

TEST(SixDof, BodyAxisForcesAgreeWithThePolarToFirstOrderAtTrim) {
  // Eqs 6-7's linear body-axis coefficients from the polar about the trim: the same trim, the
  // same state derivative and Jacobian there; away from it, more drag due to lift (no leading-
  // edge suction: CD grows with CL^2 / CL_a instead of k CL^2).
  const SixDofParameters polar;
  const SixDofParameters body = with_body_axis_forces(polar);
  EXPECT_EQ(body.aero.force_model, SixDofForceModel::kBodyAxisLinear);
  EXPECT_THROW(with_body_axis_forces(body), std::invalid_argument);
  const TrimResult tp = trim_sixdof(polar), tb = trim_sixdof(body);
  EXPECT_NEAR(tb.alpha_rad, tp.alpha_rad, 1e-10);
  EXPECT_NEAR(tb.gamma_rad, tp.gamma_rad, 1e-10);
  EXPECT_NEAR(tb.control(sixdof::kElevator), tp.control(sixdof::kElevator), 1e-10);
  EXPECT_NEAR(tb.lift_coefficient, tp.lift_coefficient, 1e-10);
  const WindField still;
  const auto op = make_sixdof_ocp(polar, still, tp.state, 10.0);
  const auto ob = make_sixdof_ocp(body, still, tp.state, 10.0);
  const Vector p(0);
  Eigen::Matrix<double, 12, 1> fp, fb;
  Eigen::Matrix<double, 12, 16> jp, jb;
  op->dynamics_jacobian(0.0, tp.state, tp.control, p, fp, jp);
  ob->dynamics_jacobian(0.0, tp.state, tp.control, p, fb, jb);
  EXPECT_LT((fp - fb).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((jp - jb).cwiseAbs().maxCoeff(), 1e-10);
  // Wind-axis drag of each model at alpha_trim + da: the excess of the body-axis model over the
  // polar is (1 / CL_a - k) (CL_a da)^2 to second order.
  auto drag = [](const SixDofAerodynamics& c, double alpha) {
    double cx = 0.0, cz = 0.0;
    sixdof_detail::force_coefficients<double>(c, alpha, 0.0, 0.0, 0.0, cx, cz);
    return -cx * std::cos(alpha) - cz * std::sin(alpha);
  };
  const double a_t = tp.alpha_rad, cla = polar.aero.lift_alpha, k = polar.aero.drag_induced;
  for (double da : {-0.04, 0.02, 0.04, 0.06}) {
    const double excess = drag(body.aero, a_t + da) - drag(polar.aero, a_t + da);
    const double expected = (1.0 / cla - k) * cla * cla * da * da;
    EXPECT_GT(excess, 0.0) << da;
    EXPECT_NEAR(excess, expected, 0.15 * expected) << da;
  }
  SixDofParameters bad = body;
  bad.aero.body_axis.z_alpha = 1.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = body;
  bad.aero.body_axis.x_0 = std::nan("");
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(SixDof, ErrataGravityAndGyroscopicSign) {
  // Two still-air states that differ only in attitude have the same air data, so their
  // accelerations differ by gravity alone (eq 4 erratum).
  SixDofParameters g;
  const WindField still;
  SixDofState x = SixDofState::Zero();
  x(sixdof::kU) = 12.0;
  x(sixdof::kTheta) = 0.2;
  x(sixdof::kPhi) = 0.0;
  SixDofState y = x;
  y(sixdof::kTheta) = 0.0;
  Eigen::Matrix<double, 12, 1> fx, fy;
  const SixDofControl d = SixDofControl::Zero();
  sixdof_dynamics<double>(g, still, 0.0, x, d, fx);
  sixdof_dynamics<double>(g, still, 0.0, y, d, fy);
  // Same air data, so the difference is gravity only: g (-sin theta, 0, cos theta - 1).
  EXPECT_NEAR(fx(sixdof::kU) - fy(sixdof::kU), -9.81 * std::sin(0.2), 1e-12);
  EXPECT_NEAR(fx(sixdof::kW) - fy(sixdof::kW), 9.81 * (std::cos(0.2) - 1.0), 1e-12);
  // Gyroscopic coupling: with p, r non-zero the pitch acceleration gets -(Ixx - Izz) r p / Iyy.
  SixDofState a = y, b = y;
  a(sixdof::kP) = 0.5;
  a(sixdof::kR) = 0.4;
  b(sixdof::kP) = 0.5;
  b(sixdof::kR) = 0.4;
  Eigen::Matrix<double, 12, 1> fa;
  sixdof_dynamics<double>(g, still, 0.0, a, d, fa);
  SixDofParameters g2 = g;
  g2.ixx_kgm2 = g2.izz_kgm2;  // no gyroscopic pitch term
  Eigen::Matrix<double, 12, 1> fb;
  sixdof_dynamics<double>(g2, still, 0.0, b, d, fb);
  EXPECT_NEAR(fa(sixdof::kQ) - fb(sixdof::kQ), -(g.ixx_kgm2 - g.izz_kgm2) * 0.4 * 0.5 / g.iyy_kgm2,
              1e-12);
}

TEST(SixDof, TrimNearTheSeedInitialConditionAndStaticallyStable) {
  const SixDofParameters g;
  const TrimResult t = trim_sixdof(g);
  EXPECT_LT(t.residual, 1e-10);
  // Designed to trim at (u, w) = (12.6, -0.25) m/s with neutral elevator (docs/sixdof_aero.md).
  EXPECT_NEAR(t.state(sixdof::kU), 12.6, 0.01);
  EXPECT_NEAR(t.state(sixdof::kW), -0.25, 0.01);
  EXPECT_NEAR(t.control(sixdof::kElevator), 0.0, 0.1 * kDeg);
  EXPECT_GT(t.sink_rate_mps, 1.0);
  EXPECT_LT(t.sink_rate_mps, 2.0);
  EXPECT_GT(t.lift_to_drag, 6.0);
  EXPECT_LT(t.lift_to_drag, 12.0);

  // Stability derivatives of the assembled model at trim (still air), by central differences:
  // pitch stiffness dqdot/dw < 0 (Cm_alpha < 0), weathercock drdot/dv > 0 (Cn_beta > 0),
  // roll damping dpdot/dp < 0 (Cl_p < 0), dihedral dpdot/dv < 0 (Cl_beta < 0).
  const WindField still;
  auto f = [&](const SixDofState& x) {
    Eigen::Matrix<double, 12, 1> out;
    sixdof_dynamics<double>(g, still, 0.0, x, t.control, out);
    return out;
  };
  auto dfd = [&](int out, int in) {
    SixDofState a = t.state, b = t.state;
    a(in) += 1e-5;
    b(in) -= 1e-5;
    return (f(a)(out) - f(b)(out)) / 2e-5;
  };
  EXPECT_LT(dfd(sixdof::kQ, sixdof::kW), 0.0);
  EXPECT_GT(dfd(sixdof::kR, sixdof::kV), 0.0);
  EXPECT_LT(dfd(sixdof::kP, sixdof::kP), 0.0);
  EXPECT_LT(dfd(sixdof::kP, sixdof::kV), 0.0);
}

SixDofState integrate(const SixDofParameters& g, SixDofState x, const SixDofControl& d, double tf,
                      double dt) {
  const WindField still;
  const SixDofModel m{g, still};
  const Vec<double, 0> p;
  const int n = static_cast<int>(std::lround(tf / dt));
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    SixDofState k1, k2, k3, k4;
    m.dynamics<double>(t, x, d, p, k1);
    m.dynamics<double>(t, SixDofState(x + 0.5 * dt * k1), d, p, k2);
    m.dynamics<double>(t, SixDofState(x + 0.5 * dt * k2), d, p, k3);
    m.dynamics<double>(t, SixDofState(x + dt * k3), d, p, k4);
    x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return x;
}

TEST(SixDof, TrimmedGlideHoldsForTenSeconds) {
  const SixDofParameters g;
  const TrimResult t = trim_sixdof(g);
  SixDofState x0 = t.state;
  x0(sixdof::kH) = 100.0;
  const SixDofState x = integrate(g, x0, t.control, 10.0, 0.01);
  EXPECT_NEAR(x(sixdof::kU), x0(sixdof::kU), 1e-6);
  EXPECT_NEAR(x(sixdof::kW), x0(sixdof::kW), 1e-6);
  EXPECT_NEAR(x(sixdof::kTheta), x0(sixdof::kTheta), 1e-6);
  for (int i : {sixdof::kP, sixdof::kQ, sixdof::kR, sixdof::kV, sixdof::kPhi, sixdof::kPsi}) {
    EXPECT_NEAR(x(i), 0.0, 1e-9) << sixdof_state_names()[i];
  }
  EXPECT_NEAR(x(sixdof::kH), 100.0 - 10.0 * t.sink_rate_mps, 1e-4);
  const double dist = 10.0 * 12.6025 * std::cos(t.gamma_rad);
  EXPECT_NEAR(x(sixdof::kX), dist, 1e-3);
}

TEST(SixDof, PerturbationsFromTrimDecay) {
  const SixDofParameters g;
  const TrimResult t = trim_sixdof(g);
  SixDofState x0 = t.state;
  x0(sixdof::kQ) = 0.3;  // pitch rate kick
  x0(sixdof::kP) = 0.4;  // roll rate kick
  x0(sixdof::kV) = 0.5;  // sideslip
  const SixDofState x = integrate(g, x0, t.control, 20.0, 0.01);
  EXPECT_LT(std::abs(x(sixdof::kQ)), 0.01);
  EXPECT_LT(std::abs(x(sixdof::kP)), 0.01);
  EXPECT_LT(std::abs(x(sixdof::kV)), 0.05);
  EXPECT_NEAR(x(sixdof::kU), t.state(sixdof::kU), 0.5);
}

// ------------------------------------------------------------------------------------------------
// Taylor-series law

TEST(TaylorNmpc, GainsMatchTheClosedFormForZeroControlOrder) {
  // rho = 2, R = 2 (Chen 2004): K = [10 / (3 T^2), 5 / (2 T)].
  for (double T : {0.5, 2.0, 5.0}) {
    const TaylorGains g = compute_taylor_gains(2, 2, 0.0, T);
    EXPECT_NEAR(g.k(0), 10.0 / (3.0 * T * T), 1e-12 * std::max(1.0, g.k(0)));
    EXPECT_NEAR(g.k(1), 5.0 / (2.0 * T), 1e-12 * std::max(1.0, g.k(1)));
  }
}

TEST(TaylorNmpc, GainsMatchDirectMinimizationOfTheQuadraticCost) {
  // Eq 29 for one output: J(Y_L) = (Y_D - Y)' Pi (Y_D - Y) with Y = [Y_U; Y_L]; minimize over the
  // free lower part Y_L by Newton steps on central-difference derivatives, then compare the first
  // component with K (Y_DU - Y_U) + Y_DL(1).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const auto& [order, t1, t2] :
       {std::tuple{5, 0.0, 5.0}, std::tuple{4, 0.5, 3.0}, std::tuple{3, 0.0, 1.0}}) {
    const TaylorGains g = compute_taylor_gains(2, order, t1, t2);
    const int n = order + 1, m = n - 2;
    Eigen::VectorXd yd(n), yu(2);
    for (int i = 0; i < n; ++i) yd(i) = u(rng);
    yu << u(rng), u(rng);
    auto cost = [&](const Eigen::VectorXd& yl) {
      Eigen::VectorXd y(n);
      y << yu, yl;
      const Eigen::VectorXd e = yd - y;
      return e.dot(g.pi * e);
    };
    Eigen::VectorXd yl = Eigen::VectorXd::Zero(m);
    for (int it = 0; it < 3; ++it) {
      const double h = 1e-3;
      Eigen::VectorXd grad(m);
      Eigen::MatrixXd hess(m, m);
      for (int i = 0; i < m; ++i) {
        Eigen::VectorXd a = yl, b = yl;
        a(i) += h;
        b(i) -= h;
        grad(i) = (cost(a) - cost(b)) / (2 * h);
        for (int j = 0; j < m; ++j) {
          Eigen::VectorXd pp = yl, pm = yl, mp = yl, mm = yl;
          pp(i) += h, pp(j) += h;
          pm(i) += h, pm(j) -= h;
          mp(i) -= h, mp(j) += h;
          mm(i) -= h, mm(j) -= h;
          hess(i, j) = (cost(pp) - cost(pm) - cost(mp) + cost(mm)) / (4 * h * h);
        }
      }
      yl -= hess.ldlt().solve(grad);
    }
    const double law = g.k(0) * (yd(0) - yu(0)) + g.k(1) * (yd(1) - yu(1)) + yd(2);
    EXPECT_NEAR(yl(0), law, 1e-6) << "order " << order << " horizon " << t1 << ".." << t2;
  }
}

TEST(TaylorNmpc, RejectsBadOptions) {
  EXPECT_THROW(compute_taylor_gains(2, 1, 0.0, 5.0), std::invalid_argument);
  EXPECT_THROW(compute_taylor_gains(2, 5, 2.0, 1.0), std::invalid_argument);
  TaylorNmpcOptions o;
  o.weights[1] = -1.0;
  try {
    o.validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("weights[1] (theta)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-1"), std::string::npos) << e.what();
  }
}

TEST(TaylorNmpc, AffineDecompositionAndWeightedLeastSquaresControl) {
  const SixDofParameters g;
  const WindField wind = test_wind();
  const SixDofState x = generic_state();
  const auto ocp = make_sixdof_ocp(g, wind, x, 10.0);
  TaylorAttitudeController ctl(*ocp, g.deflection_max_rad);
  const SixDofControl d0(0.01, 0.02, -0.03);
  Eigen::Vector3d a;
  Eigen::Matrix3d b;
  ctl.affine_decomposition(2.0, x, d0, a, b);

  // hddot(delta) by differences: d/dt of the Euler rates along f(x, delta).
  const Vector p(0);
  auto hddot = [&](const SixDofControl& d) {
    Eigen::Matrix<double, 12, 1> f;
    ocp->dynamics(2.0, x, d, p, f);
    const double e = 1e-6;
    const SixDofState xp = x + e * f, xm = x - e * f;
    return Eigen::Vector3d((sixdof_euler_rates<double>(xp) - sixdof_euler_rates<double>(xm)) /
                           (2 * e));
  };
  EXPECT_LT((hddot(d0) - (a + b * d0)).cwiseAbs().maxCoeff(), 1e-6);
  const SixDofControl d1(-0.05, 0.04, 0.02);
  EXPECT_LT((hddot(d1) - (a + b * d1)).cwiseAbs().maxCoeff(), 1e-6);  // affine in delta

  // The control-moment matrix of this airframe has rank 2: B is singular by structure.
  AttitudeReference ref;
  ref.angle = Eigen::Vector3d(0.8, -0.1, 0.35);
  ref.rate = Eigen::Vector3d(0.3, 0.0, 0.0);
  const AttitudeCommand cmd = ctl.update(2.0, x, ref, d0);
  EXPECT_TRUE(cmd.pseudo_inverse);
  // Optimality of the weighted least-squares fit: B' Q (B delta - rhs) = 0, and minimum norm:
  // delta has no component in the null space of B.
  const Eigen::Vector3d rhs = cmd.demanded_acceleration - a;
  const Eigen::Vector3d q(1.0, 2.0, 3.0);
  const Eigen::Vector3d grad = b.transpose() * q.asDiagonal() * (b * cmd.unclipped - rhs);
  EXPECT_LT(grad.norm(), 1e-9 * std::max(1.0, (b.transpose() * rhs).norm()));
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(b, Eigen::ComputeFullV);
  const Eigen::Vector3d null = svd.matrixV().col(2);
  EXPECT_LT(std::abs(null.dot(cmd.unclipped)), 1e-9 * std::max(1.0, cmd.unclipped.norm()));
  // Demanded acceleration = K (Y_DU - Y_U) + Y_DL(1) (eq 58).
  const Eigen::Vector3d hdot = sixdof_euler_rates<double>(x);
  const Eigen::Vector3d e0(wrap_angle(0.8 - x(sixdof::kPsi)), -0.1 - x(sixdof::kTheta),
                           0.35 - x(sixdof::kPhi));
  const Eigen::Vector3d want = ctl.gains().k(0) * e0 + ctl.gains().k(1) * (ref.rate - hdot);
  EXPECT_LT((cmd.demanded_acceleration - want).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(TaylorNmpc, DecouplingMatrixIsEq61WithTheClosedFormInverseOfEq64) {
  // B = K_RM I^-1 M_c (eqs 9, 61) at a generic state, and eq 64 inverts K_RM (eq 3).
  const SixDofParameters g;
  const WindField wind = test_wind();
  const SixDofState x = generic_state();
  const auto ocp = make_sixdof_ocp(g, wind, x, 10.0);
  TaylorAttitudeController ctl(*ocp, g.deflection_max_rad);
  Eigen::Vector3d a;
  Eigen::Matrix3d b;
  ctl.affine_decomposition(0.0, x, SixDofControl::Zero(), a, b);

  const double th = x(sixdof::kTheta), ph = x(sixdof::kPhi);
  const double st = std::sin(th), ct = std::cos(th), sp = std::sin(ph), cp = std::cos(ph);
  Eigen::Matrix3d krm;  // (psidot, thetadot, phidot) = K_RM (p, q, r)
  krm << 0, sp / ct, cp / ct, 0, cp, -sp, 1, st * sp / ct, st * cp / ct;
  Eigen::Matrix3d krm_inv;  // eq 64
  krm_inv << -st, 0, 1, sp * ct, cp, 0, ct * cp, -sp, 0;
  EXPECT_LT((krm * krm_inv - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-14);

  const SixDofAirData<double> ad = sixdof_air_data<double>(wind, 0.0, x);
  const double qs = 0.5 * g.air_density_kgpm3 * ad.airspeed * ad.airspeed * g.wing_area_m2;
  Eigen::Matrix3d mc;  // eq 9, columns (aileron, flap, elevator)
  mc << g.span_m * g.aero.roll_aileron, 0, 0, 0, g.chord_m * g.aero.pitch_flap,
      g.chord_m * g.aero.pitch_elevator, g.span_m * g.aero.yaw_aileron, 0, 0;
  mc *= qs;
  const Eigen::Vector3d inv_i(1 / g.ixx_kgm2, 1 / g.iyy_kgm2, 1 / g.izz_kgm2);
  const Eigen::Matrix3d want = krm * inv_i.asDiagonal() * mc;
  EXPECT_LT((b - want).cwiseAbs().maxCoeff(), 1e-10 * want.cwiseAbs().maxCoeff());
  EXPECT_EQ(Eigen::FullPivLU<Eigen::Matrix3d>(mc).rank(), 2);  // singular by structure
}

TEST(TaylorNmpc, ControlUpdateDoesNotAllocate) {
#ifndef UPDRAFT_COUNT_ALLOCATIONS
  GTEST_SKIP() << "allocation counting needs glibc without AddressSanitizer";
#else
  const SixDofParameters g;
  const auto ocp = make_sixdof_ocp(g, test_wind(), generic_state(), 10.0);
  TaylorAttitudeController ctl(*ocp, g.deflection_max_rad);
  AttitudeReference ref;
  ref.angle = Eigen::Vector3d(0.8, -0.1, 0.35);
  SixDofControl d = SixDofControl::Zero();
  const SixDofState x = generic_state();
  d = ctl.update(0.0, x, ref, d).deflection;  // warm-up
  long allocations = 0;
  {
    testing::CountAllocations scope;
    for (int i = 0; i < 100; ++i) d = ctl.update(0.01 * i, x, ref, d).deflection;
    allocations = scope.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(d.allFinite());
#endif
}

}  // namespace
}  // namespace updraft
