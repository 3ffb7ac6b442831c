// The sparse-KKT SQP backend (updraft/sqp/sparse_sqp.hpp): options, problem checks, exactness on
// quadratic programs, inequality rows, and the periodic S1 cycle through solve_closed_cycle_nlp.
// The catalogue's reference problems run against it in tests/solvers/conformance_test.cpp.

#include "updraft/sqp/sparse_sqp.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "problems/glider_fixtures.hpp"
#include "updraft/problems/receding_horizon.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/cycles/closed_cycle_nlp.hpp"
#include "updraft/sqp/horizon_nlp.hpp"
#include "updraft/control/mpc.hpp"
#include "updraft/sqp/restoration_nlp.hpp"
#include "updraft/sqp/riccati_sqp.hpp"

namespace updraft::sqp {
using namespace updraft::control;
namespace {

// A dense test NLP: f = 0.5 x'Qx + q'x (+ quartic), g = Ax (+ b_i x_i^2 on row 0).
class DenseNlp : public NlpProblem {
 public:
  DenseNlp(Matrix q, Vector lin, Matrix a, Bounds xb, Bounds cb, double quartic = 0.0,
           double curved_row = 0.0)
      : q_(std::move(q)),
        lin_(std::move(lin)),
        a_(std::move(a)),
        xb_(std::move(xb)),
        cb_(std::move(cb)),
        quartic_(quartic),
        curved_(curved_row) {
    const int n = static_cast<int>(q_.rows()), m = static_cast<int>(a_.rows());
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < n; ++i) {
        jr_.push_back(j);
        jc_.push_back(i);
      }
    for (int r = 0; r < n; ++r)
      for (int c = 0; c <= r; ++c) {
        hr_.push_back(r);
        hc_.push_back(c);
      }
  }
  int num_variables() const override { return static_cast<int>(q_.rows()); }
  int num_constraints() const override { return static_cast<int>(a_.rows()); }
  const Bounds& variable_bounds() const override { return xb_; }
  const Bounds& constraint_bounds() const override { return cb_; }
  double objective(const ConstVectorRef& x) const override {
    return 0.5 * x.dot(q_ * x) + lin_.dot(x) + quartic_ * x.array().pow(4).sum();
  }
  double objective_gradient(const ConstVectorRef& x, VectorRef g) const override {
    g = q_ * x + lin_ + 4.0 * quartic_ * x.array().pow(3).matrix();
    return objective(x);
  }
  void constraints(const ConstVectorRef& x, VectorRef g) const override {
    g = a_ * x;
    if (a_.rows() > 0) g[0] += curved_ * x.squaredNorm();
  }
  const std::vector<int>& jacobian_rows() const override { return jr_; }
  const std::vector<int>& jacobian_cols() const override { return jc_; }
  void jacobian_values(const ConstVectorRef& x, VectorRef v) const override {
    for (std::size_t k = 0; k < jr_.size(); ++k)
      v[k] = a_(jr_[k], jc_[k]) + (jr_[k] == 0 ? 2.0 * curved_ * x[jc_[k]] : 0.0);
  }
  bool has_hessian() const override { return true; }
  const std::vector<int>& hessian_rows() const override { return hr_; }
  const std::vector<int>& hessian_cols() const override { return hc_; }
  void hessian_values(const ConstVectorRef& x, double sigma, const ConstVectorRef& lambda,
                      VectorRef v) const override {
    for (std::size_t k = 0; k < hr_.size(); ++k) {
      const int r = hr_[k], c = hc_[k];
      v[k] = sigma * (q_(r, c) + (r == c ? 12.0 * quartic_ * x[r] * x[r] : 0.0));
      if (r == c && a_.rows() > 0) v[k] += lambda[0] * 2.0 * curved_;
    }
  }

 private:
  Matrix q_;
  Vector lin_;
  Matrix a_;
  Bounds xb_, cb_;
  double quartic_, curved_;
  std::vector<int> jr_, jc_, hr_, hc_;
};

Matrix random_spd(int n, std::mt19937& rng) {
  std::normal_distribution<double> d;
  Matrix b(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) b(i, j) = d(rng);
  return b * b.transpose() + Matrix::Identity(n, n);
}

Matrix random_matrix(int rows, int cols, std::mt19937& rng) {
  std::normal_distribution<double> d;
  Matrix a(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) a(i, j) = d(rng);
  return a;
}

// An equality-constrained convex QP without bounds is solved by its first Newton step: the
// iterate equals the direct dense KKT solution to 1e-10 after one iteration.
TEST(SparseSqp, EqualityQpSolvedInOneNewtonStep) {
  std::mt19937 rng(7);
  const int n = 12, m = 4;
  const Matrix q = random_spd(n, rng);
  const Vector lin = random_matrix(n, 1, rng);
  const Matrix a = random_matrix(m, n, rng);
  const Vector b = random_matrix(m, 1, rng);
  DenseNlp nlp(q, lin, a, Bounds::unbounded(n), Bounds{b, b});
  const SolverResult r = SparseSqpSolver().solve(nlp, Vector::Zero(n));
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.brief_report();
  EXPECT_EQ(r.iterations, 1);
  Matrix k = Matrix::Zero(n + m, n + m);
  k.topLeftCorner(n, n) = q;
  k.topRightCorner(n, m) = a.transpose();
  k.bottomLeftCorner(m, n) = a;
  Vector rhs(n + m);
  rhs << -lin, b;
  const Vector sol = k.partialPivLu().solve(rhs);
  EXPECT_LE((r.solution - sol.head(n)).lpNorm<Eigen::Infinity>(), 1e-10);
  // Multipliers in the convention L = f + lambda'g.
  EXPECT_LE((r.constraint_multipliers - sol.tail(m)).lpNorm<Eigen::Infinity>(), 1e-8);
}

// min |x - t|^2 + 0.1 sum x^4 with x in [-1, 1]^n and -0.5 <= sum x_i <= 0.5 (bounds and an
// inequality row, so slacks), and its target t: at the solution some variables sit on their
// bounds and the row is active.
DenseNlp box_and_row_problem(const Vector& t) {
  const int n = static_cast<int>(t.size());
  return DenseNlp(2.0 * Matrix::Identity(n, n), -2.0 * t, Matrix::Ones(1, n),
                  Bounds{Vector::Constant(n, -1.0), Vector::Constant(n, 1.0)},
                  Bounds{Vector::Constant(1, -0.5), Vector::Constant(1, 0.5)}, 0.1);
}
Vector box_and_row_target() {
  Vector t(6);
  t << 2.0, -3.0, 0.5, 0.2, -0.1, 1.5;
  return t;
}

// box_and_row_problem against the KKT conditions checked directly at the solution.
TEST(SparseSqp, BoundsAndInequalityRowsMeetKktConditions) {
  const int n = 6;
  DenseNlp nlp = box_and_row_problem(box_and_row_target());
  const SolverResult r = SparseSqpSolver().solve(nlp, Vector::Zero(n));
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.brief_report();
  const Vector& x = r.solution;
  EXPECT_LE(r.constraint_violation, 1e-8);
  // Stationarity with the reported row multiplier; the bound multipliers take what is left on
  // the variables at a bound, with the sign that pushes inwards.
  Vector grad(n);
  nlp.objective_gradient(x, grad);
  const double lambda = r.constraint_multipliers[0];
  for (int i = 0; i < n; ++i) {
    const double rest = grad[i] + lambda;  // = z_L - z_U
    if (x[i] > -1.0 + 1e-6 && x[i] < 1.0 - 1e-6) {
      EXPECT_NEAR(rest, 0.0, 1e-6) << "x" << i << " = " << x[i];
    } else if (x[i] <= -1.0 + 1e-6) {
      EXPECT_GE(rest, -1e-6) << "x" << i;
    } else {
      EXPECT_LE(rest, 1e-6) << "x" << i;
    }
  }
  const double sum = x.sum();
  EXPECT_NEAR(std::abs(sum), 0.5, 1e-7);            // the row is active at the optimum
  EXPECT_GT(lambda * (sum > 0 ? 1.0 : -1.0), 0.0);  // and its multiplier has the right sign
}

// CommonOptions::warm_start: box_and_row_problem with a slightly moved target, from the first
// problem's solution (variables on their bounds, the row active). The warm start (small barrier,
// the guess kept on its bounds) reaches the same solution as a cold start from the same point,
// in fewer iterations; from a far point it stops at its iteration budget.
TEST(SparseSqp, WarmStartFromANearbySolutionConvergesFasterToTheSameSolution) {
  const int n = 6;
  Vector t = box_and_row_target();
  DenseNlp first = box_and_row_problem(t);
  const SolverResult r0 = SparseSqpSolver().solve(first, Vector::Zero(n));
  ASSERT_EQ(r0.status, SolverStatus::kConverged) << r0.brief_report();

  t[2] += 1e-3;
  DenseNlp nearby = box_and_row_problem(t);
  const SolverResult cold = SparseSqpSolver().solve(nearby, r0.solution);
  SparseSqpSolver warm_solver;
  warm_solver.mutable_common_options().warm_start = true;
  const SolverResult warm = warm_solver.solve(nearby, r0.solution);
  ASSERT_EQ(cold.status, SolverStatus::kConverged) << cold.brief_report();
  ASSERT_EQ(warm.status, SolverStatus::kConverged) << warm.brief_report();
  EXPECT_LE((warm.solution - cold.solution).lpNorm<Eigen::Infinity>(), 1e-7);
  EXPECT_NEAR(warm.objective, cold.objective, 1e-10);
  EXPECT_LT(warm.iterations, cold.iterations);
  std::printf("[sqp] warm start %d iterations, cold %d\n", warm.iterations, cold.iterations);

  // A "warm" start far from the solution stops at warm_start_max_iterations.
  SparseSqpOptions capped;
  capped.warm_start_max_iterations = 2;
  SparseSqpSolver capped_solver(capped);
  capped_solver.mutable_common_options().warm_start = true;
  const SolverResult far = capped_solver.solve(nearby, Vector::Constant(n, 0.9));
  EXPECT_LE(far.iterations, 2);
  EXPECT_NE(far.status, SolverStatus::kConverged) << far.brief_report();

  SparseSqpOptions bad;
  bad.warm_start_max_iterations = -1;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = SparseSqpOptions();
  bad.warm_start_bound_push = 0.5;
  EXPECT_EQ(SparseSqpSolver(bad).solve(nearby, r0.solution).status, SolverStatus::kInvalidOptions);
  bad = SparseSqpOptions();
  bad.warm_start_barrier = 0.0;
  try {
    bad.validate();
    ADD_FAILURE() << "warm_start_barrier = 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SparseSqpOptions.warm_start_barrier"), std::string::npos)
        << e.what();
  }
}

// A non-convex objective (negative curvature along the constraint) needs the positive-definite
// modification: min -x0^2 - x1^2 + x0^4 + x1^4 s.t. x0 + x1 = 0 from a point where the
// unmodified step points to the saddle x = 0.
TEST(SparseSqp, NegativeCurvatureIsModifiedAndALocalMinimumFound) {
  const int n = 2;
  const Matrix q = -2.0 * Matrix::Identity(n, n);
  DenseNlp nlp(q, Vector::Zero(n), Matrix::Ones(1, n), Bounds::unbounded(n),
               Bounds{Vector::Zero(1), Vector::Zero(1)}, 1.0);
  Vector guess(2);
  guess << 0.1, -0.05;
  const SolverResult r = SparseSqpSolver().solve(nlp, guess);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.brief_report();
  // Minima on x1 = -x0: f = -2 x0^2 + 2 x0^4 -> x0 = +-1/sqrt(2), f = -0.5.
  EXPECT_NEAR(std::abs(r.solution[0]), 1.0 / std::sqrt(2.0), 1e-7);
  EXPECT_NEAR(r.objective, -0.5, 1e-10);
}

// SparseSqpOptions::degenerate_hessian_iterations: once iterations in a row needed an inertia
// correction, each later one starts from the last correction / 3 instead of first factorizing
// without one. The same non-convex problem as above reaches the same minimum with fewer
// factorizations per iteration.
TEST(SparseSqp, DegenerateHessianModeSavesTheUncorrectedFactorizations) {
  const int n = 2;
  DenseNlp nlp(-2.0 * Matrix::Identity(n, n), Vector::Zero(n), Matrix::Ones(1, n),
               Bounds::unbounded(n), Bounds{Vector::Zero(1), Vector::Zero(1)}, 1.0);
  Vector guess(2);
  guess << 0.1, -0.05;
  const auto factorizations = [](const SolverResult& r) {
    const auto at = r.message.find(" LDL' factorizations");
    const auto from = r.message.rfind('(', at);
    return std::stoi(r.message.substr(from + 1, at - from - 1));
  };
  const SolverResult plain = SparseSqpSolver().solve(nlp, guess);
  SparseSqpOptions o;
  o.degenerate_hessian_iterations = 1;
  const SolverResult degenerate = SparseSqpSolver(o).solve(nlp, guess);
  ASSERT_EQ(plain.status, SolverStatus::kConverged) << plain.brief_report();
  ASSERT_EQ(degenerate.status, SolverStatus::kConverged) << degenerate.brief_report();
  EXPECT_NEAR(degenerate.objective, -0.5, 1e-10);
  EXPECT_NEAR(std::abs(degenerate.solution[0]), 1.0 / std::sqrt(2.0), 1e-7);
  const double per_plain = factorizations(plain) / static_cast<double>(plain.iterations);
  const double per_degenerate =
      factorizations(degenerate) / static_cast<double>(degenerate.iterations);
  std::printf("[sqp] factorizations per iteration: %.2f (%s), %.2f (%s)\n", per_plain,
              plain.message.c_str(), per_degenerate, degenerate.message.c_str());
  EXPECT_LT(per_degenerate, per_plain);
  o.degenerate_hessian_iterations = -1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(SparseSqp, OptionsAreValidatedByName) {
  SparseSqpOptions o;
  o.barrier_decrease = 1.0;
  DenseNlp nlp(Matrix::Identity(1, 1), Vector::Zero(1), Matrix(0, 1), Bounds::unbounded(1),
               Bounds{Vector(0), Vector(0)});
  const SolverResult r = SparseSqpSolver(o).solve(nlp, Vector::Zero(1));
  EXPECT_EQ(r.status, SolverStatus::kInvalidOptions);
  EXPECT_NE(r.message.find("SparseSqpOptions.barrier_decrease"), std::string::npos) << r.message;
  o = SparseSqpOptions();
  o.acceptable_tolerance = 1e-12;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = SparseSqpOptions();
  o.max_restoration_iterations = -1;
  try {
    o.validate();
    ADD_FAILURE() << "max_restoration_iterations = -1 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SparseSqpOptions.max_restoration_iterations"),
              std::string::npos)
        << e.what();
  }
  // The soft restoration phase and the watchdog: each bad value named with its field.
  const auto expect_named = [](const SparseSqpOptions& bad, const std::string& field) {
    try {
      bad.validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("SparseSqpOptions." + field), std::string::npos)
          << e.what();
    }
  };
  o = SparseSqpOptions();
  o.soft_restoration_reduction = 1.0;
  expect_named(o, "soft_restoration_reduction");
  o = SparseSqpOptions();
  o.max_soft_restoration_steps = -1;
  expect_named(o, "max_soft_restoration_steps");
  o = SparseSqpOptions();
  o.watchdog_trigger = -1;
  expect_named(o, "watchdog_trigger");
  o = SparseSqpOptions();
  o.watchdog_trial_iterations = 0;
  expect_named(o, "watchdog_trial_iterations");
  o = SparseSqpOptions();
  o.soft_restoration_reduction = 0.0;  // off
  o.watchdog_trigger = 0;              // off
  EXPECT_NO_THROW(o.validate());
}

// Waechter and Biegler's example (Math. Program. 88, 2000): min x0 s.t. x0^2 - x1 + a = 0,
// x0 - x2 - b = 0, x1, x2 >= 0, with a = -1, b = 0.5 (the optimum is (1, 0, 0.5)). From x0 < 0
// its linearized constraints and the fraction-to-the-boundary rule together stop a barrier
// line-search method at an infeasible, non-stationary point.
class WaechterBieglerNlp : public NlpProblem {
 public:
  WaechterBieglerNlp() {
    xb_.lower[1] = 0.0;
    xb_.lower[2] = 0.0;
  }
  int num_variables() const override { return 3; }
  int num_constraints() const override { return 2; }
  const Bounds& variable_bounds() const override { return xb_; }
  const Bounds& constraint_bounds() const override { return cb_; }
  double objective(const ConstVectorRef& x) const override { return x[0]; }
  double objective_gradient(const ConstVectorRef& x, VectorRef g) const override {
    g << 1.0, 0.0, 0.0;
    return x[0];
  }
  void constraints(const ConstVectorRef& x, VectorRef g) const override {
    g << x[0] * x[0] - x[1] + a_, x[0] - x[2] - b_;
  }
  const std::vector<int>& jacobian_rows() const override { return jr_; }
  const std::vector<int>& jacobian_cols() const override { return jc_; }
  void jacobian_values(const ConstVectorRef& x, VectorRef v) const override {
    v << 2.0 * x[0], -1.0, 1.0, -1.0;
  }
  bool has_hessian() const override { return true; }
  const std::vector<int>& hessian_rows() const override { return h_; }
  const std::vector<int>& hessian_cols() const override { return h_; }
  void hessian_values(const ConstVectorRef&, double, const ConstVectorRef& lambda,
                      VectorRef v) const override {
    v[0] = 2.0 * lambda[0];
  }

 private:
  double a_ = -1.0, b_ = 0.5;
  Bounds xb_ = Bounds::unbounded(3);
  Bounds cb_{Vector::Zero(2), Vector::Zero(2)};
  std::vector<int> jr_{0, 0, 1, 1}, jc_{0, 1, 0, 2}, h_{0};
};

// The restoration problem's gradient, Jacobian and Lagrangian Hessian against central
// differences (step 1e-6, tolerance 1e-6 relative to max(1, |value|)), around a nonlinear NLP
// (a curved constraint row, a quartic objective whose Hessian the restoration problem drops).
TEST(RestorationNlp, DerivativesMatchCentralDifferences) {
  std::mt19937 rng(3);
  const int n = 4, m = 2;
  DenseNlp nlp(random_spd(n, rng), random_matrix(n, 1, rng), random_matrix(m, n, rng),
               Bounds{Vector::Constant(n, -2.0), Vector::Constant(n, 2.0)},
               Bounds{Vector::Constant(m, -0.5), Vector::Constant(m, 0.5)}, 0.3, 0.7);
  const Vector x_ref = random_matrix(n, 1, rng);
  const RestorationNlp rp(nlp, x_ref, 0.3, 1000.0);
  ASSERT_EQ(rp.num_variables(), n + 2 * m);
  ASSERT_EQ(rp.num_constraints(), m);
  const int nv = n + 2 * m;
  Vector v(nv);
  v << random_matrix(n, 1, rng), Vector::Constant(2 * m, 0.2);
  const Vector lambda = random_matrix(m, 1, rng);
  const double sigma = 0.7, h = 1e-6;
  const auto close = [](double a, double b) {
    return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b));
  };

  Vector grad(nv);
  rp.objective_gradient(v, grad);
  const Matrix jac = dense_jacobian(rp, v);
  Matrix hess = Matrix::Zero(nv, nv);
  Vector hv(rp.hessian_rows().size());
  rp.hessian_values(v, sigma, lambda, hv);
  for (std::size_t k = 0; k < rp.hessian_rows().size(); ++k) {
    const int r = rp.hessian_rows()[k], c = rp.hessian_cols()[k];
    hess(r, c) += hv[k];
    if (r != c) hess(c, r) += hv[k];
  }
  const auto lagrangian_gradient = [&](const Vector& w) {
    Vector g(nv);
    rp.objective_gradient(w, g);
    return Vector(sigma * g + dense_jacobian(rp, w).transpose() * lambda);
  };
  Vector gp(m), gm(m);
  for (int i = 0; i < nv; ++i) {
    Vector vp = v, vm = v;
    vp[i] += h;
    vm[i] -= h;
    const double fd = (rp.objective(vp) - rp.objective(vm)) / (2.0 * h);
    EXPECT_TRUE(close(grad[i], fd)) << "gradient " << i << ": " << grad[i] << " vs " << fd;
    rp.constraints(vp, gp);
    rp.constraints(vm, gm);
    for (int j = 0; j < m; ++j) {
      const double jd = (gp[j] - gm[j]) / (2.0 * h);
      EXPECT_TRUE(close(jac(j, i), jd))
          << "jacobian " << j << "," << i << ": " << jac(j, i) << " vs " << jd;
    }
    const Vector hd = (lagrangian_gradient(vp) - lagrangian_gradient(vm)) / (2.0 * h);
    for (int r = 0; r < nv; ++r) {
      EXPECT_TRUE(close(hess(r, i), hd[r]))
          << "hessian " << r << "," << i << ": " << hess(r, i) << " vs " << hd[r];
    }
  }
  // p, q >= 0 with no upper bound; x keeps its bounds.
  EXPECT_EQ(rp.variable_bounds().lower[n], 0.0);
  EXPECT_TRUE(std::isinf(rp.variable_bounds().upper[n + 2 * m - 1]));
  EXPECT_EQ(rp.variable_bounds().upper[0], 2.0);
}

// From (-3, 1, 1) the line search fails; restoration finds a point the filter takes, and the
// solve converges to the optimum. Without restoration it ends there.
TEST(SparseSqp, RestorationPhaseLeavesTheWaechterBieglerTrap) {
  WaechterBieglerNlp nlp;
  Vector guess(3);
  guess << -3.0, 1.0, 1.0;
  const SolverResult r = SparseSqpSolver().solve(nlp, guess);
  std::printf("[sqp] Waechter-Biegler from x0 = -3: %s\n", r.message.c_str());
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.brief_report();
  EXPECT_NE(r.message.find("restorations"), std::string::npos) << r.message;
  EXPECT_NEAR(r.solution[0], 1.0, 1e-7);
  EXPECT_NEAR(r.solution[1], 0.0, 1e-7);
  EXPECT_NEAR(r.solution[2], 0.5, 1e-7);
  EXPECT_NEAR(r.objective, 1.0, 1e-7);
  SparseSqpOptions o;
  o.max_restoration_iterations = 0;
  const SolverResult trapped = SparseSqpSolver(o).solve(nlp, guess);
  EXPECT_EQ(trapped.backend_status_name, "LINE_SEARCH_FAILED") << trapped.brief_report();
  EXPECT_GT(trapped.constraint_violation, 1e-3) << trapped.brief_report();
  // A screening solve (CommonOptions::screening) takes no restoration either: it stops where the
  // default options restore, at the same point as with max_restoration_iterations = 0.
  SparseSqpSolver screening_solver;
  CommonOptions screening;
  screening.screening = true;
  screening_solver.set_common_options(screening);
  const SolverResult screened = screening_solver.solve(nlp, guess);
  EXPECT_EQ(screened.backend_status_name, "LINE_SEARCH_FAILED") << screened.brief_report();
  EXPECT_EQ(screened.message.find("restorations"), std::string::npos) << screened.message;
  EXPECT_EQ(screened.iterations, trapped.iterations) << screened.brief_report();
  EXPECT_LT((screened.solution - trapped.solution).lpNorm<Eigen::Infinity>(), 1e-12)
      << screened.brief_report();
}

// From (-2, 1, 1) the line search fails near x0 = -0.93, and restoration converges to (-1, 0, 0),
// a local minimizer of the infeasibility |c|_1 (moving x0 either way raises it): the solve ends
// with RESTORATION_FAILED, not usable, at the point where the line search failed.
TEST(SparseSqp, RestorationAtALocalMinimumOfTheInfeasibilityFails) {
  WaechterBieglerNlp nlp;
  Vector guess(3);
  guess << -2.0, 1.0, 1.0;
  const SolverResult r = SparseSqpSolver().solve(nlp, guess);
  EXPECT_EQ(r.backend_status_name, "RESTORATION_FAILED") << r.brief_report();
  EXPECT_FALSE(is_usable(r.status)) << r.brief_report();
  EXPECT_LT(r.solution[0], -0.5) << r.brief_report();
  EXPECT_GT(r.constraint_violation, 1.0) << r.brief_report();
}

// A problem without the Lagrangian Hessian is refused with a message saying so.
TEST(SparseSqp, RefusesProblemsWithoutHessian) {
  class NoHessian : public DenseNlp {
   public:
    using DenseNlp::DenseNlp;
    bool has_hessian() const override { return false; }
  };
  NoHessian nlp(Matrix::Identity(1, 1), Vector::Zero(1), Matrix(0, 1), Bounds::unbounded(1),
                Bounds{Vector(0), Vector(0)});
  const SolverResult r = SparseSqpSolver().solve(nlp, Vector::Zero(1));
  EXPECT_EQ(r.status, SolverStatus::kInvalidProblem);
  EXPECT_NE(r.message.find("Hessian"), std::string::npos) << r.message;
}

// The periodic S1 cycle (first and last node coupled by x_N = x_0): the SQP on multiple shooting
// through the closed-cycle pipeline, from the fixture's soaring circle. Measured: a feasible
// 16.18 m cycle (tf = 17.7 s; a local optimum); asserted: above the seed's HS figure (Table 2-9,
// 8.6 m).
TEST(SparseSqp, SolvesThePeriodicS1Cycle) {
  auto ocp = testing::make_cycle_ocp(false);
  const auto controls = testing::cycle_controls(false);
  const int steps = 200;
  const SingleShooting ss(ocp, controls, steps);
  SparseSqpSolver solver;
  ClosedCycleNlpOptions o;
  o.transcription = CycleTranscription::kMultipleShooting;
  const ClosedCycleSolveResult r =
      solve_closed_cycle_nlp(ocp, controls, steps, testing::soaring_guess(ss, false), solver, o);
  std::printf("[sqp] S1 %s gain %.6f m, %d iterations, %.2f s\n", r.solve.message.c_str(),
              r.cycle.altitude_gain_m, r.solve.iterations, r.solve.wall_time_s);
  ASSERT_TRUE(is_usable(r.solve.status)) << r.solve.message;
  EXPECT_TRUE(r.cycle.feasible) << r.cycle.summary();
  EXPECT_GT(r.cycle.altitude_gain_m, 8.6) << r.cycle.summary();
}

// The chain problem both SQPs can take: M1's horizon problem after 2 s of closed loop, solved to
// convergence by the Riccati SQP on the controls and by the sparse-KKT SQP on its multiple-shooting
// form (HorizonNlp, the airspeed and flight-path limits as unrelaxed bounds), from the same plan.
// They reach the same optimum: cost to 1e-8 relative, controls to 1e-4.
TEST(SparseSqp, HorizonProblemMatchesTheRiccatiSqp) {
  WarmHorizon warm = warm_horizon(load_scenario("M1"), 40);
  auto& problem = warm.problem;

  SqpOptions ro;
  ro.max_iterations = 500;
  ro.gradient_tolerance = 1e-9;
  RiccatiSqp<8, 2> riccati(*problem, ro);
  for (int i = 0; i < riccati.horizon(); ++i) riccati.controls()[i] = warm.plan[i];
  riccati.rollout();
  const StateBounds8 domain = barrier_domain_bounds(problem->cost_options());
  HorizonNlp<8, 2> nlp(*problem, domain.lower, domain.upper);
  const Vector w0 = nlp.pack(riccati.controls(), riccati.states());

  const SqpResult rr = riccati.solve();
  ASSERT_EQ(rr.status, SqpStatus::kConverged);
  SparseSqpOptions so;
  so.bound_relax = 0.0;
  const SolverResult rs = SparseSqpSolver(so).solve(nlp, w0);
  ASSERT_EQ(rs.status, SolverStatus::kConverged) << rs.brief_report();
  std::printf("[sqp] M1 horizon: riccati %.12g (%d it), sparse %.12g (%d it)\n", rr.cost,
              rr.iterations, rs.objective, rs.iterations);
  EXPECT_NEAR(rs.objective, rr.cost, 1e-8 * std::abs(rr.cost));
  for (int i = 0; i < riccati.horizon(); ++i) {
    const Eigen::Vector2d ui = rs.solution.segment<2>(i * HorizonNlp<8, 2>::kBlock);
    EXPECT_LE((ui - riccati.controls()[i]).lpNorm<Eigen::Infinity>(), 1e-4) << "stage " << i;
  }
}

}  // namespace
}  // namespace updraft::sqp
