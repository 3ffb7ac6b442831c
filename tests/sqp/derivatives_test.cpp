// Exact derivatives of the receding-horizon model: HyperDual against nested AD, the glider step's
// Jacobian and Hessian against the existing exact AD path (StagewiseDynamics) and numerical
// differences, and the OP2 stage cost against numerical differences.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <utility>

#include "updraft/core/autodiff.hpp"
#include "updraft/core/hyper_dual.hpp"
#include "updraft/core/stagewise.hpp"
#include "updraft/problems/receding_horizon.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft {
namespace {

template <class T>
T test_function(const T& x, const T& y, const T& z) {
  using std::cos;
  using std::exp;
  using std::log;
  using std::sin;
  using std::sqrt;
  return sin(x * y) * exp(z) / (1.0 + x * x) + sqrt(y) * log(z + 2.0) - cos(z) * y / x + 3.0 * x -
         2.0 / y;
}

TEST(HyperDual, MatchesNestedAutodiff) {
  const double v[3] = {0.7, 1.3, -0.4};
  HyperDual<3> hx = HyperDual<3>::variable(v[0], 0), hy = HyperDual<3>::variable(v[1], 1),
               hz = HyperDual<3>::variable(v[2], 2);
  const HyperDual<3> hf = test_function(hx, hy, hz);
  const Jet2<3> jf = test_function(make_variable2<3>(v[0], 0), make_variable2<3>(v[1], 1),
                                   make_variable2<3>(v[2], 2));
  EXPECT_NEAR(hf.v, value_of(jf), 1e-14);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(hf.g[i], jf.derivatives()(i).value(), 1e-13);
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(hf.hessian(i, j), jf.derivatives()(i).derivatives()(j), 1e-12);
  }
}

Scenario scenario(const char* id) { return load_scenario(id); }

struct StepFixture {
  GliderStepModel model;
  std::shared_ptr<const ClosedCycleOcp> ocp;
  std::unique_ptr<StagewiseDynamics> sd;
};

StepFixture make_step_fixture(const Scenario& s) {
  StepFixture f;
  f.model = GliderStepModel(s.glider, s.wind, s.receding_horizon.update_interval_s, 1);
  ClosedCycleModel m;
  m.glider = s.glider;
  m.wind = s.wind;
  OcpInfo info;
  info.state_bounds = Bounds::unbounded(6);
  info.initial_state_bounds = Bounds::unbounded(6);
  info.control_bounds = Bounds::unbounded(2);
  info.control_rate_bounds = Bounds::unbounded(2);
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = Bounds{Vector::Zero(5), Vector::Zero(5)};
  info.path_bounds = Bounds::unbounded(0);
  info.tf_lower = info.tf_upper = s.receding_horizon.update_interval_s;
  f.ocp = std::make_shared<ClosedCycleOcp>(m, info);
  f.sd =
      std::make_unique<StagewiseDynamics>(f.ocp, 1, s.receding_horizon.update_interval_s, Vector());
  return f;
}

std::vector<std::pair<GliderState6, GliderControl2>> sample_points(unsigned seed, int n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-45.0, 45.0), alt(-0.5, 60.0), v(3.0, 16.0),
      ang(-0.6, 0.6), psi(-3.0, 3.0), phi(-1.2, 1.2), cl(-0.1, 1.2);
  std::vector<std::pair<GliderState6, GliderControl2>> out;
  for (int k = 0; k < n; ++k) {
    GliderState6 x;
    x << pos(rng), pos(rng), alt(rng), v(rng), ang(rng), psi(rng);
    GliderControl2 u(phi(rng), cl(rng));
    out.emplace_back(x, u);
  }
  return out;
}

// The HyperDual step Hessian equals the nested-AD Hessian (exact to rounding).
TEST(GliderStepModel, MatchesExactAutodiffHessians) {
  for (const char* id : {"M1", "M2", "M3"}) {
    const Scenario s = scenario(id);
    StepFixture f = make_step_fixture(s);
    auto ws = f.sd->make_workspace();
    StageDerivatives der;
    StageHessian hes;
    for (const auto& [x, u] : sample_points(7, 12)) {
      GliderState6 lambda;
      lambda << 0.3, -0.7, 1.1, 0.4, -2.0, 0.9;
      GliderState6 xn, xn1;
      Eigen::Matrix<double, 6, 6> a, a1;
      Eigen::Matrix<double, 6, 2> b, b1;
      Eigen::Matrix<double, 8, 8> h;
      f.model.step_hessian(x, u, lambda, xn, a, b, h);
      f.model.step_jacobian(x, u, xn1, a1, b1);
      f.sd->linearize(0, x, u, der, ws);
      f.sd->hessian(0, x, u, lambda, 0.0, hes, ws);
      const double hs = 1.0 + hes.xx.cwiseAbs().maxCoeff() + hes.uu.cwiseAbs().maxCoeff();
      EXPECT_LT((xn - der.x_next).cwiseAbs().maxCoeff(), 1e-12) << id;
      EXPECT_LT((xn1 - xn).cwiseAbs().maxCoeff(), 1e-13) << id;
      EXPECT_LT((a - der.a).cwiseAbs().maxCoeff(), 1e-11) << id;
      EXPECT_LT((b - der.b).cwiseAbs().maxCoeff(), 1e-11) << id;
      EXPECT_LT((a1 - a).cwiseAbs().maxCoeff(), 1e-12) << id;
      EXPECT_LT((b1 - b).cwiseAbs().maxCoeff(), 1e-12) << id;
      EXPECT_LT((h.topLeftCorner<6, 6>() - hes.xx).cwiseAbs().maxCoeff(), 1e-10 * hs) << id;
      EXPECT_LT((h.block<2, 6>(6, 0) - hes.ux).cwiseAbs().maxCoeff(), 1e-10 * hs) << id;
      EXPECT_LT((h.block<2, 2>(6, 6) - hes.uu).cwiseAbs().maxCoeff(), 1e-10 * hs) << id;
      EXPECT_LT((h - h.transpose()).cwiseAbs().maxCoeff(), 1e-14 * hs);
    }
  }
}

// The augmented OP2 stage: Jacobian and Hessian of lambda' F and the stage cost derivatives
// against central differences.
// The stage point (z, u) with component k of [z; u] (8 + 2) moved by delta.
std::pair<SoaringStageProblem::VectorX, SoaringStageProblem::VectorU> moved(
    const SoaringStageProblem::VectorX& z, const SoaringStageProblem::VectorU& u, int k,
    double delta) {
  std::pair<SoaringStageProblem::VectorX, SoaringStageProblem::VectorU> p{z, u};
  if (k < 8) {
    p.first(k) += delta;
  } else {
    p.second(k - 8) += delta;
  }
  return p;
}

// Both forms of the boundary functions (eq 142); the previous control puts the rate boundary
// function's arguments at 90 % and 60 % of the rate bounds (where it is steep), alternating sides.
TEST(SoaringStageProblem, DerivativesMatchDifferences) {
  const Scenario s = scenario("M3");
  for (BarrierForm form : {BarrierForm::kInverse, BarrierForm::kLog}) {
    SoaringCostOptions options = soaring_cost_options(s);
    options.barrier_form = form;
    auto pr = std::make_unique<SoaringStageProblem>(
        make_soaring_problem(s)->model(), options, s.receding_horizon.steps,
        s.control_bounds.lower.head<2>(), s.control_bounds.upper.head<2>());
    using P = SoaringStageProblem;
    const Eigen::Vector2d max_step = options.rate_max * s.receding_horizon.update_interval_s;
    ASSERT_TRUE(max_step.allFinite());
    double sign = 1.0;
    for (const auto& [x6, u] : sample_points(11, 6)) {
      P::VectorX z;
      z.head<6>() = x6;
      sign = -sign;
      z.tail<2>() = u - sign * Eigen::Vector2d(0.9 * max_step(0), -0.6 * max_step(1));
      ASSERT_TRUE(std::isfinite(pr->rate_cost(u, z.tail<2>())));
      P::VectorX lambda;
      lambda << 0.5, -0.2, 1.0, 0.3, -1.5, 0.6, 0.8, -0.4;
      P::VectorX zn;
      P::MatrixXX a, hxx;
      P::MatrixXU b;
      P::MatrixUX hux;
      P::MatrixUU huu;
      pr->dynamics_hessian(1, z, u, lambda, zn, a, b, hxx, hux, huu);
      // Gradient of lambda' F by differences of the Jacobian-vector products.
      const double eps = 1e-6;
      Eigen::Matrix<double, 10, 10> hnum;
      auto grad = [&](const P::VectorX& zz, const P::VectorU& uu, Eigen::Matrix<double, 10, 1>& g) {
        P::VectorX zn2;
        P::MatrixXX a2;
        P::MatrixXU b2;
        pr->dynamics_jacobian(1, zz, uu, zn2, a2, b2);
        g.head<8>() = a2.transpose() * lambda;
        g.tail<2>() = b2.transpose() * lambda;
      };
      for (int k = 0; k < 10; ++k) {
        const auto [zp, up] = moved(z, u, k, eps);
        const auto [zm, um] = moved(z, u, k, -eps);
        Eigen::Matrix<double, 10, 1> gp, gm;
        grad(zp, up, gp);
        grad(zm, um, gm);
        hnum.col(k) = (gp - gm) / (2 * eps);
      }
      const double sc = 1.0 + hnum.cwiseAbs().maxCoeff();
      EXPECT_LT((hnum.topLeftCorner<8, 8>() - hxx).cwiseAbs().maxCoeff(), 1e-6 * sc);
      EXPECT_LT((hnum.block<2, 8>(8, 0) - hux).cwiseAbs().maxCoeff(), 1e-6 * sc);
      EXPECT_LT((hnum.block<2, 2>(8, 8) - huu).cwiseAbs().maxCoeff(), 1e-6 * sc);

      // Stage cost.
      pr->set_initial_state(x6 + GliderState6::Constant(0.3), GliderControl2(0.1, 1.0));
      P::VectorX lx;
      P::VectorU lu;
      P::MatrixXX lxx;
      P::MatrixUX lux;
      P::MatrixUU luu;
      const double l = pr->stage_cost_derivatives(3, z, u, lx, lu, lxx, lux, luu);
      EXPECT_NEAR(l, pr->stage_cost(3, z, u), 1e-12);
      auto cost_grad = [&](const P::VectorX& zz, const P::VectorU& uu,
                           Eigen::Matrix<double, 10, 1>& g) {
        P::VectorX gx;
        P::VectorU gu;
        P::MatrixXX t1;
        P::MatrixUX t2;
        P::MatrixUU t3;
        pr->stage_cost_derivatives(3, zz, uu, gx, gu, t1, t2, t3);
        g << gx, gu;
      };
      for (int k = 0; k < 10; ++k) {
        const auto [zp, up] = moved(z, u, k, eps);
        const auto [zm, um] = moved(z, u, k, -eps);
        const double d = (pr->stage_cost(3, zp, up) - pr->stage_cost(3, zm, um)) / (2 * eps);
        const double gk = k < 8 ? lx(k) : lu(k - 8);
        EXPECT_NEAR(gk, d, 1e-6 * (1.0 + std::abs(d))) << k;
        Eigen::Matrix<double, 10, 1> gp, gm;
        cost_grad(zp, up, gp);
        cost_grad(zm, um, gm);
        const Eigen::Matrix<double, 10, 1> hc = (gp - gm) / (2 * eps);
        for (int r = 0; r < 10; ++r) {
          double he;
          if (r < 8 && k < 8)
            he = lxx(r, k);
          else if (r >= 8 && k < 8)
            he = lux(r - 8, k);
          else if (r < 8 && k >= 8)
            he = lux(k - 8, r);
          else
            he = luu(r - 8, k - 8);
          EXPECT_NEAR(he, hc(r), 1e-6 * (1.0 + std::abs(hc(r)))) << r << "," << k;
        }
      }
      // Outside the barrier's domain the cost is +inf.
      P::VectorX slow = z;
      slow(kV) = 2.0;
      EXPECT_TRUE(std::isinf(pr->stage_cost(3, slow, u)));
      EXPECT_TRUE(std::isinf(pr->terminal_cost(slow)));
      EXPECT_TRUE(std::isfinite(pr->stage_cost(0, slow, u)));  // x_0 is given: no barrier on it
      // Outside the rate bounds too, at every stage (stage 0's u_prev is the control being flown).
      P::VectorX jump = z;
      jump(6) = u(0) - 1.01 * max_step(0);
      EXPECT_TRUE(std::isinf(pr->stage_cost(0, jump, u)));
      EXPECT_TRUE(std::isinf(pr->stage_cost(3, jump, u)));
    }
  }
}

// The rate boundary function R of receding_horizon.hpp: its value is eq 142's on the normalized
// rate s = (u - u_prev) / (r_max dt), with the same form as the airspeed barrier; it is finite
// exactly when |fl(u - u_prev) / dt| < r_max (tested across the boundary in steps of one ulp of
// u); stage 0 carries it; rate_limited() leaves a feasible control unchanged and moves an
// infeasible one inside the bounds and onto the control bounds.
TEST(SoaringStageProblem, RateBoundaryFunctionHoldsTheRateBoundsExactly) {
  const Scenario s = scenario("M3");
  const double dt = s.receding_horizon.update_interval_s;
  for (BarrierForm form : {BarrierForm::kInverse, BarrierForm::kLog}) {
    SoaringCostOptions bounded = soaring_cost_options(s), free = bounded;
    bounded.barrier_form = free.barrier_form = form;
    free.rate_max.setConstant(std::numeric_limits<double>::infinity());
    const GliderStepModel model = make_soaring_problem(s)->model();
    const Eigen::Vector2d lo = s.control_bounds.lower.head<2>(),
                          hi = s.control_bounds.upper.head<2>();
    const SoaringStageProblem with(model, bounded, 200, lo, hi), without(model, free, 200, lo, hi);
    const Eigen::Vector2d rmax = bounded.rate_max;
    const double c = bounded.rate_barrier_weight;
    SoaringStageProblem::VectorX z;
    z << 3.0, -4.0, 10.0, 9.0, 0.05, 0.3, 0.4, 0.7;
    const GliderControl2 u_prev = z.tail<2>();
    for (double f0 : {-0.95, -0.3, 0.0, 0.5, 0.99}) {
      const double f1 = -0.7 * f0;
      const GliderControl2 u = u_prev + Eigen::Vector2d(f0 * rmax(0), f1 * rmax(1)) * dt;
      const Eigen::Vector2d sv((u(0) - u_prev(0)) / dt / rmax(0),
                               (u(1) - u_prev(1)) / dt / rmax(1));
      double expected = 0.0;
      for (int j = 0; j < 2; ++j) {
        expected += form == BarrierForm::kInverse
                        ? c / (1.0 + sv(j)) + c / (1.0 - sv(j))
                        : -c * (std::log(1.0 + sv(j)) + std::log(1.0 - sv(j)));
      }
      EXPECT_NEAR(with.rate_cost(u, u_prev), expected, 1e-12 * (1.0 + std::abs(expected))) << f0;
      EXPECT_EQ(without.rate_cost(u, u_prev), 0.0);
      for (int i : {0, 5}) {
        EXPECT_NEAR(with.stage_cost(i, z, u) - without.stage_cost(i, z, u), expected,
                    1e-9 * (1.0 + std::abs(expected)))
            << f0 << " stage " << i;
      }
      EXPECT_EQ(with.rate_limited(u, u_prev), u);  // feasible: kept to the last bit
    }
    // Across the boundary, one ulp of u at a time, on each side and for each control.
    for (int j = 0; j < 2; ++j) {
      for (double side : {1.0, -1.0}) {
        GliderControl2 u = u_prev;
        u(j) = u_prev(j) + side * rmax(j) * dt;
        for (int k = 0; k < 8; ++k) u(j) = std::nextafter(u(j), u_prev(j));
        int finite = 0, infinite = 0;
        for (int k = 0; k < 16; ++k) {
          const double r = (u(j) - u_prev(j)) / dt;
          const bool inside = std::abs(r) < rmax(j);
          EXPECT_EQ(std::isfinite(with.rate_cost(u, u_prev)), inside) << j << " " << k;
          EXPECT_EQ(std::isfinite(with.stage_cost(2, z, u)), inside) << j << " " << k;
          (inside ? finite : infinite) += 1;
          const GliderControl2 limited = with.rate_limited(u, u_prev);
          EXPECT_TRUE(std::isfinite(with.rate_cost(limited, u_prev)));
          if (inside) EXPECT_EQ(limited, u);
          u(j) = std::nextafter(u(j), side * 1e9);
        }
        EXPECT_GT(finite, 0);
        EXPECT_GT(infinite, 0);
      }
    }
    // A far jump is limited to (1 - kRateMargin) r_max dt on its side, then to the control bounds.
    const GliderControl2 far(u_prev(0) - 0.5, u_prev(1) + 0.3);
    const GliderControl2 limited = with.rate_limited(far, u_prev);
    EXPECT_NEAR(limited(0), u_prev(0) - (1.0 - SoaringStageProblem::kRateMargin) * rmax(0) * dt,
                1e-15);
    EXPECT_NEAR(limited(1), u_prev(1) + (1.0 - SoaringStageProblem::kRateMargin) * rmax(1) * dt,
                1e-15);
    const GliderControl2 at_top(1.19, 1.19);
    EXPECT_EQ(with.rate_limited(GliderControl2(1.19, 1.5), at_top)(1), 1.2);
  }
}

// The analytic step derivatives (RK4 chain rule and second-order adjoint on the analytic glider
// Hessian) equal the HyperDual<8> pass over the whole step, for 1 to 5 substeps (5 exercises the
// HyperDual fallback against itself, 1..4 the analytic path), to 1e-10 relative.
TEST(GliderStepModel, AnalyticStepHessianEqualsHyperDual) {
  for (const char* id : {"M1", "M2", "M3"}) {
    const Scenario s = scenario(id);
    for (int substeps : {1, 2, 4, 5}) {
      const GliderStepModel model(s.glider, s.wind, s.receding_horizon.update_interval_s, substeps);
      for (const auto& [x, u] : sample_points(19, 15)) {
        GliderState6 lambda;
        lambda << 0.3, -0.7, 1.1, 0.4, -2.0, 0.9;
        GliderState6 xa, xb, xc;
        Eigen::Matrix<double, 6, 6> aa, ab, ac;
        Eigen::Matrix<double, 6, 2> ba, bb, bc;
        Eigen::Matrix<double, 8, 8> ha, hb;
        model.step_hessian(x, u, lambda, xa, aa, ba, ha);
        model.step_hessian_hyperdual(x, u, lambda, xb, ab, bb, hb);
        model.step_jacobian(x, u, xc, ac, bc);
        const double js = 1.0 + ab.cwiseAbs().maxCoeff() + bb.cwiseAbs().maxCoeff();
        const double hs = 1.0 + hb.cwiseAbs().maxCoeff();
        EXPECT_LT((xa - xb).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + xb.norm())) << id;
        EXPECT_LT((xc - xb).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + xb.norm())) << id;
        EXPECT_LT((aa - ab).cwiseAbs().maxCoeff(), 1e-12 * js) << id << " " << substeps;
        EXPECT_LT((ba - bb).cwiseAbs().maxCoeff(), 1e-12 * js) << id << " " << substeps;
        EXPECT_LT((ac - ab).cwiseAbs().maxCoeff(), 1e-12 * js) << id << " " << substeps;
        EXPECT_LT((bc - bb).cwiseAbs().maxCoeff(), 1e-12 * js) << id << " " << substeps;
        EXPECT_LT((ha - hb).cwiseAbs().maxCoeff(), 1e-10 * hs) << id << " " << substeps;
        EXPECT_EQ((ha - ha.transpose()).cwiseAbs().maxCoeff(), 0.0);
      }
    }
  }
}

// The analytic step Hessian against central differences of the analytic Jacobian (1e-6).
TEST(GliderStepModel, AnalyticStepHessianMatchesDifferences) {
  const Scenario s = scenario("M3");
  const GliderStepModel model(s.glider, s.wind, s.receding_horizon.update_interval_s, 1);
  GliderState6 lambda;
  lambda << -0.4, 0.8, 1.3, -0.6, 1.7, 0.2;
  for (const auto& [x, u] : sample_points(23, 8)) {
    GliderState6 xn;
    Eigen::Matrix<double, 6, 6> a;
    Eigen::Matrix<double, 6, 2> b;
    Eigen::Matrix<double, 8, 8> h, hnum;
    model.step_hessian(x, u, lambda, xn, a, b, h);
    const double eps = 1e-6;
    for (int k = 0; k < 8; ++k) {
      GliderState6 xp = x, xm = x;
      GliderControl2 up = u, um = u;
      if (k < 6) {
        xp(k) += eps;
        xm(k) -= eps;
      } else {
        up(k - 6) += eps;
        um(k - 6) -= eps;
      }
      Eigen::Matrix<double, 6, 6> ap, am;
      Eigen::Matrix<double, 6, 2> bp, bm;
      GliderState6 t;
      model.step_jacobian(xp, up, t, ap, bp);
      model.step_jacobian(xm, um, t, am, bm);
      hnum.col(k).head<6>() = (ap - am).transpose() * lambda / (2 * eps);
      hnum.col(k).tail<2>() = (bp - bm).transpose() * lambda / (2 * eps);
    }
    EXPECT_LT((h - hnum).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + hnum.cwiseAbs().maxCoeff()));
  }
}

TEST(SoaringCostOptions, ValidateNamesFieldAndValue) {
  SoaringCostOptions c;
  c.barrier_weight = -1.0;
  try {
    c.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SoaringCostOptions.barrier_weight must be > 0, got -1"),
              std::string::npos)
        << e.what();
  }
  c = SoaringCostOptions{};
  c.airspeed_max_mps = 2.0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = SoaringCostOptions{};
  c.rate_max(1) = 0.0;
  try {
    c.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "SoaringCostOptions.rate_max[1] (CL rate, 1/s) must be > 0, got 0");
  }
  c = SoaringCostOptions{};
  c.rate_barrier_weight = -0.5;
  try {
    c.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "SoaringCostOptions.rate_barrier_weight must be > 0, got -0.5");
  }
}

// The problem's batches (dynamics_forward_batch / dynamics_hessian_batch: eight stages in SIMD
// lanes in an AVX-512 build) give dynamics_jacobian's A, B and dynamics_hessian's blocks to the
// last bit, for full and partial batches, on M1's and M3's model winds.
TEST(SoaringStageProblem, BatchesEqualTheOneStageDerivativesToTheLastBit) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (const char* id : {"M1", "M3"}) {
    auto pr = make_soaring_problem(scenario(id));
    const int width = pr->batch_width();
    if (width == 1) GTEST_SKIP() << "no batches in this build";
    auto ws = pr->make_batch_workspace();
    ASSERT_TRUE(ws);
    using P = SoaringStageProblem;
    for (int count : {width, 3, 1}) {
      std::vector<P::VectorX> x(count), lambda(count);
      std::vector<P::VectorU> u(count);
      for (int k = 0; k < count; ++k) {
        x[k] << 10.0 * noise(rng), 10.0 * noise(rng), 50.0 + 20.0 * noise(rng), 10.0 + noise(rng),
            0.2 * noise(rng), noise(rng), 0.3 * noise(rng), 0.8;
        u[k] << 0.5 * noise(rng), 0.9 + 0.1 * noise(rng);
        for (int r = 0; r < 8; ++r) lambda[k](r) = noise(rng);
      }
      std::vector<P::MatrixXX> a(count), hxx(count);
      std::vector<P::MatrixXU> b(count);
      std::vector<P::MatrixUX> hux(count);
      std::vector<P::MatrixUU> huu(count);
      std::vector<P::MatrixXX*> pa(count);
      std::vector<P::MatrixXU*> pb(count);
      for (int k = 0; k < count; ++k) pa[k] = &a[k], pb[k] = &b[k];
      pr->dynamics_forward_batch(40, count, x.data(), u.data(), *ws, pa.data(), pb.data());
      pr->dynamics_hessian_batch(40, count, *ws, lambda.data(), hxx.data(), hux.data(), huu.data());
      for (int k = 0; k < count; ++k) {
        P::VectorX zn;
        P::MatrixXX a1, hxx1;
        P::MatrixXU b1;
        P::MatrixUX hux1;
        P::MatrixUU huu1;
        pr->dynamics_hessian(40 + k, x[k], u[k], lambda[k], zn, a1, b1, hxx1, hux1, huu1);
        EXPECT_EQ(a[k], a1) << id << " count " << count << " stage " << k;
        EXPECT_EQ(b[k], b1) << id << " count " << count << " stage " << k;
        EXPECT_EQ(hxx[k], hxx1) << id << " count " << count << " stage " << k;
        EXPECT_EQ(hux[k], hux1) << id << " count " << count << " stage " << k;
        EXPECT_EQ(huu[k], huu1) << id << " count " << count << " stage " << k;
      }
    }
  }
}

}  // namespace
}  // namespace updraft
