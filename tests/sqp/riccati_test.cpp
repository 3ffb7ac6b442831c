// The Riccati recursion and the SQP Newton step against one sparse KKT solve (SuiteSparse
// UMFPACK), the exact one-step solution of an unconstrained LQ problem, and the barrier's strict
// feasibility.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "updraft/control/mpc.hpp"
#include "updraft/problems/receding_horizon.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/sqp/kkt.hpp"
#include "updraft/sqp/riccati.hpp"
#include "updraft/sqp/riccati_sqp.hpp"

namespace updraft::sqp {
namespace {

template <int Nx, int Nu>
struct RandomLq {
  std::vector<LqStage<Nx, Nu>> stages;
  LqTerminal<Nx, Nu> terminal;
  std::vector<Eigen::Matrix<bool, Nu, 1>> active;
  std::vector<Eigen::Matrix<double, Nu, 1>> gradient;
};

// Random stagewise QP: A near the identity, Hessian blocks of a random (optionally indefinite)
// symmetric matrix per stage.
template <int Nx, int Nu>
RandomLq<Nx, Nu> random_lq(unsigned seed, int n, bool indefinite, double active_fraction) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  auto randm = [&](int r, int c) {
    Eigen::MatrixXd m(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) m(i, j) = nd(rng);
    return m;
  };
  RandomLq<Nx, Nu> p;
  p.stages.resize(n);
  p.active.assign(n, Eigen::Matrix<bool, Nu, 1>::Constant(false));
  p.gradient.assign(n, Eigen::Matrix<double, Nu, 1>::Zero());
  for (int i = 0; i < n; ++i) {
    auto& s = p.stages[i];
    s.a = Eigen::Matrix<double, Nx, Nx>::Identity() + 0.2 * randm(Nx, Nx);
    s.b = randm(Nx, Nu);
    Eigen::MatrixXd l = randm(Nx + Nu, Nx + Nu);
    Eigen::MatrixXd h = l * l.transpose() / (Nx + Nu) + 0.1 * Eigen::MatrixXd::Identity(Nx + Nu, Nx + Nu);
    // Indefinite: R (and so R + B'SB) loses definiteness on every other stage.
    if (indefinite && i % 2 == 0) h.bottomRightCorner(Nu, Nu) -= 3.0 * Eigen::MatrixXd::Identity(Nu, Nu);
    s.q = h.topLeftCorner(Nx, Nx);
    s.m = h.bottomLeftCorner(Nu, Nx);
    s.r = h.bottomRightCorner(Nu, Nu);
    s.qx = randm(Nx, 1);
    s.qu = randm(Nu, 1);
    for (int j = 0; j < Nu; ++j) {
      p.active[i](j) = ud(rng) < active_fraction;
      p.gradient[i](j) = nd(rng);
    }
  }
  Eigen::MatrixXd l = randm(Nx, Nx);
  p.terminal.q = l * l.transpose() / Nx;
  p.terminal.qx = randm(Nx, 1);
  return p;
}

template <int Nx, int Nu>
double compare_with_kkt(RandomLq<Nx, Nu>& p, int* modifications = nullptr,
                        double min_curvature = 1e-3) {
  const int n = static_cast<int>(p.stages.size());
  RiccatiRecursion<Nx, Nu> ric(min_curvature);
  std::vector<Eigen::Matrix<double, Nu, 1>> du(n);
  std::vector<Eigen::Matrix<double, Nx, 1>> dx(n + 1);
  const double mu = ric.solve(p.stages, p.terminal, p.active, p.gradient, du, dx);
  EXPECT_GE(mu, 0.0);
  if (modifications) *modifications = mu > 0.0;
  // solved_qp_stage() describes the QP that was solved.
  const KktSolution kkt = solve_lq_kkt(to_lq_problem_data(p.stages, p.terminal));
  EXPECT_TRUE(kkt.ok) << "UMFPACK status " << kkt.umfpack_status;
  if (!kkt.ok) return 1e300;
  EXPECT_LT(kkt.residual_norm, 1e-9);
  double err = 0.0, scale = 1.0;
  for (int i = 0; i < n; ++i) {
    err = std::max(err, (du[i] - kkt.du[i]).template lpNorm<Eigen::Infinity>());
    err = std::max(err, (dx[i + 1] - kkt.dx[i + 1]).template lpNorm<Eigen::Infinity>());
    scale = std::max(scale, du[i].template lpNorm<Eigen::Infinity>());
  }
  // Active components: the scaled reduced-gradient step -g / R_jj, decoupled.
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < Nu; ++j)
      if (p.active[i](j)) {
        const LqStage<Nx, Nu> qp = solved_qp_stage(p.stages[i]);
        EXPECT_NEAR(du[i](j), -p.gradient[i](j) / qp.r(j, j), 1e-12 * scale);
        EXPECT_EQ(qp.b.col(j).norm(), 0.0);
      }
  return err / scale;
}

TEST(Riccati, MatchesSparseKktWithoutActiveBounds) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    auto p = random_lq<8, 2>(seed, 60, false, 0.0);
    int mods = -1;
    EXPECT_LT(compare_with_kkt(p, &mods), 1e-8) << seed;
    EXPECT_EQ(mods, 0);
  }
}

TEST(Riccati, MatchesSparseKktWithActiveBounds) {
  for (unsigned seed = 11; seed <= 15; ++seed) {
    auto p = random_lq<8, 2>(seed, 60, false, 0.3);
    EXPECT_LT(compare_with_kkt(p), 1e-8) << seed;
  }
}

TEST(Riccati, PositiveDefiniteModificationIsTheExactStepOfTheModifiedQp) {
  int modified = 0;
  for (unsigned seed = 21; seed <= 26; ++seed) {
    auto p = random_lq<8, 2>(seed, 40, true, 0.2);
    int mods = 0;
    EXPECT_LT(compare_with_kkt(p, &mods, 0.5), 1e-8) << seed;
    modified += mods;
    for (const auto& s : p.stages) EXPECT_EQ(s.regularization, p.stages[0].regularization);
  }
  EXPECT_GT(modified, 2);
}

// 12 states x 4 controls: the Nu = 4 Cholesky test and the in-place modification of active
// components (every one of them reached: 40 % of 4 x 80 components active).
TEST(Riccati, MatchesSparseKktAt12x4WithAndWithoutActiveBounds) {
  for (unsigned seed = 41; seed <= 43; ++seed) {
    auto free = random_lq<12, 4>(seed, 80, false, 0.0);
    int mods = -1;
    EXPECT_LT(compare_with_kkt(free, &mods), 1e-8) << seed;
    EXPECT_EQ(mods, 0);
    auto bounded = random_lq<12, 4>(seed + 10, 80, false, 0.4);
    int active = 0;
    for (const auto& a : bounded.active) active += a.count();
    EXPECT_GT(active, 80);
    EXPECT_LT(compare_with_kkt(bounded), 1e-8) << seed;
    auto indefinite = random_lq<12, 4>(seed + 20, 80, true, 0.2);
    EXPECT_LT(compare_with_kkt(indefinite, &mods, 0.5), 1e-8) << seed;
    EXPECT_EQ(mods, 1);
  }
}

// A repeated sweep over the same stages (a larger mu) reads the stage data as they were: the
// recursion writes only its outputs.
TEST(Riccati, SweepLeavesTheStageDataUnchanged) {
  auto p = random_lq<12, 4>(51, 30, true, 0.3);
  const auto before = p.stages;
  RiccatiRecursion<12, 4> ric(0.5);
  int sweeps = 0;
  const double mu = ric.regularized_backward(p.stages, p.terminal, p.active, p.gradient, 0.0, 1e-6,
                                             10.0, 40, &sweeps);
  EXPECT_GT(mu, 0.0);
  EXPECT_GT(sweeps, 1);
  for (size_t i = 0; i < before.size(); ++i) {
    EXPECT_EQ(p.stages[i].a, before[i].a);
    EXPECT_EQ(p.stages[i].b, before[i].b);
    EXPECT_EQ(p.stages[i].q, before[i].q);
    EXPECT_EQ(p.stages[i].m, before[i].m);
    EXPECT_EQ(p.stages[i].r, before[i].r);
    EXPECT_EQ(p.stages[i].qx, before[i].qx);
    EXPECT_EQ(p.stages[i].qu, before[i].qu);
  }
}

TEST(Riccati, OtherSizes) {
  auto p = random_lq<4, 3>(31, 25, false, 0.25);
  EXPECT_LT(compare_with_kkt(p), 1e-8);
  auto q = random_lq<3, 1>(32, 25, true, 0.25);
  EXPECT_LT(compare_with_kkt(q, nullptr, 0.5), 1e-8);
}

// A linear-quadratic OP2: x+ = A x + B u, l = 0.5 x'Qx + 0.5 u'Ru + q'x, wide control bounds.
class LqProblem : public StageProblem<4, 2> {
 public:
  explicit LqProblem(int n) : n_(n) {
    a_ << 1.0, 0.1, 0.0, 0.0, 0.0, 1.0, 0.1, 0.0, 0.0, 0.0, 1.0, 0.1, -0.2, 0.1, 0.0, 0.95;
    b_ << 0.0, 0.0, 0.0, 0.1, 0.1, 0.0, 0.05, 0.02;
    q_ = MatrixXX::Identity();
    q_(0, 1) = q_(1, 0) = 0.3;
    r_ << 0.5, 0.1, 0.1, 0.2;
    qv_ << 1.0, -2.0, 0.5, 0.3;
    x0_ << 1.0, -1.0, 0.5, 2.0;
    lo_ = VectorU::Constant(-1e6);
    hi_ = VectorU::Constant(1e6);
  }
  int horizon() const override { return n_; }
  const VectorX& initial_state() const override { return x0_; }
  const VectorU& control_lower() const override { return lo_; }
  const VectorU& control_upper() const override { return hi_; }
  void dynamics(int, const VectorX& x, const VectorU& u, VectorX& xn) const override {
    xn = a_ * x + b_ * u;
  }
  void dynamics_jacobian(int, const VectorX& x, const VectorU& u, VectorX& xn, MatrixXX& a,
                         MatrixXU& b) const override {
    xn = a_ * x + b_ * u;
    a = a_;
    b = b_;
  }
  void dynamics_hessian(int i, const VectorX& x, const VectorU& u, const VectorX&, VectorX& xn,
                        MatrixXX& a, MatrixXU& b, MatrixXX& hxx, MatrixUX& hux,
                        MatrixUU& huu) const override {
    dynamics_jacobian(i, x, u, xn, a, b);
    hxx.setZero();
    hux.setZero();
    huu.setZero();
  }
  double stage_cost(int, const VectorX& x, const VectorU& u) const override {
    return 0.5 * x.dot(q_ * x) + 0.5 * u.dot(r_ * u) + qv_.dot(x);
  }
  double stage_cost_derivatives(int i, const VectorX& x, const VectorU& u, VectorX& lx,
                                VectorU& lu, MatrixXX& lxx, MatrixUX& lux,
                                MatrixUU& luu) const override {
    lx = q_ * x + qv_;
    lu = r_ * u;
    lxx = q_;
    lux.setZero();
    luu = r_;
    return stage_cost(i, x, u);
  }
  double terminal_cost(const VectorX& x) const override { return 2.0 * x.squaredNorm(); }
  double terminal_cost_derivatives(const VectorX& x, VectorX& lx, MatrixXX& lxx) const override {
    lx = 4.0 * x;
    lxx = 4.0 * MatrixXX::Identity();
    return terminal_cost(x);
  }

 private:
  int n_;
  MatrixXX a_, q_;
  MatrixXU b_;
  MatrixUU r_;
  VectorX qv_, x0_;
  VectorU lo_, hi_;
};

TEST(RiccatiSqp, UnconstrainedLqProblemSolvedInOneNewtonStep) {
  LqProblem pr(50);
  SqpOptions opt;
  opt.max_iterations = 1;
  RiccatiSqp<4, 2> sqp(pr, opt);
  for (auto& u : sqp.controls()) u << 0.3, -0.2;
  const SqpResult r1 = sqp.solve();
  EXPECT_EQ(r1.last_alpha, 1.0);
  EXPECT_LT(r1.cost, r1.initial_cost);
  // The gradient at the new point vanishes: the next step is zero and status converged.
  sqp.compute_newton_step();
  double g = 0.0, d = 0.0;
  for (int i = 0; i < pr.horizon(); ++i) {
    g = std::max(g, sqp.reduced_gradient()[i].lpNorm<Eigen::Infinity>());
    d = std::max(d, sqp.du()[i].lpNorm<Eigen::Infinity>());
  }
  EXPECT_LT(g, 1e-9);
  EXPECT_LT(d, 1e-9);
  SqpOptions o2 = opt;
  o2.gradient_tolerance = 1e-8;
  RiccatiSqp<4, 2> again(pr, o2);
  again.controls() = sqp.controls();
  EXPECT_EQ(again.solve().status, SqpStatus::kConverged);
}

// The SQP's own Newton step on the glider problem (exact Lagrangian Hessian, active CL bounds at
// CL max, PD modification where needed) against the sparse KKT solve of the same QP.
TEST(RiccatiSqp, GliderNewtonStepMatchesSparseKkt) {
  for (double cl : {1.0, 1.2}) {
    for (const char* id : {"M1", "M3"}) {
      const Scenario sc = load_scenario(id);
      auto pr = make_soaring_problem(sc);
      // z_0's previous control equal to the plan's, inside the rate bounds.
      pr->set_initial_state(sc.receding_horizon.start_state.head<6>(), GliderControl2(0.3, cl));
      RiccatiSqp<8, 2> sqp(*pr, SqpOptions{});
      for (auto& u : sqp.controls()) u << 0.3, cl;
      ASSERT_TRUE(std::isfinite(sqp.rollout()));
      ASSERT_TRUE(sqp.compute_newton_step());
      int active = 0;
      for (const auto& a : sqp.active_set()) active += a.count();
      if (cl == 1.2) EXPECT_GT(active, 0);
      if (cl == 1.0) EXPECT_EQ(active, 0);
      const KktSolution kkt = solve_lq_kkt(to_lq_problem_data(sqp.lq_stages(), sqp.lq_terminal()));
      ASSERT_TRUE(kkt.ok);
      double err = 0.0, scale = 1.0;
      for (int i = 0; i < sqp.horizon(); ++i) {
        err = std::max(err, (sqp.du()[i] - kkt.du[i]).lpNorm<Eigen::Infinity>());
        scale = std::max(scale, sqp.du()[i].lpNorm<Eigen::Infinity>());
      }
      EXPECT_LT(err / scale, 1e-8) << id << " CL " << cl;
      std::printf("[kkt] %s CL0 %.1f: max|du_riccati - du_kkt| = %.3g (scale %.3g), KKT residual "
                  "%.3g, dim %d, active %d, mu %.3g\n",
                  id, cl, err, scale, kkt.residual_norm, kkt.dimension, active,
                  sqp.lq_stages()[0].regularization);
    }
  }
}

// Iterates stay strictly inside the airspeed barrier and the cost decreases monotonically.
TEST(RiccatiSqp, BarrierKeepsIteratesStrictlyFeasible) {
  Scenario s = load_scenario("M1");
  s.airspeed_min_mps = 8.5;  // tight: the unconstrained plan would slow down far below this
  auto pr = make_soaring_problem(s);
  pr->set_initial_state(s.receding_horizon.start_state.head<6>(), GliderControl2(0.0, 0.6));
  SqpOptions opt;
  opt.max_iterations = 1;
  RiccatiSqp<8, 2> sqp(*pr, opt);
  for (auto& u : sqp.controls()) u << 0.0, 0.6;
  double prev = sqp.rollout();
  ASSERT_TRUE(std::isfinite(prev));
  double vmin = 1e9;
  int accepted = 0;
  for (int k = 0; k < 25; ++k) {
    SqpResult r;
    const SqpStatus st = sqp.iterate(r);
    if (st == SqpStatus::kNoDescent || st == SqpStatus::kConverged) break;
    ++accepted;
    EXPECT_LT(sqp.cost(), prev);
    prev = sqp.cost();
    for (int i = 1; i <= sqp.horizon(); ++i) {
      EXPECT_GT(sqp.states()[i](kV), 8.5);
      EXPECT_LT(sqp.states()[i](kV), 30.0);
      vmin = std::min(vmin, sqp.states()[i](kV));
    }
    for (const auto& u : sqp.controls()) {
      EXPECT_LE(u(1), 1.2);
      EXPECT_GE(u(1), -0.2);
    }
  }
  EXPECT_GT(accepted, 5);
  EXPECT_LT(vmin, 9.5);  // the bound is approached, yet never crossed
}

// Near the solution the Newton step's predicted decrease falls below the cost's rounding noise
// (on M1's horizon problem after 2 s of closed loop: -g'du = 1.3e-12 at a projected gradient of
// 1.8e-5, against trial costs scattered by +-2.5e-12), and a strict decrease test succeeds or
// fails by the last bits of the arithmetic: from the same plan scaled by 1 + k 1e-15 (k < 40),
// measured 5 (new recursion) and 8 (eigenvalue test, per-sweep stage copies) of 40 solves ended
// no_descent at a projected gradient near 1e-5 under GCC, and 5 of 40 under clang. With the
// rounding allowance of the line search every one converges to the gradient tolerance (measured
// 1.3e-12 in 4 iterations).
TEST(RiccatiSqp, ConvergesBelowTheCostsRoundingNoise) {
  control::WarmHorizon warm = control::warm_horizon(load_scenario("M1"), 40);
  SqpOptions o;
  o.max_iterations = 500;
  o.gradient_tolerance = 1e-9;
  for (int k = 0; k < 40; ++k) {
    RiccatiSqp<8, 2> sqp(*warm.problem, o);
    for (int i = 0; i < sqp.horizon(); ++i) sqp.controls()[i] = warm.plan[i] * (1.0 + 1e-15 * k);
    const SqpResult r = sqp.solve();
    EXPECT_EQ(r.status, SqpStatus::kConverged)
        << "k " << k << ": " << to_string(r.status) << " after " << r.iterations
        << " iterations at a projected gradient of " << r.projected_gradient_norm;
    EXPECT_LE(r.iterations, 8) << "k " << k;
  }
}

TEST(SqpOptions, ValidateNamesFieldAndValue) {
  SqpOptions o;
  o.line_search_beta = 1.5;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "SqpOptions.line_search_beta must be in (0, 1), got 1.5");
  }
  SqpOptions r;
  r.rounding_allowance = -1.0;
  try {
    r.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "SqpOptions.rounding_allowance must be finite and >= 0, got -1");
  }
}

}  // namespace
}  // namespace updraft::sqp
