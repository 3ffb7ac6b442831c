// The constrained-NLP layer: NlpSolver's checks and status semantics, the Ipopt and NLopt backends
// on Hock-Schittkowski 71, error paths (bad options, throwing callbacks, infeasibility) and the
// backend factory.

#include <gtest/gtest.h>

#include <cstdio>
#include <stdexcept>

#include "updraft/cycles/composition.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/solvers/ipopt_solver.hpp"
#include "updraft/solvers/nlopt_solver.hpp"
#include "updraft/solvers/test_problems.hpp"
#include "updraft/sqp/sparse_sqp.hpp"

namespace updraft {
namespace {

// HS071: min x0 x3 (x0 + x1 + x2) + x2  s.t.  x0 x1 x2 x3 >= 25,  sum x_i^2 = 40,  1 <= x <= 5.
// f* = 17.0140172891563 at (1, 4.74299963, 3.82114998, 1.37940829) (Hock & Schittkowski 1981).
class Hs071 : public NlpProblem {
 public:
  Hs071() {
    vb_ = Bounds{Vector::Constant(4, 1.0), Vector::Constant(4, 5.0)};
    cb_ = Bounds{Eigen::Vector2d(25.0, 40.0), Eigen::Vector2d(kInf, 40.0)};
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 4; ++c) jr_.push_back(r), jc_.push_back(c);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c <= r; ++c) hr_.push_back(r), hc_.push_back(c);
  }
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  int num_variables() const override { return 4; }
  int num_constraints() const override { return 2; }
  const Bounds& variable_bounds() const override { return vb_; }
  const Bounds& constraint_bounds() const override { return cb_; }
  double objective(const ConstVectorRef& x) const override {
    maybe_throw();
    return x(0) * x(3) * (x(0) + x(1) + x(2)) + x(2);
  }
  double objective_gradient(const ConstVectorRef& x, VectorRef g) const override {
    g << x(3) * (2 * x(0) + x(1) + x(2)), x(0) * x(3), x(0) * x(3) + 1, x(0) * (x(0) + x(1) + x(2));
    return objective(x);
  }
  void constraints(const ConstVectorRef& x, VectorRef g) const override {
    g << x.prod() + offset_, x.squaredNorm();
  }
  const std::vector<int>& jacobian_rows() const override { return jr_; }
  const std::vector<int>& jacobian_cols() const override { return jc_; }
  void jacobian_values(const ConstVectorRef& x, VectorRef v) const override {
    v << x(1) * x(2) * x(3), x(0) * x(2) * x(3), x(0) * x(1) * x(3), x(0) * x(1) * x(2), 2 * x(0),
        2 * x(1), 2 * x(2), 2 * x(3);
  }
  bool has_hessian() const override { return true; }
  const std::vector<int>& hessian_rows() const override { return hr_; }
  const std::vector<int>& hessian_cols() const override { return hc_; }
  void hessian_values(const ConstVectorRef& x, double s, const ConstVectorRef& l,
                      VectorRef v) const override {
    Eigen::Matrix4d h = Eigen::Matrix4d::Zero();
    h(0, 0) = s * 2 * x(3);
    h(1, 0) = s * x(3);
    h(2, 0) = s * x(3);
    h(3, 0) = s * (2 * x(0) + x(1) + x(2));
    h(3, 1) = s * x(0);
    h(3, 2) = s * x(0);
    h(1, 0) += l(0) * x(2) * x(3);
    h(2, 0) += l(0) * x(1) * x(3);
    h(3, 0) += l(0) * x(1) * x(2);
    h(2, 1) += l(0) * x(0) * x(3);
    h(3, 1) += l(0) * x(0) * x(2);
    h(3, 2) += l(0) * x(0) * x(1);
    for (int i = 0; i < 4; ++i) h(i, i) += l(1) * 2;
    int k = 0;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c <= r; ++c) v(k++) = h(r, c);
  }
  void maybe_throw() const {
    if (throw_after_ >= 0 && ++calls_ > throw_after_) throw std::runtime_error("model blew up");
  }

  int throw_after_ = -1;
  double offset_ = 0.0;  // shift of g0; offset_ = -200 makes the problem infeasible
  mutable int calls_ = 0;

 private:
  Bounds vb_, cb_;
  std::vector<int> jr_, jc_, hr_, hc_;
};

const double kHs071 = 17.0140172891563;
Vector hs071_start() { return Eigen::Vector4d(1.0, 5.0, 5.0, 1.0); }

TEST(Nlp, IpoptExactAndLimitedMemorySolveHs071) {
  for (IpoptHessian h : {IpoptHessian::kExact, IpoptHessian::kLimitedMemory}) {
    IpoptOptions o;
    o.hessian = h;
    const SolverResult r = IpoptSolver(o).solve(Hs071(), hs071_start());
    ASSERT_EQ(r.status, SolverStatus::kConverged) << r.brief_report();
    EXPECT_NEAR(r.objective, kHs071, 1e-6);
    EXPECT_NEAR(r.solution(1), 4.74299963, 1e-6);
    EXPECT_LE(r.constraint_violation, 1e-6);
    EXPECT_EQ(r.backend_status, 0);
    EXPECT_EQ(r.backend_status_name, "Solve_Succeeded");
    EXPECT_EQ(r.constraint_multipliers.size(), 2);
    EXPECT_GT(r.iterations, 0);
    EXPECT_GT(r.grad_evals, 0);
    EXPECT_FALSE(r.history.empty());
  }
}

// HS071's inequality row takes a slack; its equality row a multiplier.
TEST(Nlp, SparseSqpSolvesHs071) {
  const SolverResult r = sqp::SparseSqpSolver().solve(Hs071(), hs071_start());
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.brief_report();
  EXPECT_NEAR(r.objective, kHs071, 1e-6);
  EXPECT_NEAR(r.solution(1), 4.74299963, 1e-6);
  EXPECT_LE(r.constraint_violation, 1e-6);
  EXPECT_EQ(r.backend_status_name, "SOLVED");
  ASSERT_EQ(r.constraint_multipliers.size(), 2);
  // Ipopt's multipliers at the same optimum (same convention, L = f + lambda'g).
  const SolverResult ipopt = IpoptSolver().solve(Hs071(), hs071_start());
  EXPECT_LE((r.constraint_multipliers - ipopt.constraint_multipliers).lpNorm<Eigen::Infinity>(),
            1e-5);
  EXPECT_GT(r.iterations, 0);
  EXPECT_FALSE(r.history.empty());
}

TEST(Nlp, NloptConstrainedAlgorithmsSolveHs071) {
  // Local methods to 1e-6; ISRES (stochastic, global) only to 1e-2.
  for (const auto& [algorithm, tol] : std::vector<std::pair<std::string, double>>{
           {"slsqp", 1e-6}, {"cobyla", 1e-5}, {"isres", 5e-2}}) {
    NloptOptions o;
    o.algorithm = algorithm;
    o.constraint_tolerance = algorithm == "isres" ? 1e-3 : 1e-8;
    o.max_evaluations = algorithm == "isres" ? 200000 : 20000;
    NloptSolver solver(o);
    // ISRES meets its constraints to 1e-3 only: the verdict, scaled by the bounds 25 and 40, at
    // 1e-4 (the default 1e-6 for the local methods).
    if (algorithm == "isres") solver.mutable_common_options().feasibility_tolerance = 1e-4;
    const SolverResult r = solver.solve(Hs071(), hs071_start());
    ASSERT_TRUE(is_usable(r.status)) << algorithm << ": " << r.brief_report();
    EXPECT_NEAR(r.objective, kHs071, tol * kHs071) << algorithm;
    EXPECT_EQ(r.solver_name, "nlopt:" + algorithm);
  }
}

TEST(Nlp, InequalityOnlyAlgorithmsRejectEqualities) {
  for (const std::string a : {"mma", "ccsaq", "lbfgs", "bobyqa"}) {
    NloptOptions o;
    o.algorithm = a;
    const SolverResult r = NloptSolver(o).solve(Hs071(), hs071_start());
    EXPECT_EQ(r.status, SolverStatus::kInvalidProblem) << a;
    EXPECT_NE(r.message.find("equality"), std::string::npos) << r.message;
  }
}

TEST(Nlp, MmaAndCcsaqHandleInequalities) {
  // Convex: min (x0 - 2)^2 + (x1 - 1)^2  s.t.  x0^2 - x1 <= 0,  x0 + x1 <= 2;  x* = (1, 1), f* = 1
  // (both constraints active). (MMA stalls on HS071 from the standard start: XTOL at f = 24.6.)
  class Convex : public NlpProblem {
   public:
    int num_variables() const override { return 2; }
    int num_constraints() const override { return 2; }
    const Bounds& variable_bounds() const override { return vb_; }
    const Bounds& constraint_bounds() const override { return cb_; }
    double objective(const ConstVectorRef& x) const override {
      return (x(0) - 2) * (x(0) - 2) + (x(1) - 1) * (x(1) - 1);
    }
    double objective_gradient(const ConstVectorRef& x, VectorRef g) const override {
      g << 2 * (x(0) - 2), 2 * (x(1) - 1);
      return objective(x);
    }
    void constraints(const ConstVectorRef& x, VectorRef g) const override {
      g << x(0) * x(0) - x(1), x(0) + x(1);
    }
    const std::vector<int>& jacobian_rows() const override { return r_; }
    const std::vector<int>& jacobian_cols() const override { return c_; }
    void jacobian_values(const ConstVectorRef& x, VectorRef v) const override {
      v << 2 * x(0), -1.0, 1.0, 1.0;
    }
    Bounds vb_{Vector::Constant(2, -10.0), Vector::Constant(2, 10.0)};
    Bounds cb_{Vector::Constant(2, -Hs071::kInf), Eigen::Vector2d(0.0, 2.0)};
    std::vector<int> r_{0, 0, 1, 1}, c_{0, 1, 0, 1};
  };
  for (const std::string a : {"mma", "ccsaq"}) {
    NloptOptions o;
    o.algorithm = a;
    o.constraint_tolerance = 1e-6;
    o.relative_tolerance = 1e-14;
    const SolverResult r = NloptSolver(o).solve(Convex(), Eigen::Vector2d(-1.0, 3.0));
    ASSERT_TRUE(is_usable(r.status)) << a << ": " << r.brief_report();
    EXPECT_NEAR(r.objective, 1.0, 1e-5) << a;
    EXPECT_NEAR(r.solution(0), 1.0, 1e-4) << a;
  }
}

TEST(Nlp, BoxProblemsAreSolvedAsUnconstrainedNlps) {
  RosenbrockProblem rosen(4, -2.0, 2.0);
  for (const std::string name : {"ipopt", "nlopt:slsqp", "nlopt:lbfgs", "nlopt:mma"}) {
    auto solver = backends::make_solver(name);
    const SolverResult r = solver->solve(rosen, Vector::Constant(4, -1.2));
    ASSERT_EQ(r.status, SolverStatus::kConverged) << name << ": " << r.brief_report();
    EXPECT_NEAR(r.objective, 0.0, 1e-8) << name;
    EXPECT_LT((r.solution - Vector::Ones(4)).norm(), 1e-4) << name;
    EXPECT_GT(r.grad_evals, 0) << name;
  }
  // Without a gradient: refused.
  FunctionProblem nograd(rosen.bounds(), [&](const ConstVectorRef& v) { return rosen.value(v); });
  EXPECT_EQ(IpoptSolver().solve(nograd, Vector::Zero(4)).status, SolverStatus::kInvalidProblem);
}

TEST(Nlp, OptionsAreValidatedWithFieldAndValue) {
  IpoptOptions o;
  o.tolerance = -1.0;
  SolverResult r = IpoptSolver(o).solve(Hs071(), hs071_start());
  EXPECT_EQ(r.status, SolverStatus::kInvalidOptions);
  EXPECT_NE(r.message.find("IpoptOptions.tolerance"), std::string::npos) << r.message;
  // A pass-through name Ipopt does not know.
  IpoptOptions p;
  p.numeric_options["no_such_option"] = 1.0;
  r = IpoptSolver(p).solve(Hs071(), hs071_start());
  EXPECT_EQ(r.status, SolverStatus::kInvalidOptions);
  EXPECT_NE(r.message.find("no_such_option"), std::string::npos) << r.message;
  // A valid pass-through option takes effect: one iteration only.
  IpoptOptions q;
  q.integer_options["max_iter"] = 1;
  r = IpoptSolver(q).solve(Hs071(), hs071_start());
  EXPECT_EQ(r.backend_status_name, "Maximum_Iterations_Exceeded");
  EXPECT_EQ(r.iterations, 1);
  NloptOptions n;
  n.algorithm = "newton";
  r = NloptSolver(n).solve(Hs071(), hs071_start());
  EXPECT_EQ(r.status, SolverStatus::kInvalidOptions);
  EXPECT_NE(r.message.find("NloptOptions.algorithm"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("newton"), std::string::npos) << r.message;
}

TEST(Nlp, ExceptionsInCallbacksBecomeEvaluationErrors) {
  Hs071 p;
  p.throw_after_ = 5;
  SolverResult r = IpoptSolver().solve(p, hs071_start());
  EXPECT_EQ(r.status, SolverStatus::kEvaluationError) << r.brief_report();
  EXPECT_NE(r.message.find("model blew up"), std::string::npos) << r.message;
  for (const std::string a : {"slsqp", "cobyla"}) {
    Hs071 q;
    q.throw_after_ = 5;
    NloptOptions o;
    o.algorithm = a;
    r = NloptSolver(o).solve(q, hs071_start());
    EXPECT_EQ(r.status, SolverStatus::kEvaluationError) << a << ": " << r.brief_report();
    EXPECT_NE(r.message.find("model blew up"), std::string::npos) << r.message;
    EXPECT_EQ(r.backend_status_name, "NLOPT_FORCED_STOP");
  }
  Hs071 q;
  q.throw_after_ = 5;
  r = sqp::SparseSqpSolver().solve(q, hs071_start());
  EXPECT_EQ(r.status, SolverStatus::kEvaluationError) << r.brief_report();
  EXPECT_NE(r.message.find("model blew up"), std::string::npos) << r.message;
}

TEST(Nlp, InfeasibleProblemsAreNotUsable) {
  Hs071 p;
  p.offset_ = -1000.0;  // x0 x1 x2 x3 >= 1025 is impossible in [1, 5]^4 with sum x^2 = 40
  const SolverResult r = IpoptSolver().solve(p, hs071_start());
  EXPECT_EQ(r.status, SolverStatus::kInfeasible) << r.brief_report();
  EXPECT_FALSE(is_usable(r.status));
  EXPECT_GT(r.constraint_violation, 1.0);
  const SolverResult s = backends::make_nlp_solver("nlopt:slsqp")->solve(p, hs071_start());
  EXPECT_EQ(s.status, SolverStatus::kInfeasible) << s.brief_report();
  const SolverResult q = backends::make_nlp_solver("sqp")->solve(p, hs071_start());
  EXPECT_FALSE(is_usable(q.status)) << q.brief_report();
  EXPECT_GT(q.constraint_violation, 1.0);
}

TEST(Nlp, CallbackStopsTheBackends) {
  for (const std::string name : {"ipopt", "sqp", "nlopt:slsqp"}) {
    auto solver = backends::make_nlp_solver(name);
    int calls = 0;
    solver->mutable_common_options().callback = [&](const IterationRecord&) { return ++calls < 3; };
    const SolverResult r = solver->solve(Hs071(), hs071_start());
    EXPECT_TRUE(r.status == SolverStatus::kUserStopped || r.status == SolverStatus::kInfeasible)
        << name << ": " << r.brief_report();
    EXPECT_EQ(calls, 3) << name;
  }
}

TEST(Nlp, ProblemChecks) {
  Hs071 p;
  EXPECT_EQ(IpoptSolver().solve(p, Vector::Zero(3)).status, SolverStatus::kInvalidProblem);
  Vector nan_start = hs071_start();
  nan_start(0) = std::nan("");
  EXPECT_EQ(IpoptSolver().solve(p, nan_start).status, SolverStatus::kInvalidProblem);
  NloptOptions o;
  o.algorithm = "direct";  // needs finite bounds and no constraints
  EXPECT_EQ(NloptSolver(o).solve(p, hs071_start()).status, SolverStatus::kInvalidProblem);
}

TEST(Nlp, FactoryKnowsEveryBackend) {
  EXPECT_EQ(backends::make_solver("ipopt")->name(), "ipopt");
  EXPECT_EQ(backends::make_solver("nlopt:slsqp")->name(), "nlopt:slsqp");
  EXPECT_EQ(backends::make_solver("pso")->name(), "pso");
  EXPECT_EQ(backends::make_solver("sqp")->name(), "sqp");
  EXPECT_TRUE(backends::is_nlp_solver("sqp"));
  EXPECT_EQ(cycle_transcription_for("sqp"), CycleTranscription::kMultipleShooting);
  const auto budgeted = backends::make_nlp_solver("sqp", 7);
  EXPECT_EQ(dynamic_cast<const sqp::SparseSqpSolver&>(*budgeted).options().max_iterations, 7);
  EXPECT_EQ(backends::solver_names().size(), 5u + nlopt_algorithm_names().size());
  for (const auto& n : backends::solver_names()) EXPECT_EQ(backends::make_solver(n)->name(), n);
  try {
    backends::make_solver("nlopt:newton");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nlopt:slsqp"), std::string::npos) << e.what();
  }
  EXPECT_THROW(make_solver("ipopt"), std::invalid_argument);  // the base factory stays backend-free
}

}  // namespace
}  // namespace updraft
