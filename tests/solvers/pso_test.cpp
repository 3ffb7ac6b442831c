// Tests of the ring local-best particle swarm (paper 2, eqs 81-84, Table 2-4).

#include "updraft/solvers/pso.hpp"

#include <gtest/gtest.h>

#include <atomic>

#include "updraft/solvers/test_problems.hpp"

namespace updraft {
namespace {

TEST(Pso, Rosenbrock2dLoosely) {
  RosenbrockProblem problem(2, -2.0, 2.0);
  PsoOptions options;
  options.max_iterations = 400;
  options.seed = 7;
  const SolverResult result = PsoSolver(options).solve(problem, Vector::Zero(2));
  ASSERT_TRUE(is_usable(result.status)) << result.brief_report();
  // Loose tolerance: 2e-2 on each component, 1e-3 on the objective.
  EXPECT_LT((result.solution - Vector::Ones(2)).lpNorm<Eigen::Infinity>(), 2e-2)
      << result.brief_report();
  EXPECT_LT(result.objective, 1e-3);
  EXPECT_EQ(result.solver_name, "pso");
}

TEST(Pso, Rosenbrock10dLoosely) {
  // PSO creeps along Rosenbrock's curved valley in 10-D; a sweep over 6 seeds with these settings
  // gave objectives <= 0.19 and component errors <= 0.6. Asserted: objective < 0.5 (from 9 at the
  // guess) and every component within 0.8 of the optimum 1.
  RosenbrockProblem problem(10, -2.0, 2.0);
  PsoOptions options;
  options.num_particles = 50;
  options.max_iterations = 20000;
  options.seed = 3;
  options.num_threads = 2;
  const SolverResult result = PsoSolver(options).solve(problem, Vector::Zero(10));
  ASSERT_TRUE(is_usable(result.status)) << result.brief_report();
  EXPECT_LT((result.solution - Vector::Ones(10)).lpNorm<Eigen::Infinity>(), 0.8)
      << result.brief_report();
  EXPECT_LT(result.objective, 0.5) << result.brief_report();
}

TEST(Pso, SphereCollapsesAndConverges) {
  FunctionProblem sphere(Bounds{Vector::Constant(3, -5.0), Vector::Constant(3, 5.0)},
                         [](const ConstVectorRef& v) { return (v.array() - 1.0).square().sum(); });
  PsoOptions options;
  options.max_iterations = 5000;
  options.collapse_tolerance = 1e-7;
  const SolverResult result = PsoSolver(options).solve(sphere, Vector::Constant(3, -4.0));
  EXPECT_EQ(result.status, SolverStatus::kConverged) << result.brief_report();
  EXPECT_LT(result.iterations, 5000);
  EXPECT_LT((result.solution - Vector::Ones(3)).lpNorm<Eigen::Infinity>(), 1e-5);
}

TEST(Pso, SameSeedIsBitIdenticalForAnyThreadCount) {
  RosenbrockProblem problem(6, -2.0, 2.0);
  PsoOptions options;
  options.max_iterations = 150;
  options.seed = 123;
  options.init_region_fraction = 0.5;
  std::vector<SolverResult> results;
  for (int threads : {1, 2, 4}) {
    options.num_threads = threads;
    results.push_back(PsoSolver(options).solve(problem, Vector::Zero(6)));
    ASSERT_TRUE(is_usable(results.back().status));
  }
  for (size_t k = 1; k < results.size(); ++k) {
    EXPECT_EQ(results[k].objective, results[0].objective);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(results[k].solution[i], results[0].solution[i]);
    ASSERT_EQ(results[k].history.size(), results[0].history.size());
    for (size_t r = 0; r < results[0].history.size(); ++r)
      EXPECT_EQ(results[k].history[r].objective, results[0].history[r].objective);
  }
  options.num_threads = 2;
  options.seed = 124;
  const SolverResult other = PsoSolver(options).solve(problem, Vector::Zero(6));
  EXPECT_NE(other.solution, results[0].solution);
}

// Counts its own evaluations from any thread.
class CountingRosenbrock : public RosenbrockProblem {
 public:
  using RosenbrockProblem::RosenbrockProblem;
  double value(const ConstVectorRef& v) const override {
    ++values;
    return RosenbrockProblem::value(v);
  }
  mutable std::atomic<long> values{0};
};

TEST(Pso, EvaluationCountsAreExact) {
  CountingRosenbrock problem(4, -2.0, 2.0);
  PsoOptions options;
  options.max_iterations = 37;
  options.num_particles = 11;
  options.collapse_tolerance = 0.0;
  options.num_threads = 3;
  const SolverResult result = PsoSolver(options).solve(problem, Vector::Zero(4));
  ASSERT_EQ(result.status, SolverStatus::kBudgetExhausted) << result.brief_report();
  // 1 (initial guess check) + (N - 1) initial swarm + N per move.
  EXPECT_EQ(result.cost_evals, 1 + 10 + 11 * 37);
  EXPECT_EQ(result.cost_evals, problem.values.load());
  EXPECT_EQ(result.grad_evals, 0);
  EXPECT_EQ(result.iterations, 37);
  EXPECT_EQ(result.history.size(), 38u);
}

TEST(Pso, StaysInsideTheBoundsAndNeverWorsensTheGuess) {
  // Optimum outside the box: the best point is on the boundary and never leaves it.
  FunctionProblem shifted(Bounds{Vector::Constant(2, -1.0), Vector::Constant(2, 1.0)},
                          [](const ConstVectorRef& v) {
                            EXPECT_TRUE((v.array() >= -1.0).all() && (v.array() <= 1.0).all());
                            return (v.array() - 3.0).square().sum();
                          });
  PsoOptions options;
  options.max_iterations = 300;
  const Vector guess = Vector::Constant(2, 0.9);
  const SolverResult result = PsoSolver(options).solve(shifted, guess);
  ASSERT_TRUE(is_usable(result.status));
  EXPECT_LE(result.objective, shifted.value(guess));
  EXPECT_NEAR(result.solution[0], 1.0, 1e-6);
  EXPECT_NEAR(result.solution[1], 1.0, 1e-6);
}

TEST(Pso, NeedsFiniteBounds) {
  FunctionProblem unbounded(Bounds{Vector::Constant(2, -1.0), Vector::Constant(2, INFINITY)},
                            [](const ConstVectorRef& v) { return v.squaredNorm(); });
  const SolverResult result = PsoSolver().solve(unbounded, Vector::Zero(2));
  EXPECT_EQ(result.status, SolverStatus::kInvalidProblem);
  EXPECT_NE(result.message.find("finite bounds"), std::string::npos) << result.message;
}

}  // namespace
}  // namespace updraft
