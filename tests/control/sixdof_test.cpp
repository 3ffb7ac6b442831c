// 6DOF glider (problems/sixdof.hpp), Taylor-series NMPC (control/taylor_nmpc.hpp), the two-thermal
// mission and its command line (issue 6).

#include "updraft/problems/sixdof.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <set>
#include <sstream>

#include "apps/app_run.hpp"
#include "control/allocation_count.hpp"
#include "updraft/control/static_soar.hpp"
#include "updraft/control/taylor_nmpc.hpp"
#include "updraft/problems/scenario.hpp"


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

// ------------------------------------------------------------------------------------------------
// Guidance and mission

TEST(StaticSoar, CircleGuidanceOnTheCircleGivesEq66) {
  GuidanceOptions g;
  g.circle_radius_m = 30.0;
  SixDofState x = SixDofState::Zero();
  // On the circle around the origin at (0, -30), flying +x: psi increasing turns toward +y, the
  // centre is to the right (bearing +90 deg).
  x(sixdof::kY) = -30.0;
  x(sixdof::kPsi) = 0.0;
  const Eigen::Vector3d vel(12.0, 0.0, 0.0);
  const GuidanceOutput out = circle_guidance(g, 9.81, Eigen::Vector2d(0, 0), x, vel);
  EXPECT_NEAR(out.distance_m, 30.0, 1e-12);
  EXPECT_NEAR(out.reference.angle(0), 0.0, 1e-12);         // tangent heading
  EXPECT_NEAR(out.reference.rate(0), 12.0 / 30.0, 1e-12);  // eq 66
  EXPECT_NEAR(out.reference.angle(2), std::min(std::atan(12.0 * 0.4 / 9.81), g.bank_max_rad),
              1e-12);
  EXPECT_NEAR(out.reference.angle(1), g.pitch_rad, 1e-15);
  // Far away the heading points (nearly) at the centre.
  x(sixdof::kY) = -3000.0;
  const GuidanceOutput far = circle_guidance(g, 9.81, Eigen::Vector2d(0, 0), x, vel);
  EXPECT_NEAR(far.heading_desired_rad, std::numbers::pi / 2, 0.02);
  // ... and the reference handed to the attitude law is shaped to within 30 deg of psi = 0.
  EXPECT_NEAR(far.reference.angle(0), g.heading_error_max_rad, 1e-12);
}

TEST(StaticSoar, BuiltinScenarioMatchesTheFileAndTable11) {
  std::ifstream in(fs::path(UPDRAFT_SOURCE_DIR) / "problems/scenarios/static_soar.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), builtin_static_soar_text());
  const StaticSoarScenario s = load_static_soar_scenario("");
  EXPECT_EQ(s.source, "builtin:static_soar");
  EXPECT_DOUBLE_EQ(s.thermals[0].x_center_m, 340.0);
  EXPECT_DOUBLE_EQ(s.thermals[0].y_center_m, 250.0);
  EXPECT_DOUBLE_EQ(s.thermals[0].strength_mps, 2.5);
  EXPECT_DOUBLE_EQ(s.thermals[0].radius_m, 180.0);
  EXPECT_DOUBLE_EQ(s.thermals[0].decay, -0.005);
  const double sep = std::hypot(s.thermals[1].x_center_m - s.thermals[0].x_center_m,
                                s.thermals[1].y_center_m - s.thermals[0].y_center_m);
  EXPECT_NEAR(sep, 350.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.initial_state(sixdof::kU), 12.6);
  EXPECT_DOUBLE_EQ(s.initial_state(sixdof::kW), -0.25);
  EXPECT_DOUBLE_EQ(s.initial_state(sixdof::kH), 40.0);
  EXPECT_DOUBLE_EQ(s.controller.weights[2], 3.0);
  EXPECT_EQ(s.controller.expansion_order, 5);
}

TEST(StaticSoar, ScenarioErrorsNameTheKeyAndValue) {
  auto message = [](const std::string& text) {
    try {
      parse_static_soar_scenario(text, "bad.toml");
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string thermals = "[[thermals]]\nx_m = 0.0\n[[thermals]]\nx_m = 350.0\n";
  std::string m = message(thermals + "[mission]\nduration_s = nan\n");
  EXPECT_NE(m.find("bad.toml: mission.duration_s: must be finite, got nan"), std::string::npos)
      << m;
  m = message(thermals + "[guidance]\nbank_max_deg = 95.0\n");
  EXPECT_NE(m.find("guidance"), std::string::npos) << m;
  EXPECT_NE(m.find("bank_max_rad"), std::string::npos) << m;
  m = message(thermals + "[glider]\nwingspan = 1.0\n");
  EXPECT_NE(m.find("glider.wingspan: unknown key"), std::string::npos) << m;
  m = message("[[thermals]]\nx_m = 0.0\n");
  EXPECT_NE(m.find("thermals: must list exactly 2 thermals"), std::string::npos) << m;
  m = message(thermals + "[glider]\nmass_kg = \"heavy\"\n");
  EXPECT_NE(m.find("glider.mass_kg: must be a number, got \"heavy\""), std::string::npos) << m;
  m = message(thermals + "[mission]\ncontrol_interval_s = 0.015\n");
  EXPECT_NE(m.find("mission.control_interval_s: must be a positive multiple"), std::string::npos)
      << m;
  EXPECT_THROW(load_static_soar_scenario("/nonexistent/x.toml"), ScenarioError);
}

TEST(StaticSoar, AerodynamicsTableListsEveryCoefficientWithItsDefault) {
  // The builtin file spells out all 24 coefficients with the struct's defaults, so the mission
  // runs on the derived set of docs/sixdof_aero.md whether it is read from the file or not.
  const SixDofAerodynamics defaults;
  const StaticSoarScenario s = load_static_soar_scenario("");
  std::set<std::string> names;
  for (const SixDofCoefficient& c : sixdof_aero_coefficients()) {
    EXPECT_TRUE(names.insert(c.name).second) << c.name;
    EXPECT_EQ(s.glider.aero.*c.member, defaults.*c.member) << c.name;
    EXPECT_NE(builtin_static_soar_text().find("\n" + std::string(c.name) + " = "),
              std::string::npos)
        << c.name;
  }
  // Each name reaches its own field: write i to the i-th field and read every field back.
  SixDofAerodynamics a;
  const auto& all = sixdof_aero_coefficients();
  for (std::size_t i = 0; i < all.size(); ++i) a.*all[i].member = static_cast<double>(i);
  for (std::size_t i = 0; i < all.size(); ++i)
    EXPECT_EQ(a.*all[i].member, static_cast<double>(i)) << all[i].name;
  EXPECT_EQ(a.drag_0, 5.0);
  EXPECT_EQ(a.yaw_aileron, 23.0);
}

TEST(StaticSoar, AerodynamicsTableOverridesAndChecksTheCoefficients) {
  const std::string thermals = "[[thermals]]\nx_m = 0.0\n[[thermals]]\nx_m = 350.0\n";
  const StaticSoarScenario s = parse_static_soar_scenario(
      thermals + "[aerodynamics]\ndrag_0 = 0.026\nyaw_r = -0.2\n", "drag.toml");
  EXPECT_EQ(s.glider.aero.drag_0, 0.026);
  EXPECT_EQ(s.glider.aero.yaw_r, -0.2);
  EXPECT_EQ(s.glider.aero.lift_alpha, SixDofAerodynamics{}.lift_alpha);
  auto message = [&](const std::string& table) {
    try {
      parse_static_soar_scenario(thermals + "[aerodynamics]\n" + table, "bad.toml");
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string m = message("drag_0 = nan\n");
  EXPECT_NE(m.find("bad.toml: aerodynamics.drag_0: must be finite, got nan"), std::string::npos)
      << m;
  m = message("pitch_alpha = 0.1\n");
  EXPECT_NE(m.find("bad.toml: aerodynamics: "), std::string::npos) << m;
  EXPECT_NE(m.find("aero.pitch_alpha must be < 0 (stability), got 0.1"), std::string::npos) << m;
  m = message("cd0 = 0.02\n");
  EXPECT_NE(m.find("bad.toml: aerodynamics.cd0: unknown key"), std::string::npos) << m;
  m = message("drag_induced = -0.1\n");
  EXPECT_NE(m.find("aero.drag_induced must be > 0"), std::string::npos) << m;
  m = message("force_model = \"linear\"\n");
  EXPECT_NE(m.find("bad.toml: aerodynamics.force_model: must be \"drag_polar\" or "
                   "\"body_axis_linear\", got \"linear\""),
            std::string::npos)
      << m;
  // Eqs 6-7 as written: the body-axis coefficients come from the polar about the glide at the
  // start's airspeed.
  const StaticSoarScenario b = parse_static_soar_scenario(
      thermals + "[aerodynamics]\nforce_model = \"body_axis_linear\"\n", "b.toml");
  EXPECT_EQ(b.glider.aero.force_model, SixDofForceModel::kBodyAxisLinear);
  TrimOptions at;
  at.airspeed_mps = b.initial_state.segment<3>(sixdof::kU).norm();
  const SixDofParameters expected = with_body_axis_forces(SixDofParameters{}, at);
  EXPECT_EQ(b.glider.aero.body_axis.x_0, expected.aero.body_axis.x_0);
  EXPECT_EQ(b.glider.aero.body_axis.z_alpha, expected.aero.body_axis.z_alpha);
  EXPECT_LT(b.glider.aero.body_axis.z_alpha, -2.0);  // ~ -(CL_a + CD)
}

TEST(StaticSoar, TwoThermalMissionGainsAltitudeInEachThermal) {
  // The builtin mission (900 s simulated, well under a second of run time).
  const StaticSoarScenario s = load_static_soar_scenario("");
  const StaticSoarResult r = run_static_soar(s);
  ASSERT_GT(r.time_enter_thermal1_s, 0.0);
  ASSERT_GT(r.time_to_target_s, r.time_enter_thermal1_s);  // reached 200 m
  ASSERT_GT(r.time_enter_thermal2_s, r.time_to_target_s);  // reached the second thermal
  EXPECT_GT(r.climb_rate_thermal1_mps, 0.2);
  EXPECT_LT(r.climb_rate_thermal1_mps, 1.5);
  EXPECT_GT(r.climb_rate_thermal2_mps, 0.2);
  EXPECT_LT(r.climb_rate_thermal2_mps, 1.5);
  EXPECT_GT(r.circles_to_target, 3.0);
  EXPECT_GE(r.altitude_lost_in_transit_m, 0.0);
  EXPECT_LT(r.altitude_lost_in_transit_m, 60.0);
  // Net gain in thermal 2: the final altitude is above the altitude at leaving thermal 1.
  EXPECT_GT(r.final_altitude_m, s.target_altitude_m + 50.0);
  // Attitude stays in the flight envelope of the linear aerodynamics.
  for (const StaticSoarSample& x : r.samples) {
    if (x.t < 60.0) continue;
    ASSERT_LT(std::abs(x.alpha_rad), 10.0 * kDeg) << "t = " << x.t;
    ASSERT_LT(std::abs(x.beta_rad), 5.0 * kDeg) << "t = " << x.t;
    ASSERT_LT(std::abs(x.x(sixdof::kPhi)), 30.0 * kDeg) << "t = " << x.t;
  }
}

TEST(StaticSoar, ClimbRatePeaksAtAModerateBank) {
  // Table 1-5's first block (pitch -7 deg, radius 28.6 m): bank 10, 15, 20, 25 deg.
  const StaticSoarScenario base = load_static_soar_scenario("");
  std::vector<double> climb;
  for (double bank : {10.0, 15.0, 20.0, 25.0}) {
    StaticSoarScenario s = base;
    s.duration_s = 360.0;
    s.output_interval_s = 0.5;
    s.guidance.bank_max_rad = bank * kDeg;
    const StaticSoarResult r = run_static_soar(s, /*single_thermal=*/true);
    climb.push_back(fitted_climb_rate(r.samples, 240.0, 360.0));
  }
  const double peak = std::max(climb[1], climb[2]);
  EXPECT_GT(peak, climb[0] + 0.1);
  EXPECT_GT(peak, climb[3] + 0.05);
  EXPECT_GT(climb[0], 0.0);
}

// ------------------------------------------------------------------------------------------------
// Command line

TEST(StaticSoarCli, WritesTrajectoryAndSummary) {
  apptest::ScratchDir dir("static_soar");
  const apptest::RunResult r = apptest::run_updraft({"static-soar", "--out", "run"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(dir.path() / "run/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* key : {"climb_rate_thermal1_mps", "climb_rate_thermal2_mps", "circles_to_target",
                          "altitude_lost_in_transit_m", "duration_s", "final_altitude_m"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_GT(j["climb_rate_thermal1_mps"].get<double>(), 0.0);
  // The builtin scenario uses eqs 6-7 as written, linearized from the polar about the trim.
  EXPECT_EQ(j["force_model"], "body_axis_linear");
  TrimOptions at;
  at.airspeed_mps = std::hypot(12.6, 0.25);  // the start's |(u, v, w)|
  const SixDofParameters body = with_body_axis_forces(SixDofParameters{}, at);
  EXPECT_EQ(j["body_axis_forces"]["z_alpha"].get<double>(), body.aero.body_axis.z_alpha);
  EXPECT_EQ(j["body_axis_forces"]["x_0"].get<double>(), body.aero.body_axis.x_0);
  std::ifstream csv(dir.path() / "run/trajectory.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t,x,y,h,psi,theta,phi,u,v,w,p,q,r,aileron,flap,elevator,Wx,Wy,Wz", 0), 0u)
      << header;
  EXPECT_FALSE(fs::exists(dir.path() / "run/top_view.png"));  // figures only with --plot
}

TEST(StaticSoarCli, FiguresAreRenderedWithGnuplot) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "gnuplot not installed";
  apptest::ScratchDir dir("static_soar_fig");
  const apptest::RunResult r =
      apptest::run_updraft({"static-soar", "--out", "run", "--plot"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(apptest::read_text(dir.path() / "run/summary.json"));
  for (const char* f : {"top_view", "thermal_profile", "altitude_wind", "attitude", "deflections",
                        "body_velocity", "energy"}) {
    for (const char* ext : {".png", ".pdf", ".svg"}) {
      const std::string name = std::string(f) + ext;
      EXPECT_EQ(apptest::figure_problem(dir.path() / "run" / name,
                                        name == "top_view.svg" ? apptest::kMaxTopViewSvgBytes
                                                               : apptest::kMaxSvgBytes),
                "");
      EXPECT_NE(std::find(j["files"].begin(), j["files"].end(), name), j["files"].end()) << name;
    }
  }
  // The seed's Figure 1-1 for both thermals of the scenario: Wz(0) = M + 0 at the centre.
  const std::string profile = apptest::read_text(dir.path() / "run" / "thermal_profile.dat");
  EXPECT_NE(profile.find("\n0 "), std::string::npos);
}

// The figures never fail the mission: without gnuplot the run writes its files and exits 0.
TEST(StaticSoarCli, MissingGnuplotLeavesTheRunStanding) {
  apptest::ScratchDir dir("static_soar_nofig");
  const apptest::RunResult r =
      apptest::run_updraft({"static-soar", "--out", "run", "--plot"}, dir.path(),
                           {"UPDRAFT_GNUPLOT=/nonexistent/gnuplot"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("updraft: note: no figures: cannot run '/nonexistent/gnuplot'"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(apptest::entries(dir.path() / "run"),
            (std::vector<std::string>{".updraft-output", "summary.json", "trajectory.csv"}));
}

TEST(StaticSoarCli, MassTradeStudyAltitudeAndEnergyGainFallWithMass) {
  apptest::ScratchDir dir("trade_mass");
  const apptest::RunResult r =
      apptest::run_updraft({"trade-study", "mass", "--out", "t"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(dir.path() / "t/trade_mass.md"));
  if (apptest::has_gnuplot()) {  // the figure beside the table
    for (const char* ext : {".png", ".pdf", ".svg"}) {
      EXPECT_EQ(apptest::figure_problem(dir.path() / "t" / (std::string("trade_mass") + ext)), "");
    }
  }
  const apptest::CsvTable t = apptest::read_csv_table(dir.path() / "t/trade_mass.csv");
  ASSERT_EQ(t.rows.size(), 7u);
  const int col = t.column("final_altitude_m");
  ASSERT_GE(col, 0);
  auto h = [&](int row) { return std::stod(t.rows[row][col]); };
  // Rows (Table 1-6 order): 0.95, 1.13, 1.36, 0.68 kg at 0.4044 m^2.
  EXPECT_GT(h(3), h(0));
  EXPECT_GT(h(0), h(1));
  EXPECT_GT(h(1), h(2));
  // More wing area at the same mass: higher (rows 5: 0.5055 m^2, 6: 0.38 m^2).
  EXPECT_GT(h(5), h(0));
  EXPECT_GT(h(0), h(6));

  // The potential energy gained, m g (h(120 s) - h(0)) with h(0) = 40 m, falls with mass on the
  // seed's falling branch (0.95 -> 1.13 -> 1.36 kg: 568, 240, -397) and rises with wing area.
  const int gain_col = t.column("pe_gain_j");
  ASSERT_GE(gain_col, 0);
  auto gain = [&](int row) { return std::stod(t.rows[row][gain_col]); };
  const int mass_col = t.column("mass_kg");
  for (int row = 0; row < 7; ++row)
    EXPECT_NEAR(gain(row), std::stod(t.rows[row][mass_col]) * 9.81 * (h(row) - 40.0), 0.05)
        << "row " << row;
  EXPECT_GT(gain(0), gain(1));
  EXPECT_GT(gain(1), gain(2));
  EXPECT_GT(gain(5), gain(0));
  EXPECT_GT(gain(0), gain(6));
}

TEST(StaticSoarCli, DragTradeStudyClimbFollowsThePolar) {
  apptest::ScratchDir dir("trade_drag");
  const apptest::RunResult r =
      apptest::run_updraft({"trade-study", "drag", "--out", "t"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(dir.path() / "t/trade_drag.md"));
  if (apptest::has_gnuplot()) {
    for (const char* ext : {".png", ".pdf", ".svg"}) {
      EXPECT_EQ(apptest::figure_problem(dir.path() / "t" / (std::string("trade_drag") + ext)), "");
    }
  }
  const apptest::CsvTable t = apptest::read_csv_table(dir.path() / "t/trade_drag.csv");
  // 7 CD0 values (6 + the scenario's 0.0179) by 4 efficiencies (3 + the scenario's 0.90).
  ASSERT_EQ(t.rows.size(), 28u);
  auto value = [&](std::size_t row, const char* column) {
    const int c = t.column(column);
    EXPECT_GE(c, 0) << column;
    return std::stod(t.rows[row][c]);
  };
  const double aspect_ratio = 0.9144 * 0.9144 / 0.4044;
  int base_rows = 0;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const double cd0 = value(i, "drag_0"), k = value(i, "drag_induced");
    if (value(i, "scenario_polar") == 1.0) {
      ++base_rows;
      EXPECT_EQ(cd0, 0.0179);
      EXPECT_EQ(k, 0.1711);
    } else {
      EXPECT_NEAR(k, 1.0 / (std::numbers::pi * value(i, "oswald_efficiency") * aspect_ratio),
                  1e-12);
    }
    EXPECT_NEAR(value(i, "max_lift_to_drag"), 0.5 / std::sqrt(cd0 * k), 1e-9);
    // Same thermals, same guidance: the same climb in both (within 0.01 m/s), wherever the
    // glider reaches 200 m and so the second thermal (all but the most draggy polars).
    const bool reached = value(i, "time_to_target_s") > 0.0;
    if (reached) {
      EXPECT_NEAR(value(i, "climb_rate_thermal1_mps"), value(i, "climb_rate_thermal2_mps"), 0.01)
          << "row " << i;
    } else {
      EXPECT_GE(cd0, 0.034) << "row " << i;
    }
    if (i % 7 == 0) continue;
    // Within one efficiency, rows rise in CD0: less L/D, more sink, slower climb, later at 200 m.
    EXPECT_GT(cd0, value(i - 1, "drag_0"));
    EXPECT_LT(value(i, "trim_lift_to_drag"), value(i - 1, "trim_lift_to_drag")) << "row " << i;
    EXPECT_GT(value(i, "trim_sink_mps"), value(i - 1, "trim_sink_mps")) << "row " << i;
    EXPECT_LT(value(i, "climb_rate_thermal1_mps"), value(i - 1, "climb_rate_thermal1_mps"))
        << "row " << i;
    if (reached) {
      EXPECT_GT(value(i, "time_to_target_s"), value(i - 1, "time_to_target_s")) << "row " << i;
    }
  }
  EXPECT_EQ(base_rows, 1);
  // Falling efficiency at the same CD0 (blocks of 7 rows): slower climb.
  for (std::size_t i = 7; i < t.rows.size(); ++i) {
    EXPECT_EQ(value(i, "drag_0"), value(i - 7, "drag_0"));
    EXPECT_LT(value(i, "oswald_efficiency"), value(i - 7, "oswald_efficiency"));
    EXPECT_LT(value(i, "climb_rate_thermal1_mps"), value(i - 7, "climb_rate_thermal1_mps"))
        << "row " << i;
  }
  // The scenario's row is the mission itself: static-soar's summary, bit for bit.
  const apptest::RunResult m = apptest::run_updraft({"static-soar", "--out", "run"}, dir.path());
  ASSERT_EQ(m.code, 0) << m.err;
  std::ifstream in(dir.path() / "run/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    if (value(i, "scenario_polar") != 1.0) continue;
    EXPECT_EQ(value(i, "climb_rate_thermal1_mps"), j["climb_rate_thermal1_mps"].get<double>());
    EXPECT_EQ(value(i, "climb_rate_thermal2_mps"), j["climb_rate_thermal2_mps"].get<double>());
    EXPECT_EQ(value(i, "time_to_target_s"), j["time_to_target_s"].get<double>());
  }
}

TEST(StaticSoarCli, BadInputExitsTwoAndWritesNothing) {
  apptest::ScratchDir dir("static_soar_bad");
  auto expect_usage = [&](const std::vector<std::string>& args, const std::string& fragment) {
    const apptest::RunResult r = apptest::run_updraft(args, dir.path());
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("updraft: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir.path() / "out")) << "nothing half-written";
  };
  expect_usage({"static-soar", "missing.toml", "--out", "out"}, "missing.toml");
  expect_usage({"static-soar", "--bogus"}, "bogus");
  {
    std::ofstream f(dir.path() / "nan.toml");
    f << "[[thermals]]\nx_m = 0.0\n[[thermals]]\nx_m = 350.0\n[start]\nh_m = nan\n";
  }
  expect_usage({"static-soar", "nan.toml", "--out", "out"}, "start.h_m: must be finite, got nan");
  expect_usage({"trade-study", "speed", "--out", "out"}, "speed");
  {
    std::ofstream f(dir.path() / "unstable.toml");
    f << "[[thermals]]\nx_m = 0.0\n[[thermals]]\nx_m = 350.0\n[aerodynamics]\n"
         "yaw_beta = -0.1\n";
  }
  expect_usage({"trade-study", "drag", "--scenario", "unstable.toml", "--out", "out"},
               "unstable.toml: aerodynamics: sixdof: aero.yaw_beta must be > 0");
  expect_usage({"trade-study", "bank", "--scenario", "missing.toml", "--out", "out"},
               "missing.toml");
}

}  // namespace
}  // namespace updraft
