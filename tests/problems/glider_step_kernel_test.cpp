// The step kernel (glider_step_kernel.hpp): on double against GliderStepModel, and on eight
// lanes against the same kernel on double, to the last bit.
#include <gtest/gtest.h>

#include <random>

#include "glider_lanes.hpp"
#include "updraft/problems/receding_horizon.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft {
namespace {

constexpr int kLanes = 8;

// The scenarios' model winds (smoothed) and plant winds (exact); two thermals and a gradient; then
// components off the analytic fast paths: a third thermal, a cosine thermal with exp(f rg) decay,
// an Allen thermal, uniform wind.
std::vector<WindField> winds() {
  std::vector<WindField> out;
  for (const char* id : {"M1", "M2", "M3"}) {
    const Scenario s = load_scenario(id);
    out.push_back(make_soaring_problem(s)->model().wind());
    out.push_back(s.wind);
  }
  WindField two = out.back();
  CosineThermal second;
  second.x_center_m = 30.0;
  second.y_center_m = -20.0;
  second.radius_m = 40.0;
  second.smoothing_m = 0.5;
  two.add(second);
  out.push_back(two);
  WindField more = two;
  CosineThermal third;
  third.x_center_m = -40.0;
  third.radius_m = 30.0;
  more.add(third);
  CosineThermal cone;
  cone.decay_form = CosineDecay::kDistance;
  cone.decay = -0.02;
  cone.y_center_m = 50.0;
  more.add(cone);
  AllenThermal allen;
  allen.x_center_m = 20.0;
  more.add(allen);
  UniformWind uniform;
  uniform.speed_mps = 2.0;
  uniform.direction_rad = 0.7;
  more.add(uniform);
  out.push_back(more);
  return out;
}

struct Sample {
  GliderState6 x[kLanes];
  GliderControl2 u[kLanes];
};

Sample random_sample(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> xy(-150.0, 150.0), h(-20.0, 250.0), v(4.0, 28.0),
      gam(-1.0, 1.0), psi(-7.0, 7.0), phi(-2.2, 2.2), cl(-0.2, 1.2);
  Sample s;
  for (int l = 0; l < kLanes; ++l) {
    s.x[l] << xy(rng), xy(rng), h(rng), v(rng), gam(rng), psi(rng);
    s.u[l] << phi(rng), cl(rng);
  }
  return s;
}

// The kernel on double against one HyperDual<8> pass over the whole step
// (GliderStepModel::step_hessian_hyperdual), on every wind of winds().
TEST(GliderStepKernel, MatchesTheHyperDualStepDerivatives) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> mu(0.0, 3.0);
  const Scenario m1 = load_scenario("M1");
  for (const WindField& wind : winds()) {
    for (int substeps : {1, 3}) {
      const GliderStepModel model(m1.glider, wind, 0.05, substeps);
      auto f = std::make_unique<StepKernelForward<double>>();
      for (int trial = 0; trial < 50; ++trial) {
        const Sample s = random_sample(rng);
        GliderState6 lam;
        for (int r = 0; r < 6; ++r) lam(r) = mu(rng);
        GliderState6 xn;
        Eigen::Matrix<double, 6, 6> a;
        Eigen::Matrix<double, 6, 2> b;
        Eigen::Matrix<double, 8, 8> h;
        model.step_hessian_hyperdual(s.x[0], s.u[0], lam, xn, a, b, h);
        double x1[6], u1[2], lam1[6], h1[8][8];
        for (int r = 0; r < 6; ++r) x1[r] = s.x[0](r), lam1[r] = lam(r);
        for (int r = 0; r < 2; ++r) u1[r] = s.u[0](r);
        step_kernel_forward(model.glider(), wind, model.dt(), substeps, x1, u1, *f);
        step_kernel_hessian(model.dt(), substeps, *f, lam1, h1);
        for (int r = 0; r < 6; ++r) {
          EXPECT_NEAR(f->x_next[r], xn(r), 1e-12 * (1.0 + std::abs(xn(r))));
          for (int c = 0; c < 6; ++c)
            EXPECT_NEAR(f->step_jacobian[r][c], a(r, c), 1e-10 * (1.0 + std::abs(a(r, c))));
          for (int c = 0; c < 2; ++c)
            EXPECT_NEAR(f->step_jacobian[r][6 + c], b(r, c), 1e-10 * (1.0 + std::abs(b(r, c))));
        }
        for (int r = 0; r < 8; ++r)
          for (int c = 0; c < 8; ++c)
            EXPECT_NEAR(h1[r][c], h(r, c), 1e-9 * (1.0 + h.cwiseAbs().maxCoeff()));
      }
    }
  }
}

#if defined(UPDRAFT_HAVE_GLIDER_LANES)
TEST(GliderLanes, StepForwardAndHessianEqualTheOneStepPathToTheLastBit) {
  using lanes::D;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> mu(0.0, 3.0);
  const Scenario m1 = load_scenario("M1");
  for (const WindField& wind : winds()) {
    for (int substeps : {1, 2}) {
      const GliderStepModel model(m1.glider, wind, 0.05, substeps);
      auto f = std::make_unique<StepKernelForward<D>>();
      auto f1 = std::make_unique<StepKernelForward<double>>();
      int bad_x = 0, bad_j = 0, bad_h = 0;
      for (int trial = 0; trial < 200; ++trial) {
        const Sample s = random_sample(rng);
        D x[6], u[2], lambda[6];
        GliderState6 lam[kLanes];
        for (int l = 0; l < kLanes; ++l) {
          for (int r = 0; r < 6; ++r) lam[l](r) = mu(rng);
          for (int r = 0; r < 6; ++r) x[r][l] = s.x[l](r), lambda[r][l] = lam[l](r);
          for (int r = 0; r < 2; ++r) u[r][l] = s.u[l](r);
        }
        step_kernel_forward(model.glider(), wind, model.dt(), substeps, x, u, *f);
        D hess[8][8];
        step_kernel_hessian(model.dt(), substeps, *f, lambda, hess);
        for (int l = 0; l < kLanes; ++l) {
          double x1[6], u1[2], lam1[6], h1[8][8];
          for (int r = 0; r < 6; ++r) x1[r] = s.x[l](r), lam1[r] = lam[l](r);
          for (int r = 0; r < 2; ++r) u1[r] = s.u[l](r);
          step_kernel_forward(model.glider(), wind, model.dt(), substeps, x1, u1, *f1);
          step_kernel_hessian(model.dt(), substeps, *f1, lam1, h1);
          for (int r = 0; r < 6; ++r) {
            bad_x += !(f->x_next[r][l] == f1->x_next[r]);
            for (int c = 0; c < 8; ++c)
              bad_j += !(f->step_jacobian[r][c][l] == f1->step_jacobian[r][c]);
          }
          for (int r = 0; r < 8; ++r)
            for (int c = 0; c < 8; ++c) bad_h += !(hess[r][c][l] == h1[r][c]);
        }
      }
      EXPECT_EQ(bad_x, 0) << "substeps " << substeps;
      EXPECT_EQ(bad_j, 0) << "substeps " << substeps;
      EXPECT_EQ(bad_h, 0) << "substeps " << substeps;
    }
  }
}

#endif

}  // namespace
}  // namespace updraft
