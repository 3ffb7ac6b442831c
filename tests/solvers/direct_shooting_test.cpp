// Tests of the projected conjugate-gradient "direct shooting" solver (paper 2, Table 2-5).

#include "updraft/solvers/direct_shooting.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>

#include "solvers/rosenbrock_guess.hpp"
#include "updraft/solvers/test_problems.hpp"

namespace updraft {
namespace {

using testing::rosenbrock_guess;

class DsRosenbrockTest : public ::testing::TestWithParam<int> {};

TEST_P(DsRosenbrockTest, ReachesTheOptimumTightly) {
  const int n = GetParam();
  RosenbrockProblem problem(n, -2.0, 2.0);
  DsOptions options;
  options.max_iterations = 5000;
  options.gradient_tolerance = 1e-10;
  DirectShootingSolver solver(options);
  const SolverResult result = solver.solve(problem, rosenbrock_guess(n));
  ASSERT_TRUE(is_usable(result.status)) << result.brief_report();
  EXPECT_EQ(result.status, SolverStatus::kConverged) << result.brief_report();
  // Tolerance 1e-6 on every component, 1e-12 on the objective.
  EXPECT_LT((result.solution - Vector::Ones(n)).lpNorm<Eigen::Infinity>(), 1e-6)
      << result.brief_report();
  EXPECT_LT(result.objective, 1e-12);
  EXPECT_EQ(result.solver_name, "ds");
  EXPECT_GT(result.iterations, 0);
  EXPECT_EQ(static_cast<int>(result.history.size()), result.iterations + 1);
}

INSTANTIATE_TEST_SUITE_P(Sizes, DsRosenbrockTest, ::testing::Values(2, 10));

TEST(DirectShooting, GradientOnFirstTrialGivesTheSameIteratesWithFewerValueCalls) {
  // L-BFGS on Rosenbrock (n = 10): the combined first-trial evaluation must not change the path
  // (bit-identical solution, objective and iteration count) and must save value() calls.
  RosenbrockProblem problem(10, -2.0, 2.0);
  DsOptions options;
  options.direction = DsDirection::kLbfgs;
  options.max_iterations = 300;
  options.gradient_on_first_trial = false;
  const SolverResult plain = DirectShootingSolver(options).solve(problem, rosenbrock_guess(10));
  options.gradient_on_first_trial = true;
  const SolverResult fused = DirectShootingSolver(options).solve(problem, rosenbrock_guess(10));
  ASSERT_TRUE(is_usable(plain.status)) << plain.brief_report();
  EXPECT_EQ(plain.solution, fused.solution);
  EXPECT_EQ(plain.objective, fused.objective);
  EXPECT_EQ(plain.iterations, fused.iterations);
  EXPECT_LT((fused.solution - Vector::Ones(10)).lpNorm<Eigen::Infinity>(), 1e-6);
  // Every accepted unit step saves one value(); at least half the iterations take a = 1.
  EXPECT_LT(fused.cost_evals, plain.cost_evals - plain.iterations / 2)
      << plain.cost_evals << " vs " << fused.cost_evals;
  EXPECT_LE(fused.grad_evals, plain.grad_evals + plain.iterations / 4);
}

TEST(DirectShooting, WithoutCubicInterpolationStillApproachesTheOptimum) {
  // Pure Armijo backtracking makes CG much slower; only a loose accuracy (1e-4) is asserted.
  RosenbrockProblem problem(2, -2.0, 2.0);
  DsOptions options;
  options.max_iterations = 20000;
  options.cubic_interpolation = false;
  const SolverResult result = DirectShootingSolver(options).solve(problem, rosenbrock_guess(2));
  ASSERT_TRUE(is_usable(result.status)) << result.brief_report();
  EXPECT_LT((result.solution - Vector::Ones(2)).lpNorm<Eigen::Infinity>(), 1e-4);
}

TEST(DirectShooting, RosenbrockWithActiveUpperBound) {
  // Box [-2, 0.5]^2: the optimum of Rosenbrock on it is v = (0.5, 0.25) with the first
  // component at its upper bound... only if the unconstrained minimizer along v1 = 0.5 is
  // v2 = 0.25 (inside). Check KKT: dJ/dv1 < 0 at the solution, v1 exactly on the bound.
  RosenbrockProblem problem(2, -2.0, 0.5);
  DsOptions options;
  options.gradient_tolerance = 1e-10;
  const SolverResult result = DirectShootingSolver(options).solve(problem, rosenbrock_guess(2));
  ASSERT_EQ(result.status, SolverStatus::kConverged) << result.brief_report();
  EXPECT_EQ(result.solution[0], 0.5);
  EXPECT_NEAR(result.solution[1], 0.25, 1e-8);
}

// A convex quadratic with a known solution having two lower-active, two upper-active and three
// inactive components: H is SPD and coupled; b is chosen so that the KKT conditions hold at v*.
struct ActiveSetCase {
  Matrix hessian;
  Vector linear;
  Bounds bounds;
  Vector solution;
  std::vector<int> lower_active, upper_active, inactive;
};

ActiveSetCase make_active_set_case() {
  const int n = 7;
  ActiveSetCase c;
  Matrix a(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) a(i, j) = std::sin(1.0 + i + 2.0 * j);
  c.hessian = a.transpose() * a + 2.0 * Matrix::Identity(n, n);
  c.bounds.lower = Vector::Constant(n, -1.0);
  c.bounds.upper = Vector::Constant(n, 2.0);
  c.bounds.lower[3] = -0.3;
  c.bounds.upper[5] = 0.7;
  c.lower_active = {0, 3};
  c.upper_active = {2, 5};
  c.inactive = {1, 4, 6};
  c.solution = Vector(n);
  c.solution << -1.0, 0.4, 2.0, -0.3, -0.2, 0.7, 1.1;
  // Gradient at the solution: 0 on the inactive set, > 0 at lower, < 0 at upper bounds.
  Vector g = Vector::Zero(n);
  g[0] = 1.5;
  g[3] = 0.25;
  g[2] = -2.0;
  g[5] = -0.5;
  c.linear = c.hessian * c.solution - g;
  return c;
}

// The active components end exactly on their bounds. The gradient tolerance is one the Armijo
// test can still verify in double precision (a decrease of about |pg|^2 / lambda_max against
// rounding of 1e-14 in J = -33.75); with the Hessian's lambda_min >= 2 it puts the inactive
// components within 5e-7 of the solution. (1e-12 held only where the last conjugate-gradient
// step happened to land on the face's minimizer: it failed the line search on an x86-64-v3 build.)
TEST(DirectShooting, IdentifiesTheActiveSetExactly) {
  const ActiveSetCase c = make_active_set_case();
  BoxQuadraticProblem problem(c.hessian, c.linear, c.bounds);
  for (DsScaling scaling : {DsScaling::kBoundWidth, DsScaling::kIdentity}) {
    DsOptions options;
    options.scaling = scaling;
    options.gradient_tolerance = 1e-6;
    const Vector guess = Vector::Constant(7, 0.1);
    const SolverResult result = DirectShootingSolver(options).solve(problem, guess);
    ASSERT_EQ(result.status, SolverStatus::kConverged) << result.brief_report();
    for (int i : c.lower_active) EXPECT_EQ(result.solution[i], c.bounds.lower[i]) << i;
    for (int i : c.upper_active) EXPECT_EQ(result.solution[i], c.bounds.upper[i]) << i;
    for (int i : c.inactive) EXPECT_NEAR(result.solution[i], c.solution[i], 1e-6) << i;
  }
}

// Counts its own evaluations, to check the solver's counters.
class CountingQuadratic : public BoxQuadraticProblem {
 public:
  using BoxQuadraticProblem::BoxQuadraticProblem;
  double value(const ConstVectorRef& v) const override {
    ++values;
    return BoxQuadraticProblem::value(v);
  }
  double value_and_gradient(const ConstVectorRef& v, VectorRef g) const override {
    ++gradients;
    return BoxQuadraticProblem::value_and_gradient(v, g);
  }
  mutable std::atomic<long> values{0};
  mutable std::atomic<long> gradients{0};
};

TEST(DirectShooting, EvaluationCountsAreExact) {
  const ActiveSetCase c = make_active_set_case();
  CountingQuadratic problem(c.hessian, c.linear, c.bounds);
  const SolverResult result = DirectShootingSolver().solve(problem, Vector::Zero(7));
  ASSERT_TRUE(is_usable(result.status));
  EXPECT_EQ(result.cost_evals, problem.values.load());
  EXPECT_EQ(result.grad_evals, problem.gradients.load());
  EXPECT_GE(result.grad_evals, result.iterations + 1);
  EXPECT_EQ(result.history.back().cost_evals, result.cost_evals);
  EXPECT_EQ(result.history.back().grad_evals, result.grad_evals);
}

TEST(DirectShooting, NeedsAGradient) {
  RosenbrockProblem rosenbrock(2, -2.0, 2.0);
  FunctionProblem value_only(rosenbrock.bounds(),
                             [&](const ConstVectorRef& v) { return rosenbrock.value(v); });
  const SolverResult result = DirectShootingSolver().solve(value_only, rosenbrock_guess(2));
  EXPECT_EQ(result.status, SolverStatus::kInvalidProblem);
  EXPECT_NE(result.message.find("gradient"), std::string::npos) << result.message;

  // With finite differences it works (to finite-difference accuracy).
  NumericDiffProblem numeric(value_only);
  DsOptions options;
  options.gradient_tolerance = 1e-7;
  options.max_iterations = 5000;
  const SolverResult fd = DirectShootingSolver(options).solve(numeric, rosenbrock_guess(2));
  ASSERT_TRUE(is_usable(fd.status)) << fd.brief_report();
  EXPECT_LT((fd.solution - Vector::Ones(2)).lpNorm<Eigen::Infinity>(), 1e-4) << fd.brief_report();
}

TEST(DirectShooting, BudgetExhaustedIsUsableAndNeverWorseThanTheGuess) {
  RosenbrockProblem problem(10, -2.0, 2.0);
  DsOptions options;
  options.max_iterations = 3;
  const Vector guess = rosenbrock_guess(10);
  const SolverResult result = DirectShootingSolver(options).solve(problem, guess);
  EXPECT_EQ(result.status, SolverStatus::kBudgetExhausted);
  EXPECT_TRUE(is_usable(result.status));
  EXPECT_EQ(result.iterations, 3);
  EXPECT_LT(result.objective, problem.value(guess));
}

}  // namespace
}  // namespace updraft
