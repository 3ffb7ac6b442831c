// The point-mass glider: exact derivatives, the energy identity of MODELS.md section 2, a steady
// glide, and the closed-cycle transcription's adjoint gradient.

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <random>
#include <variant>

#include "core/derivative_check.hpp"
#include "problems/glider_fixtures.hpp"
#include "updraft/core/multiple_shooting.hpp"
#include "updraft/core/penalty.hpp"
#include "updraft/core/rk4.hpp"

namespace updraft::testing {
namespace {

// Random states spread over the thermal and the gradient layer, away from the thermal centre.
std::vector<Vector> sample_stage_points(int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-60, 60), uh(30, 80), uv(4, 20), ug(-0.6, 0.6),
      up(-3, 3), uphi(-1.5, 1.5), ucl(-0.2, 1.2);
  std::vector<Vector> points;
  while (static_cast<int>(points.size()) < count) {
    Vector z(9);
    z << 0.0, ux(rng), ux(rng), uh(rng), uv(rng), ug(rng), up(rng), uphi(rng), ucl(rng);
    if (std::hypot(z(1), z(2)) < 2.0) continue;
    points.push_back(z);
  }
  return points;
}

// M3's wind with the thermal off-centre: the Table 3-6 cosine thermal at (3, -4) m and the
// Table 3-8 gradient (-1..100 m, 0 -> 12 m/s), both with the given smoothing; the gradient's shape A.
WindField cosine_and_gradient(double smoothing_m, double shape) {
  WindField w;
  CosineThermal c;
  c.x_center_m = 3.0;
  c.y_center_m = -4.0;
  c.smoothing_m = smoothing_m;
  w.add(c);
  WindGradient g;
  g.h_min_m = -1.0;
  g.h_max_m = 100.0;
  g.w_min_mps = 0.0;
  g.w_max_mps = 12.0;
  g.shape = shape;
  g.smoothing_m = smoothing_m;
  w.add(g);
  return w;
}

class GliderDerivatives : public ::testing::TestWithParam<bool> {};

TEST_P(GliderDerivatives, JacobianAndHessianMatchCentralDifferences) {
  const bool s2 = GetParam();
  for (double smoothing : {0.0, 0.1}) {
    auto ocp = make_cycle_ocp(s2, smoothing);
    const Vector none(0);
    auto f = [&](const Vector& z) {
      Vector out(6);
      ocp->dynamics(z(0), z.segment(1, 6), z.segment(7, 2), none, out);
      return out;
    };
    const Vector mu = (Vector(6) << 0.3, -0.7, 1.1, 0.5, -0.9, 0.2).finished();
    auto g = [&](const Vector& z) {
      Vector xd(6);
      Matrix j(6, 9);
      ocp->dynamics_jacobian(z(0), z.segment(1, 6), z.segment(7, 2), none, xd, j);
      return Vector(j.transpose() * mu);
    };
    for (const Vector& z : sample_stage_points(25, s2 ? 7 : 3)) {
      // The exact model's kinks (gradient clamps at 40 and 70 m) are avoided by the samples only
      // statistically; skip points within 0.01 m of them.
      if (s2 && (std::abs(z(3) - 40.0) < 0.01 || std::abs(z(3) - 70.0) < 0.01)) continue;
      Vector xd(6);
      Matrix jac(6, 9);
      ocp->dynamics_jacobian(z(0), z.segment(1, 6), z.segment(7, 2), none, xd, jac);
      EXPECT_LT((xd - f(z)).norm(), 1e-12);
      expect_matrix_near(jac, central_jacobian(f, z), 1e-6, 1e-8, "glider df/dz");
      Matrix hess(9, 9);
      ocp->dynamics_hessian(z(0), z.segment(1, 6), z.segment(7, 2), none, mu, hess);
      expect_matrix_near(hess, central_jacobian(g, z), 1e-6, 1e-7, "glider d2(mu'f)/dz2");
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Scenarios, GliderDerivatives, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "S2" : "S1"; });

// The RK4 bodies unrolled for the glider's sizes (nx = 6, nu = 2, np = 0) against the general
// ones, on S1 and S2 and on a penalized S1 (running cost): value, Jacobian, Hessian of
// lambda' x_next + lambda_q q, and the adjoint, agreeing to 1e-12 relative.
TEST(Rk4, FixedSizeKernelsEqualTheGeneralOnesOnTheGlider) {
  for (int variant = 0; variant < 3; ++variant) {
    std::shared_ptr<const Ocp> ocp = make_cycle_ocp(variant == 1);
    if (variant == 2) {
      PenaltyWeights w;
      w.boundary = Vector::Constant(ocp->dimensions().nb, 3.0);
      w.state = Vector::Constant(6, 0.0);
      w.state(3) = 100.0;  // the airspeed box, as the direct-shooting penalty has it
      w.path = Vector::Zero(ocp->dimensions().nc);
      ocp = std::make_shared<PenaltyOcp>(ocp, w);
    }
    SCOPED_TRACE("variant " + std::to_string(variant));
    const Rk4Integrator fixed(ocp.get(), 200), general(ocp.get(), 200, Rk4Kernels::kGeneral);
    ASSERT_TRUE(fixed.fixed_size_kernels());
    ASSERT_FALSE(general.fixed_size_kernels());
    // A point with every airspeed-box penalty active (V outside [3, 30] on some stages).
    const Vector x = (Vector(6) << 5.0, 20.0, 50.0, 2.9, 0.05, 0.3).finished();
    const Vector ua = Eigen::Vector2d(0.7, 1.0), ub = Eigen::Vector2d(0.6, 1.1),
                 uc = Eigen::Vector2d(0.5, 1.2), p(0);
    const Vector lambda = (Vector(6) << 0.3, -0.2, 1.0, 0.5, -0.7, 0.1).finished();
    Rk4Scratch s1, s2;
    Rk4StepJacobian j1, j2;
    const int m = fixed.layout().size;
    Matrix h1(m, m), h2(m, m);
    fixed.step_hessian(17, 19.5, x, ua, ub, uc, p, lambda, 0.8, h1, s1, &j1);
    general.step_hessian(17, 19.5, x, ua, ub, uc, p, lambda, 0.8, h2, s2, &j2);
    const auto close = [](const Matrix& a, const Matrix& b) {
      return (a - b).lpNorm<Eigen::Infinity>() <= 1e-12 * std::max(1.0, b.lpNorm<Eigen::Infinity>());
    };
    EXPECT_TRUE(close(j1.x_next, j2.x_next));
    EXPECT_NEAR(j1.quadrature, j2.quadrature, 1e-12 * std::max(1.0, std::abs(j2.quadrature)));
    EXPECT_TRUE(close(j1.jacobian, j2.jacobian)) << (j1.jacobian - j2.jacobian).norm();
    EXPECT_TRUE(close(h1, h2)) << (h1 - h2).norm();
    fixed.step_jacobian(17, 19.5, x, ua, ub, uc, p, j1, s1);
    general.step_jacobian(17, 19.5, x, ua, ub, uc, p, j2, s2);
    EXPECT_TRUE(close(j1.jacobian, j2.jacobian));
    Rk4StepRecord r1, r2, sr1, sr2;
    Vector x1(6), x2(6), a1(m), a2(m);
    double q1 = 0.0, q2 = 0.0;
    fixed.step_record(17, 19.5, x, ua, ub, uc, p, x1, &q1, r1, s1);
    general.step_record(17, 19.5, x, ua, ub, uc, p, x2, &q2, r2, s2);
    fixed.step_adjoint(17, r1, lambda, 0.8, a1, sr1);
    general.step_adjoint(17, r2, lambda, 0.8, a2, sr2);
    EXPECT_TRUE(close(a1, a2)) << (a1 - a2).transpose();
    // The adjoint is the Jacobian's transpose times the weights.
    Vector weights(7);
    weights << lambda, 0.8;
    EXPECT_TRUE(close(a1, j2.jacobian.transpose() * weights));
  }
}

TEST(Glider, EnergyIdentityHoldsExactly) {
  for (bool s2 : {false, true}) {
    auto ocp = make_cycle_ocp(s2);
    const auto& model = ocp->model();
    for (const Vector& z : sample_stage_points(50, 11)) {
      const Eigen::Matrix<double, 6, 1> x = z.segment(1, 6);
      const Eigen::Matrix<double, 2, 1> u = z.segment(7, 2);
      Vector xd(6);
      ocp->dynamics(0.0, x, u, Vector(0), xd);
      const double edot = model.glider.gravity_mps2 * xd(kH) + x(kV) * xd(kV);
      const GliderEnergy e = glider_energy(model.glider, model.wind, 0.0, x, u);
      EXPECT_NEAR(edot, e.rate_by_identity, 1e-10 * std::max(1.0, std::abs(edot)));
    }
  }
}

TEST(Glider, SteadyGlideInStillAirIsAnEquilibrium) {
  // Wings level, CL = 0.6: L = m g cos(gamma), D = -m g sin(gamma) gives tan(gamma) = -CD/CL and
  // V^2 = 2 m g cos(gamma) / (rho S CL).
  ClosedCycleModel m;
  auto ocp = std::make_shared<ClosedCycleOcp>(m, closed_cycle_info());
  const GliderParameters& g = m.glider;
  const double cl = 0.6, cd = g.cd0 + g.induced_drag_factor() * cl * cl;
  const double gamma = std::atan(-cd / cl);
  const double v = std::sqrt(2 * g.mass_kg * g.gravity_mps2 * std::cos(gamma) /
                             (g.air_density_kgpm3 * g.wing_area_m2 * cl));
  Vector x(6), u(2), xd(6);
  x << 0, 0, 50, v, gamma, 0.3;
  u << 0.0, cl;
  ocp->dynamics(0.0, x, u, Vector(0), xd);
  EXPECT_NEAR(xd(kV), 0.0, 1e-12);
  EXPECT_NEAR(xd(kGamma), 0.0, 1e-12);
  EXPECT_NEAR(xd(kPsi), 0.0, 1e-12);
  EXPECT_NEAR(xd(kH), v * std::sin(gamma), 1e-12);
  // Glide ratio at this CL, and (L/D)max = 38 at CL = sqrt(CD0 / k).
  const double cl_best = std::sqrt(g.cd0 / g.induced_drag_factor());
  EXPECT_NEAR(cl_best / (2 * g.cd0), 38.0, 1e-9);
  EXPECT_NEAR(g.induced_drag_factor(), 0.0173130, 1e-7);
}

TEST(ClosedCycle, AdjointGradientMatchesDifferencesOnS1AndS2) {
  for (bool s2 : {false, true}) {
    auto ocp = make_cycle_ocp(s2, 0.1);
    SingleShooting ss(ocp, cycle_controls(s2), 200);
    EXPECT_EQ(ss.num_variables(), s2 ? 55 : 36);
    const Vector v = cycle_guess(ss, s2);
    auto ws = ss.make_workspace();
    Vector grad(v.size());
    ss.objective_gradient(v, grad, ws);
    auto obj = [&](const Vector& vv) {
      auto w2 = ss.make_workspace();
      return Vector::Constant(1, ss.objective(vv, w2));
    };
    // The objective is O(50 m): a step of 1e-4 balances truncation (O(h^2)) against round-off.
    expect_matrix_near(grad.transpose(), central_jacobian(obj, v, 1e-4), 1e-6, 1e-8,
                       s2 ? "S2 dJ/dv" : "S1 dJ/dv");
    Vector b(5);
    Matrix jb(5, v.size());
    ss.boundary_jacobian(v, b, jb, ws);
    auto bf = [&](const Vector& vv) {
      auto w2 = ss.make_workspace();
      ss.objective(vv, w2);
      return Vector(w2.b);
    };
    expect_matrix_near(jb, central_jacobian(bf, v, 1e-4), 1e-6, 1e-8, s2 ? "S2 db/dv" : "S1 db/dv");
  }
}
}  // namespace
}  // namespace updraft::testing

namespace updraft::testing {
namespace {

// The multiple-shooting Jacobian and Lagrangian Hessian of the S2 cycle (the structured RK4
// step derivatives, core/src/rk4.cpp) against central differences of the exact first derivatives.
// 30 steps keep the differencing short; the S2 guess flies through the thermal and the gradient.
TEST(ClosedCycle, MultipleShootingDerivativesMatchDifferencesOnS2) {
  auto ocp = make_cycle_ocp(true, 0.1);
  SingleShooting ss(ocp, cycle_controls(true), 30);
  MultipleShooting ms(ocp, cycle_controls(true), 30, StagePathBounds::kNodesAndStages);
  Vector z = ms.from_single_shooting(ss, cycle_guess(ss, true));
  // The guess's CL is flat at its bound, where the control-bound rows (segment maxima) are not
  // differentiable: every point of the segment is a maximizer. Move the control parameters off
  // such ties.
  for (int i = 0; i < ms.controls().num_parameters(); ++i)
    z(ms.theta_offset() + i) += 0.1 * std::sin(1.7 * i + 0.3);
  auto ws = ms.make_workspace();
  Vector jv(ms.jacobian_rows().size());
  ms.jacobian_values(z, jv, ws);
  Matrix jac = Matrix::Zero(ms.num_constraints(), ms.num_variables());
  for (size_t i = 0; i < jv.size(); ++i) jac(ms.jacobian_rows()[i], ms.jacobian_cols()[i]) += jv(i);
  auto constraints = [&](const Vector& zz) {
    auto w2 = ms.make_workspace();
    Vector g(ms.num_constraints());
    ms.constraints(zz, g, w2);
    return g;
  };
  expect_matrix_near(jac, central_jacobian(constraints, z, 1e-5), 1e-6, 1e-7, "S2 MS dg/dz");

  const double sigma = -0.9;
  Vector lambda(ms.num_constraints());
  for (int i = 0; i < lambda.size(); ++i) lambda(i) = std::cos(0.37 * i + 0.1);
  Vector hv(ms.hessian_rows().size());
  ms.hessian_values(z, sigma, lambda, hv, ws);
  Matrix hess = Matrix::Zero(ms.num_variables(), ms.num_variables());
  for (size_t i = 0; i < hv.size(); ++i) {
    const int r = ms.hessian_rows()[i], c = ms.hessian_cols()[i];
    hess(r, c) += hv(i);
    if (r != c) hess(c, r) += hv(i);
  }
  auto lagrangian_gradient = [&](const Vector& zz) {
    auto w2 = ms.make_workspace();
    Vector g(zz.size());
    ms.objective_gradient(zz, g, w2);
    Vector jj(ms.jacobian_rows().size());
    ms.jacobian_values(zz, jj, w2);
    Vector out = sigma * g;
    for (size_t i = 0; i < jj.size(); ++i)
      out(ms.jacobian_cols()[i]) += lambda(ms.jacobian_rows()[i]) * jj(i);
    return out;
  };
  expect_matrix_near(hess, central_jacobian(lagrangian_gradient, z, 1e-5), 1e-5, 1e-6,
                     "S2 MS Hessian of the Lagrangian");
}

TEST(Glider, AnalyticJacobianEqualsAutomaticDifferentiation) {
  for (bool s2 : {false, true})
    for (double smoothing : {0.0, 0.1}) {
      auto ocp = make_cycle_ocp(s2, smoothing);
      const AutoDiffOcp<ClosedCycleModel> ad(ocp->model(), ocp->info());
      for (const Vector& z : sample_stage_points(40, 5)) {
        Vector xa(6), xb(6);
        Matrix ja(6, 9), jb(6, 9);
        ocp->dynamics_jacobian(z(0), z.segment(1, 6), z.segment(7, 2), Vector(0), xa, ja);
        ad.dynamics_jacobian(z(0), z.segment(1, 6), z.segment(7, 2), Vector(0), xb, jb);
        EXPECT_LT((xa - xb).norm(), 1e-12 * (1.0 + xb.norm()));
        expect_matrix_near(ja, jb, 1e-11, 1e-13, "analytic vs AD Jacobian");
      }
    }
}

// The analytic Hessian of mu' f (GliderPointDerivatives, used by ClosedCycleOcp::dynamics_hessian)
// equals AutoDiffOcp's nested-AD Hessian to rounding, for every wind model (Allen with and
// without smoothing, cosine thermals round / oval / distance decay, gradient, uniform wind).
TEST(Glider, AnalyticHessianEqualsNestedAutomaticDifferentiation) {
  std::vector<std::pair<std::string, WindField>> winds;
  for (bool s2 : {false, true})
    for (double smoothing : {0.0, 0.1})
      winds.emplace_back(std::string(s2 ? "S2" : "S1") + (smoothing > 0 ? " smooth" : ""),
                         make_cycle_ocp(s2, smoothing)->model().wind);
  winds.emplace_back("cosine + gradient", cosine_and_gradient(0.0, 1.0));
  {
    WindField w;
    CosineThermal c;
    c.ellipticity = 0.7;
    c.decay_form = CosineDecay::kDistance;
    c.decay = -0.005;
    c.smoothing_m = 0.5;
    w.add(c);
    UniformWind uw;
    uw.speed_mps = 3.0;
    uw.direction_rad = 0.4;
    w.add(uw);
    winds.emplace_back("oval distance-decay + uniform", w);
  }
  const Vector mu = (Vector(6) << 0.3, -0.7, 1.1, 0.5, -0.9, 0.2).finished();
  for (const auto& [name, wind] : winds) {
    ClosedCycleModel m;
    m.wind = wind;
    const ClosedCycleOcp analytic(m, closed_cycle_info());
    const AutoDiffOcp<ClosedCycleModel> ad(m, closed_cycle_info());
    for (const Vector& z : sample_stage_points(40, 11)) {
      Matrix ha(9, 9), hb(9, 9);
      analytic.dynamics_hessian(z(0), z.segment(1, 6), z.segment(7, 2), Vector(0), mu, ha);
      ad.dynamics_hessian(z(0), z.segment(1, 6), z.segment(7, 2), Vector(0), mu, hb);
      // 1e-10 relative to the Hessian's scale.
      const double scale = 1.0 + hb.cwiseAbs().maxCoeff();
      EXPECT_LT((ha - hb).cwiseAbs().maxCoeff(), 1e-10 * scale) << name;
      EXPECT_LT((ha - ha.transpose()).cwiseAbs().maxCoeff(), 1e-14 * scale) << name;
      // The Jacobian of the same point equals the AD Jacobian.
      GliderPointDerivatives d;
      d.evaluate(m.glider, m.wind, z.segment(1, 6), z.segment(7, 2));
      Vector xb(6);
      Matrix jb(6, 9);
      ad.dynamics_jacobian(z(0), z.segment(1, 6), z.segment(7, 2), Vector(0), xb, jb);
      EXPECT_LT((d.xdot() - xb).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + xb.norm())) << name;
      EXPECT_LT((Matrix(d.jacobian()) - jb).cwiseAbs().maxCoeff(),
                1e-11 * (1.0 + jb.cwiseAbs().maxCoeff()))
          << name;
    }
  }
}

// hessian_xu (the RK4 second-order adjoint's form, variables [x, u]) is hessian()'s bottom-right
// 8 x 8 block to the last bit, and hessian()'s row and column of t are zero, for every wind model.
TEST(Glider, HessianWithoutTimeIsTheFullHessiansBlockBitForBit) {
  std::vector<WindField> winds;
  for (bool s2 : {false, true})
    for (double smoothing : {0.0, 0.1}) winds.push_back(make_cycle_ocp(s2, smoothing)->model().wind);
  winds.push_back(cosine_and_gradient(0.0, 1.0));
  winds.push_back(cosine_and_gradient(2.0, 0.6));
  const Eigen::Matrix<double, 6, 1> mu =
      (Eigen::Matrix<double, 6, 1>() << 0.3, -0.7, 1.1, 0.5, -0.9, 0.2).finished();
  const GliderParameters glider;
  int compared = 0;
  for (const WindField& wind : winds) {
    for (const Vector& z : sample_stage_points(20, 7)) {
      GliderPointDerivatives d;
      d.evaluate(glider, wind, z.segment(1, 6), z.segment(7, 2));
      GliderPointDerivatives::Mat99 full;
      GliderPointDerivatives::Mat88 xu;
      full.setConstant(-1.0);
      xu.setConstant(-1.0);
      d.hessian(mu, full);
      d.hessian_xu(mu, xu);
      ASSERT_TRUE(full.allFinite());
      EXPECT_EQ(full.row(0).cwiseAbs().maxCoeff(), 0.0);
      EXPECT_EQ(full.col(0).cwiseAbs().maxCoeff(), 0.0);
      for (int i = 0; i < 8; ++i) {
        for (int j = 0; j < 8; ++j) {
          EXPECT_EQ(std::bit_cast<std::uint64_t>(xu(i, j)),
                    std::bit_cast<std::uint64_t>(full(i + 1, j + 1)))
              << i << "," << j;
        }
      }
      EXPECT_GT(xu.cwiseAbs().maxCoeff(), 0.0);
      ++compared;
    }
  }
  EXPECT_EQ(compared, 6 * 20);
}

// The smoothed cosine thermal (blend at the cut-off rg^2 = 3 rT^2) and the smoothed wind gradient
// (blends at h_min and h_max) take GliderPointDerivatives' hand-derived paths: at points inside
// the blends their f, Jacobian and Hessian equal nested AD through the templated wind models.
TEST(Glider, SmoothedWindFastPathsEqualNestedAutomaticDifferentiation) {
  // Blends about 2 m wide (in rg around rT sqrt(3) = 51.96 m, and in h); a curved gradient profile
  // (shape 0.6), so the blend's second derivative meets P''.
  const WindField w = cosine_and_gradient(2.0, 0.6);
  const CosineThermal& c = std::get<CosineThermal>(w.components()[0]);
  const WindGradient& g = std::get<WindGradient>(w.components()[1]);
  ClosedCycleModel m;
  m.wind = w;
  const ClosedCycleOcp analytic(m, closed_cycle_info());
  const AutoDiffOcp<ClosedCycleModel> ad(m, closed_cycle_info());
  const Vector mu = (Vector(6) << 0.3, -0.7, 1.1, 0.5, -0.9, 0.2).finished();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uang(-3.1, 3.1), urg(-2.5, 2.5), uh(-2.5, 2.5);
  int in_thermal_blend = 0, in_gradient_blend = 0;
  for (int k = 0; k < 40; ++k) {
    const double rg = std::sqrt(3.0) * c.radius_m + urg(rng), ang = uang(rng);
    const double dh = uh(rng), h = (k % 2 == 0 ? g.h_min_m : g.h_max_m) + dh;
    in_thermal_blend += std::abs(rg - std::sqrt(3.0) * c.radius_m) < 1.5;
    in_gradient_blend += std::abs(dh) < g.smoothing_m;
    Vector z(9);
    z << 0.0, c.x_center_m + rg * std::cos(ang), c.y_center_m + rg * std::sin(ang), h,
        8.0 + 0.2 * k, 0.3 * std::sin(k), 0.1 * k, 0.5 * std::cos(k), 0.8;
    Matrix ha(9, 9), hb(9, 9);
    analytic.dynamics_hessian(z(0), z.segment(1, 6), z.segment(7, 2), Vector(0), mu, ha);
    ad.dynamics_hessian(z(0), z.segment(1, 6), z.segment(7, 2), Vector(0), mu, hb);
    const double scale = 1.0 + hb.cwiseAbs().maxCoeff();
    EXPECT_LT((ha - hb).cwiseAbs().maxCoeff(), 1e-10 * scale) << "point " << k;
    GliderPointDerivatives d;
    d.evaluate(m.glider, m.wind, z.segment(1, 6), z.segment(7, 2));
    Vector xb(6);
    Matrix jb(6, 9);
    ad.dynamics_jacobian(z(0), z.segment(1, 6), z.segment(7, 2), Vector(0), xb, jb);
    EXPECT_LT((d.xdot() - xb).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + xb.norm())) << "point " << k;
    EXPECT_LT((Matrix(d.jacobian()) - jb).cwiseAbs().maxCoeff(),
              1e-11 * (1.0 + jb.cwiseAbs().maxCoeff()))
        << "point " << k;
  }
  // The samples really exercise the blends.
  EXPECT_GE(in_thermal_blend, 15);
  EXPECT_GE(in_gradient_blend, 25);
}

}  // namespace
}  // namespace updraft::testing
