// The backends' native options by name (updraft/solvers/backend_options.hpp) on the real Ipopt,
// NLopt and sparse SQP, and the per-iteration history they report.

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "updraft/problems/reference/catalogue.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/solvers/collocation_nlp.hpp"
#include "updraft/solvers/ipopt_solver.hpp"
#include "updraft/solvers/nlopt_solver.hpp"
#include "updraft/sqp/sparse_sqp.hpp"

namespace updraft {
namespace {

using backends::parse_backend_option;
using backends::parse_backend_options;

// The brachistochrone by Hermite-Simpson on 10 intervals from a straight-line guess.
struct Brachistochrone {
  reference::ReferenceProblem p = reference::brachistochrone(10);
  Collocation mesh{p.ocp, CollocationMethod::kHermiteSimpson,
                   CollocationMesh::uniform(10, CollocationMethod::kHermiteSimpson)};
  CollocationNlp nlp{mesh};
  Vector guess() const {
    const Matrix& xs = p.node_state_guess;
    const int n = static_cast<int>(xs.rows());
    Vector t(n);
    for (int i = 0; i < n; ++i) t(i) = i / (n - 1.0);
    return mesh.guess_from_samples(t, xs, Matrix::Constant(n, 1, 0.8),
                                   Vector::Zero(p.ocp->dimensions().np), 1.0);
  }
};

std::string error_of(const std::string& text) {
  try {
    parse_backend_options({text});
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(BackendOptions, IpoptMaxIterEndsAtTheIterationLimit) {
  Brachistochrone b;
  const auto free = backends::make_nlp_solver("ipopt")->solve(b.nlp, b.guess());
  ASSERT_EQ(free.status, SolverStatus::kConverged) << free.message;
  ASSERT_GT(free.iterations, 3);
  const auto solver =
      backends::make_nlp_solver("ipopt", parse_backend_options({"ipopt.max_iter=3"}));
  EXPECT_EQ(dynamic_cast<const IpoptSolver&>(*solver).options().max_iterations, 3);
  const SolverResult r = solver->solve(b.nlp, b.guess());
  EXPECT_EQ(r.iterations, 3);
  EXPECT_EQ(r.backend_status_name, "Maximum_Iterations_Exceeded");
  EXPECT_NE(r.objective, free.objective);
  // The history: Ipopt's iterations 0..3, each with its primal and dual
  // infeasibility, step and regularization.
  int ipopt_records = 0;
  for (const IterationRecord& rec : r.history) {
    // (A closing record at the returned point, if Ipopt evaluated after its last iteration,
    // knows no dual infeasibility.)
    if (rec.phase != "ipopt" || std::isnan(rec.dual_infeasibility)) continue;
    EXPECT_EQ(rec.iteration, ipopt_records);
    EXPECT_TRUE(std::isfinite(rec.objective));
    EXPECT_GE(rec.constraint_violation, 0.0);
    EXPECT_GE(rec.dual_infeasibility, 0.0);
    EXPECT_GE(rec.step_size, 0.0);
    EXPECT_LE(rec.step_size, 1.0);
    EXPECT_GE(rec.regularization, 0.0);
    EXPECT_NE(format_iteration(rec).find("inf_du = "), std::string::npos);
    ++ipopt_records;
  }
  EXPECT_EQ(ipopt_records, 4);  // iterations 0, 1, 2, 3
}

// CommonOptions::max_iterations caps one solve below the backend's own limit: Ipopt's and the
// sparse SQP's iterations, NLopt's evaluations; -1 leaves the backend's limit.
TEST(BackendOptions, CommonMaxIterationsCapsEveryBackend) {
  Brachistochrone b;
  for (const std::string name : {"ipopt", "sqp", "nlopt:slsqp"}) {
    SCOPED_TRACE(name);
    const auto solver = backends::make_nlp_solver(name);
    const SolverResult free = solver->solve(b.nlp, b.guess());
    ASSERT_EQ(free.status, SolverStatus::kConverged) << free.message;
    const int cap = 3;
    ASSERT_GT(free.iterations, cap);  // NLopt's: its evaluations
    CommonOptions common = solver->common_options();
    common.max_iterations = cap;
    solver->set_common_options(common);
    const SolverResult r = solver->solve(b.nlp, b.guess());
    EXPECT_NE(r.status, SolverStatus::kConverged) << r.message;
    if (name == "nlopt:slsqp") {
      EXPECT_LE(r.iterations, cap) << r.message;
    } else {
      EXPECT_EQ(r.iterations, cap) << r.message;
    }
    common.max_iterations = -1;
    solver->set_common_options(common);
    EXPECT_EQ(solver->solve(b.nlp, b.guess()).objective, free.objective);
  }
  CommonOptions bad;
  bad.max_iterations = -2;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(BackendOptions, IpoptOptionsAreTypedByIpoptsRegistry) {
  IpoptOptions o;
  set_ipopt_option(o, "tol", "1e-9");
  set_ipopt_option(o, "linear_solver", "mumps");
  set_ipopt_option(o, "mu_strategy", "adaptive");
  set_ipopt_option(o, "bound_push", "0.05");
  set_ipopt_option(o, "max_soc", "2");
  set_ipopt_option(o, "hessian_approximation", "limited-memory");
  EXPECT_EQ(o.tolerance, 1e-9);
  EXPECT_EQ(o.linear_solver, "mumps");
  EXPECT_EQ(o.string_options.at("mu_strategy"), "adaptive");
  EXPECT_EQ(o.numeric_options.at("bound_push"), 0.05);
  EXPECT_EQ(o.integer_options.at("max_soc"), 2);
  EXPECT_EQ(o.hessian, IpoptHessian::kLimitedMemory);

  EXPECT_EQ(error_of("ipopt.tolerance=1e-9"), "unknown ipopt option 'tolerance'");
  EXPECT_NE(error_of("ipopt.max_iter=many").find("ipopt option max_iter: bad value 'many'"),
            std::string::npos);
  EXPECT_NE(error_of("ipopt.max_iter=2.5").find("an integer"), std::string::npos);
  EXPECT_NE(error_of("ipopt.tol=-1").find("ipopt option tol: bad value '-1' (expected a number >"),
            std::string::npos);
  EXPECT_NE(error_of("ipopt.linear_solver=gauss").find("bad value 'gauss' (expected one of"),
            std::string::npos);
  EXPECT_NE(error_of("ipopt.linear_solver=gauss").find("mumps"), std::string::npos);
}

TEST(BackendOptions, NloptAndSqpOptionsSetTheirFields) {
  const auto options = parse_backend_options(
      {"nlopt.xtol_rel=1e-7", "nlopt.ftol_rel=1e-9", "nlopt.maxeval=50", "sqp.max_iterations=7",
       "sqp.tolerance=1e-5", "sqp.acceptable_tolerance=1e-4", "sqp.second_order_correction=false",
       "ipopt.tol=1e-3"});
  const auto nlopt = backends::make_nlp_solver("nlopt:slsqp", options);
  const NloptOptions& no = dynamic_cast<const NloptSolver&>(*nlopt).options();
  EXPECT_EQ(no.x_relative_tolerance, 1e-7);
  EXPECT_EQ(no.relative_tolerance, 1e-9);
  EXPECT_EQ(no.max_evaluations, 50);
  const auto sqp = backends::make_nlp_solver("sqp", options);
  const sqp::SparseSqpOptions& so = dynamic_cast<const sqp::SparseSqpSolver&>(*sqp).options();
  EXPECT_EQ(so.max_iterations, 7);
  EXPECT_EQ(so.tolerance, 1e-5);
  EXPECT_FALSE(so.second_order_correction);
  // Options of another backend are skipped: Ipopt's tol does not reach the SQP.
  EXPECT_EQ(dynamic_cast<const IpoptSolver&>(*backends::make_nlp_solver("ipopt", options))
                .options()
                .tolerance,
            1e-3);

  // The budget is applied first, the option after it.
  const auto budgeted =
      backends::make_nlp_solver("sqp", 100, parse_backend_options({"sqp.max_iterations=4"}));
  EXPECT_EQ(dynamic_cast<const sqp::SparseSqpSolver&>(*budgeted).options().max_iterations, 4);

  EXPECT_NE(error_of("nlopt.xtol=1").find("unknown nlopt option 'xtol'"), std::string::npos);
  EXPECT_NE(error_of("nlopt.maxeval=0").find("nlopt option maxeval=0: bad value"),
            std::string::npos);
  EXPECT_NE(error_of("nlopt.ftol_rel=x").find("nlopt option ftol_rel: bad value 'x'"),
            std::string::npos);
  EXPECT_NE(error_of("sqp.barrier_decrease=1").find("sqp option barrier_decrease=1: bad value"),
            std::string::npos);
  EXPECT_NE(error_of("sqp.second_order_correction=yes").find("expected true or false"),
            std::string::npos);
  EXPECT_NE(error_of("sqp.tol=1").find("unknown sqp option 'tol'"), std::string::npos);
  EXPECT_NE(error_of("knitro.tol=1").find("unknown backend 'knitro'"), std::string::npos);
  EXPECT_NE(error_of("ipopt.tol").find("is not BACKEND.NAME=VALUE"), std::string::npos);
  // Together: the SQP's acceptable tolerance below its tolerance.
  EXPECT_NE(error_of("sqp.tolerance=1e-3").find("acceptable_tolerance"), std::string::npos);
}

TEST(BackendOptions, SqpMaxIterationsChangesTheResultAndItsHistoryHasEveryField) {
  Brachistochrone b;
  const auto sqp =
      backends::make_nlp_solver("sqp", parse_backend_options({"sqp.max_iterations=2"}));
  const SolverResult r = sqp->solve(b.nlp, b.guess());
  EXPECT_EQ(r.iterations, 2);
  EXPECT_EQ(r.backend_status_name, "MAX_ITERATIONS");
  int records = 0;
  for (const IterationRecord& rec : r.history) {
    if (rec.phase != "sqp" || std::isnan(rec.dual_infeasibility)) continue;
    EXPECT_GE(rec.dual_infeasibility, 0.0);
    EXPECT_GE(rec.step_size, 0.0);
    EXPECT_GE(rec.regularization, 0.0);
    ++records;
  }
  EXPECT_EQ(records, 3);  // iterates 0, 1, 2
}

TEST(BackendOptions, ThinHistoryKeepsTheEndsAndAtMostTheCap) {
  std::vector<IterationRecord> h(5001);
  for (int i = 0; i < 5001; ++i) h[i].iteration = i;
  const auto kept = thin_history(h, 2000);
  EXPECT_LE(kept.size(), 2000u);
  EXPECT_GE(kept.size(), 1000u);
  EXPECT_EQ(kept.front().iteration, 0);
  EXPECT_EQ(kept.back().iteration, 5000);
  EXPECT_EQ(thin_history(std::vector<IterationRecord>(10), 2000).size(), 10u);
}

}  // namespace
}  // namespace updraft
