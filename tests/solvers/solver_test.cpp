// Tests of the common solver layer: statuses, validation, counting, callbacks, the factory.

#include "updraft/solvers/solver.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "updraft/solvers/solvers.hpp"

namespace updraft {
namespace {

std::vector<std::unique_ptr<Solver>> all_solvers() {
  std::vector<std::unique_ptr<Solver>> solvers;
  for (const char* name : {"pso", "ds", "hybrid"}) solvers.push_back(make_solver(name));
  return solvers;
}

TEST(SolverStatus, UsabilityAndNames) {
  EXPECT_TRUE(is_usable(SolverStatus::kConverged));
  EXPECT_TRUE(is_usable(SolverStatus::kBudgetExhausted));
  EXPECT_TRUE(is_usable(SolverStatus::kTimeLimitReached));
  EXPECT_TRUE(is_usable(SolverStatus::kStalled));
  EXPECT_TRUE(is_usable(SolverStatus::kLineSearchFailed));
  EXPECT_TRUE(is_usable(SolverStatus::kUserStopped));
  EXPECT_FALSE(is_usable(SolverStatus::kInvalidOptions));
  EXPECT_FALSE(is_usable(SolverStatus::kInvalidProblem));
  EXPECT_FALSE(is_usable(SolverStatus::kEvaluationError));
  EXPECT_STREQ(to_string(SolverStatus::kConverged), "CONVERGED");
  EXPECT_STREQ(to_string(SolverStatus::kInvalidProblem), "INVALID_PROBLEM");
  EXPECT_STREQ(to_string(SolverStatus::kEvaluationError), "EVALUATION_ERROR");
}

TEST(Factory, MakesTheNamedSolvers) {
  EXPECT_EQ(make_solver("pso")->name(), "pso");
  EXPECT_EQ(make_solver("ds")->name(), "ds");
  EXPECT_EQ(make_solver("hybrid")->name(), "hybrid");
  try {
    make_solver("ipopt");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown solver 'ipopt' (expected pso, ds, hybrid)");
  }
}

// Expects `options.validate()` to throw a message naming `field` and `value`, and solve() to
// report kInvalidOptions with the same message.
template <typename Options, typename SolverType>
void expect_invalid(const Options& options, const std::string& field, const std::string& value) {
  try {
    options.validate();
    ADD_FAILURE() << field << ": expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(field), std::string::npos) << message;
    EXPECT_NE(message.find("got " + value), std::string::npos) << message;
  }
  RosenbrockProblem problem(2, -2.0, 2.0);
  const SolverResult result = SolverType(options).solve(problem, Vector::Zero(2));
  EXPECT_EQ(result.status, SolverStatus::kInvalidOptions) << field;
  EXPECT_FALSE(is_usable(result.status));
  EXPECT_NE(result.message.find(field), std::string::npos) << result.message;
  EXPECT_EQ(result.cost_evals, 0);
}

TEST(Options, DefaultsAreValid) {
  EXPECT_NO_THROW(PsoOptions().validate());
  EXPECT_NO_THROW(DsOptions().validate());
  EXPECT_NO_THROW(HybridOptions().validate());
  EXPECT_NO_THROW(CommonOptions().validate());
  const HybridOptions h;
  EXPECT_EQ(h.pso.num_particles, 25);
  EXPECT_EQ(h.pso.neighbours, 8);
  EXPECT_EQ(h.pso.inertia_start, 0.9);
  EXPECT_EQ(h.pso.inertia_end, 0.4);
  EXPECT_EQ(h.pso.c1, 2.0);
  EXPECT_EQ(h.pso.c2, 2.0);
  EXPECT_EQ(h.init_region_fraction, 0.05);
  EXPECT_EQ(h.initial_pso_iterations, 40);
  EXPECT_EQ(h.ds_steps, 20);
  EXPECT_EQ(h.subsequent_pso_iterations, 30);
}

TEST(Options, PsoFieldsAreValidated) {
  try {
    PsoOptions o;
    o.num_particles = 0;
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "PsoOptions.num_particles must be >= 2, got 0");
  }
  using S = PsoSolver;
  auto with = [](std::function<void(PsoOptions&)> set) {
    PsoOptions o;
    set(o);
    return o;
  };
  expect_invalid<PsoOptions, S>(with([](auto& o) { o.num_particles = 1; }),
                                "PsoOptions.num_particles", "1");
  expect_invalid<PsoOptions, S>(with([](auto& o) { o.neighbours = -2; }), "PsoOptions.neighbours",
                                "-2");
  expect_invalid<PsoOptions, S>(with([](auto& o) { o.inertia_start = -0.5; }),
                                "PsoOptions.inertia_start", "-0.5");
  expect_invalid<PsoOptions, S>(with([](auto& o) { o.inertia_end = NAN; }),
                                "PsoOptions.inertia_end", "nan");
  expect_invalid<PsoOptions, S>(with([](auto& o) { o.c1 = -1.0; }), "PsoOptions.c1", "-1");
  expect_invalid<PsoOptions, S>(with([](auto& o) { o.c2 = INFINITY; }), "PsoOptions.c2", "inf");
  expect_invalid<PsoOptions, S>(with([](auto& o) { o.max_iterations = -1; }),
                                "PsoOptions.max_iterations", "-1");
  expect_invalid<PsoOptions, S>(with([](auto& o) { o.init_region_fraction = 0.0; }),
                                "PsoOptions.init_region_fraction", "0");
  expect_invalid<PsoOptions, S>(with([](auto& o) { o.init_region_fraction = 1.5; }),
                                "PsoOptions.init_region_fraction", "1.5");
  expect_invalid<PsoOptions, S>(with([](auto& o) { o.velocity_clamp_fraction = 0.0; }),
                                "PsoOptions.velocity_clamp_fraction", "0");
  expect_invalid<PsoOptions, S>(with([](auto& o) { o.collapse_tolerance = -1e-3; }),
                                "PsoOptions.collapse_tolerance", "-0.001");
  expect_invalid<PsoOptions, S>(with([](auto& o) { o.max_stall_iterations = -3; }),
                                "PsoOptions.max_stall_iterations", "-3");
  expect_invalid<PsoOptions, S>(with([](auto& o) { o.num_threads = -1; }), "PsoOptions.num_threads",
                                "-1");
}

TEST(Options, DsFieldsAreValidated) {
  using S = DirectShootingSolver;
  auto with = [](std::function<void(DsOptions&)> set) {
    DsOptions o;
    set(o);
    return o;
  };
  expect_invalid<DsOptions, S>(with([](auto& o) { o.max_iterations = -1; }),
                               "DsOptions.max_iterations", "-1");
  expect_invalid<DsOptions, S>(with([](auto& o) { o.active_set_tolerance = -1.0; }),
                               "DsOptions.active_set_tolerance", "-1");
  expect_invalid<DsOptions, S>(with([](auto& o) { o.sigma1 = 0.0; }), "DsOptions.sigma1", "0");
  expect_invalid<DsOptions, S>(with([](auto& o) { o.sigma2 = 0.5; }), "DsOptions.sigma2", "0.5");
  expect_invalid<DsOptions, S>(with([](auto& o) { o.restart_interval = -1; }),
                               "DsOptions.restart_interval", "-1");
  expect_invalid<DsOptions, S>(with([](auto& o) { o.armijo_eta = 1.0; }), "DsOptions.armijo_eta",
                               "1");
  expect_invalid<DsOptions, S>(with([](auto& o) { o.backtrack_beta = 1.5; }),
                               "DsOptions.backtrack_beta", "1.5");
  expect_invalid<DsOptions, S>(with([](auto& o) { o.initial_step = 0.0; }),
                               "DsOptions.initial_step", "0");
  expect_invalid<DsOptions, S>(with([](auto& o) { o.max_step = 0.5; }), "DsOptions.max_step",
                               "0.5");
  expect_invalid<DsOptions, S>(with([](auto& o) { o.max_backtracks = 0; }),
                               "DsOptions.max_backtracks", "0");
  expect_invalid<DsOptions, S>(with([](auto& o) { o.gradient_tolerance = -1.0; }),
                               "DsOptions.gradient_tolerance", "-1");
  expect_invalid<DsOptions, S>(with([](auto& o) { o.function_tolerance = NAN; }),
                               "DsOptions.function_tolerance", "nan");
  expect_invalid<DsOptions, S>(with([](auto& o) {
                                 o.scaling = DsScaling::kCustom;
                                 o.custom_scaling = Vector::Ones(2);
                                 o.custom_scaling[1] = -2.0;
                               }),
                               "DsOptions.custom_scaling[1]", "-2");
}

TEST(Options, HybridFieldsAreValidated) {
  using S = HybridSolver;
  auto with = [](std::function<void(HybridOptions&)> set) {
    HybridOptions o;
    set(o);
    return o;
  };
  expect_invalid<HybridOptions, S>(with([](auto& o) { o.initial_pso_iterations = -1; }),
                                   "HybridOptions.initial_pso_iterations", "-1");
  expect_invalid<HybridOptions, S>(with([](auto& o) { o.ds_steps = 0; }), "HybridOptions.ds_steps",
                                   "0");
  expect_invalid<HybridOptions, S>(with([](auto& o) { o.subsequent_pso_iterations = -5; }),
                                   "HybridOptions.subsequent_pso_iterations", "-5");
  expect_invalid<HybridOptions, S>(with([](auto& o) { o.init_region_fraction = 2.0; }),
                                   "HybridOptions.init_region_fraction", "2");
  expect_invalid<HybridOptions, S>(with([](auto& o) { o.max_cycles = 0; }),
                                   "HybridOptions.max_cycles", "0");
  expect_invalid<HybridOptions, S>(with([](auto& o) { o.ds_progress_tolerance = -1.0; }),
                                   "HybridOptions.ds_progress_tolerance", "-1");
  expect_invalid<HybridOptions, S>(with([](auto& o) { o.max_unproductive_restarts = 0; }),
                                   "HybridOptions.max_unproductive_restarts", "0");
  expect_invalid<HybridOptions, S>(with([](auto& o) { o.min_region_fraction = -0.1; }),
                                   "HybridOptions.min_region_fraction", "-0.1");
  expect_invalid<HybridOptions, S>(with([](auto& o) { o.min_region_ratio = 0.0; }),
                                   "HybridOptions.min_region_ratio", "0");
  expect_invalid<HybridOptions, S>(with([](auto& o) { o.polish_max_iterations = -1; }),
                                   "HybridOptions.polish_max_iterations", "-1");
  // Nested options are validated too.
  expect_invalid<HybridOptions, S>(with([](auto& o) { o.pso.c1 = -2.0; }), "PsoOptions.c1", "-2");
  expect_invalid<HybridOptions, S>(with([](auto& o) { o.ds.sigma1 = 2.0; }), "DsOptions.sigma1",
                                   "2");
}

TEST(Options, CommonFieldsAreValidated) {
  RosenbrockProblem problem(2, -2.0, 2.0);
  for (auto& solver : all_solvers()) {
    solver->mutable_common_options().max_wall_time_s = 0.0;
    const SolverResult r = solver->solve(problem, Vector::Zero(2));
    EXPECT_EQ(r.status, SolverStatus::kInvalidOptions);
    EXPECT_NE(r.message.find("CommonOptions.max_wall_time_s"), std::string::npos) << r.message;
    solver->mutable_common_options().max_wall_time_s = INFINITY;
    solver->mutable_common_options().verbosity = -1;
    EXPECT_EQ(solver->solve(problem, Vector::Zero(2)).status, SolverStatus::kInvalidOptions);
  }
}

TEST(Status, InvalidBoundsAreAnInvalidProblem) {
  Bounds bounds{Vector::Constant(2, -1.0), Vector::Constant(2, 1.0)};
  bounds.lower[1] = 2.0;  // lower > upper
  FunctionProblem problem(
      bounds, [](const ConstVectorRef& v) { return v.squaredNorm(); },
      [](const ConstVectorRef& v, VectorRef g) {
        g = 2.0 * v;
        return v.squaredNorm();
      });
  for (auto& solver : all_solvers()) {
    const SolverResult r = solver->solve(problem, Vector::Zero(2));
    EXPECT_EQ(r.status, SolverStatus::kInvalidProblem) << solver->name();
    EXPECT_FALSE(is_usable(r.status));
    EXPECT_NE(r.message.find("inconsistent bounds for v[1]"), std::string::npos) << r.message;
    EXPECT_EQ(r.cost_evals, 0);
  }
  Bounds nan_bounds{Vector::Constant(2, -1.0), Vector::Constant(2, NAN)};
  FunctionProblem nan_problem(nan_bounds, [](const ConstVectorRef& v) { return 0.0; });
  EXPECT_EQ(PsoSolver().solve(nan_problem, Vector::Zero(2)).status, SolverStatus::kInvalidProblem);
  Bounds wrong_size{Vector::Constant(2, -1.0), Vector::Constant(3, 1.0)};
  FunctionProblem size_problem(wrong_size, [](const ConstVectorRef& v) { return 0.0; });
  EXPECT_EQ(PsoSolver().solve(size_problem, Vector::Zero(2)).status, SolverStatus::kInvalidProblem);
}

TEST(Status, NonFiniteGuessOrInitialValueIsAnInvalidProblem) {
  RosenbrockProblem problem(2, -2.0, 2.0);
  Vector guess = Vector::Zero(2);
  guess[0] = NAN;
  for (auto& solver : all_solvers()) {
    const SolverResult r = solver->solve(problem, guess);
    EXPECT_EQ(r.status, SolverStatus::kInvalidProblem) << solver->name();
    EXPECT_NE(r.message.find("not finite"), std::string::npos) << r.message;
    EXPECT_EQ(solver->solve(problem, Vector::Zero(3)).status, SolverStatus::kInvalidProblem);
  }
  FunctionProblem nan_value(problem.bounds(), [](const ConstVectorRef& v) { return NAN; });
  const SolverResult r = PsoSolver().solve(nan_value, Vector::Zero(2));
  EXPECT_EQ(r.status, SolverStatus::kInvalidProblem);
  EXPECT_NE(r.message.find("objective at the initial guess is not finite"), std::string::npos);
  EXPECT_EQ(r.cost_evals, 1);
}

TEST(Status, GuessOutsideTheBoundsIsProjectedWithANote) {
  RosenbrockProblem problem(2, -2.0, 2.0);
  DsOptions options;
  options.max_iterations = 0;
  const SolverResult r = DirectShootingSolver(options).solve(problem, Vector::Constant(2, 5.0));
  EXPECT_EQ(r.status, SolverStatus::kBudgetExhausted);
  EXPECT_EQ(r.solution, Vector::Constant(2, 2.0));
  EXPECT_NE(r.message.find("projected"), std::string::npos) << r.message;
}

TEST(Status, ThrowingObjectiveIsAnEvaluationError) {
  RosenbrockProblem rosenbrock(2, -2.0, 2.0);
  std::atomic<int> calls{0};
  // Throws from the 30th evaluation on (inside PSO worker threads, or in a DS line search).
  auto value = [&](const ConstVectorRef& v) {
    if (++calls >= 30) throw std::runtime_error("model blew up");
    return rosenbrock.value(v);
  };
  FunctionProblem problem(rosenbrock.bounds(), value, [&](const ConstVectorRef& v, VectorRef g) {
    if (++calls >= 30) throw std::runtime_error("model blew up");
    return rosenbrock.value_and_gradient(v, g);
  });
  PsoOptions pso;
  pso.num_threads = 2;
  for (auto solver : std::vector<std::shared_ptr<Solver>>{std::make_shared<PsoSolver>(pso),
                                                          std::make_shared<DirectShootingSolver>(),
                                                          std::make_shared<HybridSolver>()}) {
    calls = 0;
    const SolverResult r = solver->solve(problem, Vector::Constant(2, -1.0));
    EXPECT_EQ(r.status, SolverStatus::kEvaluationError) << solver->name();
    EXPECT_FALSE(is_usable(r.status));
    EXPECT_NE(r.message.find("model blew up"), std::string::npos) << r.message;
    EXPECT_EQ(r.solution, Vector::Constant(2, -1.0));
  }
  // Throwing at the very first evaluation too.
  FunctionProblem always(rosenbrock.bounds(),
                         [](const ConstVectorRef&) -> double { throw std::runtime_error("no"); });
  EXPECT_EQ(PsoSolver().solve(always, Vector::Zero(2)).status, SolverStatus::kEvaluationError);
}

TEST(Status, CallbackReturningFalseStopsEarly) {
  RosenbrockProblem problem(4, -2.0, 2.0);
  for (auto& solver : all_solvers()) {
    int seen = 0;
    solver->mutable_common_options().callback = [&](const IterationRecord& record) {
      EXPECT_EQ(record.iteration, seen);
      ++seen;
      return record.iteration < 5;
    };
    const SolverResult r = solver->solve(problem, Vector::Zero(4));
    EXPECT_EQ(r.status, SolverStatus::kUserStopped) << solver->name();
    EXPECT_TRUE(is_usable(r.status));
    EXPECT_EQ(seen, 6);
    EXPECT_EQ(r.history.size(), 6u);
    EXPECT_LE(r.objective, problem.value(Vector::Zero(4)));
    EXPECT_EQ(r.objective, problem.value(r.solution));
  }
}

// A solver that evaluates after its last record (as a failed line search does): solve() closes
// the history with a record at the returned point, whose counts are the result's; a solver whose
// last record is current gets none.
class TrailingEvaluations : public Solver {
 public:
  explicit TrailingEvaluations(int trailing) : trailing_(trailing) {}
  std::string name() const override { return "trailing"; }

 protected:
  SolverResult do_solve(const BoxProblem& problem, const Vector& guess,
                        SolveContext& context) const override {
    context.report(context.initial_objective(), 0.0, "trailing/start");
    Vector x = guess;
    for (int k = 0; k < trailing_; ++k) x[0] += 0.01, (void)problem.value(x);
    SolverResult r;
    r.status = SolverStatus::kLineSearchFailed;
    r.solution = guess;
    r.objective = context.initial_objective();
    return r;
  }

 private:
  int trailing_;
};

TEST(Status, HistoryEndsWithTheResultsCounts) {
  RosenbrockProblem problem(2, -2.0, 2.0);
  const SolverResult r = TrailingEvaluations(3).solve(problem, Vector::Zero(2));
  ASSERT_EQ(r.history.size(), 2u);
  EXPECT_EQ(r.history[0].cost_evals, 1);
  EXPECT_EQ(r.history.back().cost_evals, r.cost_evals);
  EXPECT_EQ(r.cost_evals, 4);
  EXPECT_EQ(r.history.back().iteration, 1);
  EXPECT_EQ(r.history.back().phase, "trailing/start");
  EXPECT_EQ(r.history.back().objective, r.objective);
  const SolverResult none = TrailingEvaluations(0).solve(problem, Vector::Zero(2));
  EXPECT_EQ(none.history.size(), 1u);
  EXPECT_EQ(none.history.back().cost_evals, none.cost_evals);
}

TEST(Status, WallTimeLimit) {
  RosenbrockProblem problem(4, -2.0, 2.0);
  for (auto& solver : all_solvers()) {
    solver->mutable_common_options().max_wall_time_s = 1e-12;
    const SolverResult r = solver->solve(problem, Vector::Zero(4));
    EXPECT_EQ(r.status, SolverStatus::kTimeLimitReached) << solver->name();
    EXPECT_TRUE(is_usable(r.status));
    EXPECT_EQ(r.history.size(), 1u);
  }
}

TEST(Logging, GoesToTheSinkOnlyWhenVerbose) {
  RosenbrockProblem problem(2, -2.0, 2.0);
  std::vector<std::string> lines;
  DirectShootingSolver solver;
  solver.mutable_common_options().log_sink = [&](const std::string& l) { lines.push_back(l); };
  solver.solve(problem, Vector::Zero(2));
  EXPECT_TRUE(lines.empty());
  solver.mutable_common_options().verbosity = 1;
  const SolverResult r = solver.solve(problem, Vector::Zero(2));
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], r.brief_report());
  EXPECT_NE(lines[0].find("ds: CONVERGED"), std::string::npos) << lines[0];
  solver.mutable_common_options().verbosity = 2;
  lines.clear();
  const SolverResult r2 = solver.solve(problem, Vector::Zero(2));
  EXPECT_EQ(lines.size(), r2.history.size() + 1);
}

}  // namespace
}  // namespace updraft
