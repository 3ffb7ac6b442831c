// Tests of the hybrid PSO + DS search (paper 2, Table 2-6, eq 91).

#include "updraft/solvers/hybrid.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "solvers/rosenbrock_guess.hpp"
#include "updraft/solvers/test_problems.hpp"

namespace updraft {
namespace {

using testing::rosenbrock_guess;

class HybridRosenbrockTest : public ::testing::TestWithParam<int> {};

TEST_P(HybridRosenbrockTest, ReachesTheOptimumTightly) {
  const int n = GetParam();
  RosenbrockProblem problem(n, -2.0, 2.0);
  HybridOptions options;  // paper defaults: 25 particles, 8 neighbours, T = 5 %, 40/20/30
  options.ds.gradient_tolerance = 1e-10;
  const SolverResult result = HybridSolver(options).solve(problem, rosenbrock_guess(n));
  ASSERT_TRUE(is_usable(result.status)) << result.brief_report();
  EXPECT_EQ(result.status, SolverStatus::kConverged) << result.brief_report();
  EXPECT_LT((result.solution - Vector::Ones(n)).lpNorm<Eigen::Infinity>(), 1e-6)
      << result.brief_report();
  EXPECT_EQ(result.solver_name, "hybrid");
  // Phases appear in the history in order: PSO first, polish last.
  ASSERT_FALSE(result.history.empty());
  EXPECT_EQ(result.history.front().phase, "hybrid/pso");
  EXPECT_EQ(result.history.back().phase, "hybrid/polish");
}

INSTANTIATE_TEST_SUITE_P(Sizes, HybridRosenbrockTest, ::testing::Values(2, 10));

TEST(Hybrid, SameSeedIsBitIdenticalForAnyThreadCount) {
  RosenbrockProblem problem(6, -2.0, 2.0);
  HybridOptions options;
  options.pso.seed = 99;
  std::vector<SolverResult> results;
  for (int threads : {1, 2, 4}) {
    options.pso.num_threads = threads;
    results.push_back(HybridSolver(options).solve(problem, rosenbrock_guess(6)));
    ASSERT_TRUE(is_usable(results.back().status));
  }
  for (size_t k = 1; k < results.size(); ++k) {
    EXPECT_EQ(results[k].objective, results[0].objective);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(results[k].solution[i], results[0].solution[i]);
    EXPECT_EQ(results[k].cost_evals, results[0].cost_evals);
    EXPECT_EQ(results[k].history.size(), results[0].history.size());
  }
  // A different seed gives a different swarm history (hence different evaluation points).
  options.pso.seed = 100;
  options.pso.num_threads = 2;
  const SolverResult other = HybridSolver(options).solve(problem, rosenbrock_guess(6));
  bool differs = other.history.size() != results[0].history.size();
  for (size_t r = 0; !differs && r < other.history.size(); ++r)
    differs = other.history[r].objective != results[0].history[r].objective;
  EXPECT_TRUE(differs);
}

TEST(Hybrid, EscapesALocalMinimumThatTrapsDescent) {
  // 1-D double well with the guess in the shallow basin: J = (v^2 - 1)^2 + 0.3 v on [-2, 2];
  // the local minimum near v = 0.96 is worse than the global one near v = -1.04.
  auto f = [](const ConstVectorRef& v) { return std::pow(v[0] * v[0] - 1.0, 2) + 0.3 * v[0]; };
  auto fg = [f](const ConstVectorRef& v, VectorRef g) {
    g[0] = 4.0 * v[0] * (v[0] * v[0] - 1.0) + 0.3;
    return f(v);
  };
  FunctionProblem well(Bounds{Vector::Constant(1, -2.0), Vector::Constant(1, 2.0)}, f, fg);
  const Vector guess = Vector::Constant(1, 0.9);
  const SolverResult ds = DirectShootingSolver().solve(well, guess);
  ASSERT_TRUE(is_usable(ds.status));
  EXPECT_GT(ds.solution[0], 0.0);  // trapped

  HybridOptions options;
  options.init_region_fraction = 1.0;  // the swarm must reach the other basin
  const SolverResult hs = HybridSolver(options).solve(well, guess);
  ASSERT_EQ(hs.status, SolverStatus::kConverged) << hs.brief_report();
  EXPECT_LT(hs.solution[0], 0.0);
  EXPECT_LT(hs.objective, ds.objective - 0.5);
  // The global minimizer solves 4 v (v^2 - 1) + 0.3 = 0 near -1.036; tolerance 1e-6.
  EXPECT_NEAR(4.0 * hs.solution[0] * (hs.solution[0] * hs.solution[0] - 1.0) + 0.3, 0.0, 1e-6);
}

TEST(Hybrid, RegionRatioIsSignAware) {
  // Positive costs (the seed's convention): plain ratio.
  EXPECT_DOUBLE_EQ(hybrid_region_ratio(0.5, 2.0, 0.1), 0.25);
  // Negative costs (altitude gain): improvement from -2 to -8 shrinks by 1/4.
  EXPECT_DOUBLE_EQ(hybrid_region_ratio(-8.0, -2.0, 0.1), 0.25);
  // No improvement: unchanged. Clamped to [min_ratio, 1].
  EXPECT_DOUBLE_EQ(hybrid_region_ratio(-2.0, -2.0, 0.1), 1.0);
  EXPECT_DOUBLE_EQ(hybrid_region_ratio(-1.0, -2.0, 0.1), 1.0);
  EXPECT_DOUBLE_EQ(hybrid_region_ratio(-1000.0, -2.0, 0.1), 0.1);
  // Crossing zero counts as a large improvement.
  EXPECT_DOUBLE_EQ(hybrid_region_ratio(-1.0, 3.0, 0.2), 0.2);
  EXPECT_DOUBLE_EQ(hybrid_region_ratio(0.0, 3.0, 0.2), 0.2);
}

TEST(Hybrid, UsesTheLibraryComponents) {
  HybridOptions options;
  options.pso.num_particles = 17;
  options.ds.armijo_eta = 0.25;
  const HybridSolver solver(options);
  EXPECT_EQ(solver.global_solver().options().num_particles, 17);
  EXPECT_EQ(solver.local_solver().options().armijo_eta, 0.25);
}

}  // namespace
}  // namespace updraft
