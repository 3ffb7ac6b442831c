// Conformance suite: every NLP backend on every reference problem it can take
// (problems/include/updraft/problems/reference), against the problem's known optimum.
//
// Tolerances (relative, |J - J*| / max(1, |J*|)):
//  - continuous optima (Bryson-Denham, brachistochrone) and the 6-digit COPS values (Goddard,
//    particle steering): the problem's own tolerance (1e-4, resp. 1e-5) at the mesh stated in the
//    case; these meshes are where the RK4 / piecewise-constant transcription has converged to that
//    tolerance (measured: see the printed table);
//  - random LQ: the exact discrete optimum (Riccati of the RK4 step) at any mesh, 1e-8 for the
//    gradient-based local methods, looser for derivative-free and global ones (stated per case);
//  - coarse-mesh cases of SLSQP (dense, O(n^3)) are compared with Ipopt on the same mesh and
//    transcription family (the SS and MS optima of one mesh coincide), to 1e-6.
// Every case prints one table row: problem, backend, transcription, mesh, value, reference, error,
// time.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <functional>
#include <optional>

#include "problems/glider_fixtures.hpp"
#include "updraft/problems/reference/catalogue.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/solvers/ipopt_solver.hpp"
#include "updraft/solvers/nlopt_solver.hpp"
#include "updraft/solvers/nlp_adapters.hpp"
#include "updraft/sqp/sparse_sqp.hpp"

namespace updraft {
namespace {

using reference::ReferenceProblem;

enum class Form { kMultiple, kSingle };

struct Outcome {
  SolverResult result;
  double seconds = 0.0;
};

Outcome run(const ReferenceProblem& p, Form form, const NlpSolver& solver) {
  const auto start = std::chrono::steady_clock::now();
  Outcome o;
  if (form == Form::kMultiple) {
    MultipleShooting ms(p.ocp, p.controls, p.steps);
    MultipleShootingNlp nlp(ms);
    o.result = solver.solve(nlp, reference::multiple_shooting_guess(ms, p));
  } else {
    SingleShooting ss(p.ocp, p.controls, p.steps);
    SingleShootingNlp nlp(ss);
    o.result = solver.solve(nlp, p.single_shooting_guess);
  }
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return o;
}

void print_row(const ReferenceProblem& p, const NlpSolver& s, Form form, const Outcome& o,
               double reference, const std::string& what) {
  const double err = std::abs(o.result.objective - reference) / std::max(1.0, std::abs(reference));
  std::printf("[catalogue] %-18s %-13s %s N=%-4d J=%.10f ref=%.10f (%s) relerr=%.2e t=%.2fs %s\n",
              p.name.c_str(), s.name().c_str(), form == Form::kMultiple ? "MS" : "SS", p.steps,
              o.result.objective, reference, what.c_str(), err, o.seconds,
              to_string(o.result.status));
}

// Solves and checks against the problem's own reference.
void expect_reference(const ReferenceProblem& p, Form form, const NlpSolver& solver,
                      std::optional<double> tolerance = std::nullopt) {
  const Outcome o = run(p, form, solver);
  print_row(p, solver, form, o, p.reference_objective, p.reference_kind);
  ASSERT_TRUE(is_usable(o.result.status)) << p.name << " " << o.result.brief_report();
  EXPECT_LE(p.relative_error(o.result.objective), tolerance.value_or(p.relative_tolerance))
      << p.name << " " << solver.name() << " J = " << o.result.objective
      << " J* = " << p.reference_objective;
}

// Solves with `solver` and with Ipopt (MS, exact Hessian) on the same mesh; compares.
void expect_same_mesh(const ReferenceProblem& p, Form form, const NlpSolver& solver,
                      double tolerance = 1e-6) {
  const Outcome ref = run(p, Form::kMultiple, IpoptSolver());
  ASSERT_EQ(ref.result.status, SolverStatus::kConverged) << ref.result.brief_report();
  const Outcome o = run(p, form, solver);
  print_row(p, solver, form, o, ref.result.objective, "ipopt MS on the same mesh");
  ASSERT_TRUE(is_usable(o.result.status)) << p.name << " " << o.result.brief_report();
  const double err = std::abs(o.result.objective - ref.result.objective) /
                     std::max(1.0, std::abs(ref.result.objective));
  EXPECT_LE(err, tolerance) << p.name << " " << solver.name() << " J = " << o.result.objective
                            << " ipopt J = " << ref.result.objective;
}

NloptSolver nlopt(const std::string& algorithm, int max_evaluations = 20000, double ftol = 1e-12) {
  NloptOptions o;
  o.algorithm = algorithm;
  o.max_evaluations = max_evaluations;
  o.relative_tolerance = ftol;
  o.x_relative_tolerance = 1e-10;
  if (algorithm == "direct") {  // DIRECT's ftol test fires between sweeps: budget only
    o.relative_tolerance = 0.0;
    o.x_relative_tolerance = 0.0;
  }
  o.constraint_tolerance = 1e-8;
  return NloptSolver(o);
}

// --- Ipopt, multiple shooting, exact Hessian, at converged meshes ----------------------------

TEST(Conformance, IpoptBrysonDenham) {
  expect_reference(reference::bryson_denham(400), Form::kMultiple, IpoptSolver());
}

TEST(Conformance, IpoptBrachistochrone) {
  expect_reference(reference::brachistochrone(100), Form::kMultiple, IpoptSolver());
}

TEST(Conformance, IpoptGoddardCops400) {
  expect_reference(reference::goddard(400), Form::kMultiple, IpoptSolver());
}

TEST(Conformance, IpoptParticleSteeringCops200) {
  expect_reference(reference::particle_steering(200), Form::kMultiple, IpoptSolver());
}

TEST(Conformance, IpoptLinearQuadraticMatchesRiccati) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const auto p = reference::linear_quadratic(40, seed);
    expect_reference(p, Form::kMultiple, IpoptSolver());
    IpoptOptions lbfgs;
    lbfgs.hessian = IpoptHessian::kLimitedMemory;
    expect_reference(p, Form::kSingle, IpoptSolver(lbfgs));
  }
}

// --- The sparse-KKT SQP (updraft/sqp/sparse_sqp.hpp), multiple shooting, exact Hessian ---------

TEST(Conformance, SqpBrysonDenham) {
  expect_reference(reference::bryson_denham(400), Form::kMultiple, sqp::SparseSqpSolver());
}

TEST(Conformance, SqpBrachistochrone) {
  expect_reference(reference::brachistochrone(100), Form::kMultiple, sqp::SparseSqpSolver());
}

// Goddard's singular thrust arc. Without Ipopt's soft restoration phase and watchdog the SQP met
// COPS's value at nh = 50 only by itself, at nh = 100 and 200 through the restoration phase (its
// line search fails near -1.0078 with multipliers near 6e4), and ended STALLED near -1.0076 at
// nh = 400 (5e-3 relative). With both (the defaults) it meets the value at
// every mesh of this suite, nh = 400 (COPS's mesh) included: measured relative errors 6.3e-6,
// 6.4e-6, 6.6e-6 and 5.5e-6 (docs/sparse_sqp.md). The restoration-only path stays covered.
TEST(Conformance, SqpGoddardCops50To400) {
  for (int nh : {50, 100, 200, 400}) {
    expect_reference(reference::goddard(nh), Form::kMultiple, sqp::SparseSqpSolver());
  }
}

TEST(Conformance, SqpGoddardCops100And200ByRestorationAlone) {
  sqp::SparseSqpOptions o;
  o.soft_restoration_reduction = 0.0;
  o.watchdog_trigger = 0;
  for (int nh : {100, 200}) {
    expect_reference(reference::goddard(nh), Form::kMultiple, sqp::SparseSqpSolver(o));
  }
}

TEST(Conformance, SqpParticleSteeringCops200) {
  expect_reference(reference::particle_steering(200), Form::kMultiple, sqp::SparseSqpSolver());
}

TEST(Conformance, SqpLinearQuadraticMatchesRiccati) {
  for (unsigned seed : {1u, 2u, 3u}) {
    expect_reference(reference::linear_quadratic(40, seed), Form::kMultiple, sqp::SparseSqpSolver(),
                     1e-8);
  }
}

// --- NLopt SLSQP (dense): single and multiple shooting on meshes it can afford ----------------

TEST(Conformance, SlsqpSingleShooting) {
  expect_reference(reference::brachistochrone(100), Form::kSingle, nlopt("slsqp"));
  expect_reference(reference::particle_steering(200), Form::kSingle, nlopt("slsqp"));
  expect_reference(reference::linear_quadratic(40, 1), Form::kSingle, nlopt("slsqp"));
}

TEST(Conformance, SlsqpMultipleShootingCoarseMeshes) {
  expect_same_mesh(reference::bryson_denham(30), Form::kMultiple, nlopt("slsqp"));
  expect_same_mesh(reference::brachistochrone(30), Form::kMultiple, nlopt("slsqp"));
  expect_same_mesh(reference::particle_steering(30), Form::kMultiple, nlopt("slsqp"));
  expect_reference(reference::linear_quadratic(20, 2), Form::kMultiple, nlopt("slsqp"));
}

// --- The other NLopt algorithms on the problems they can take (LQ: bounds only) ---------------

TEST(Conformance, GradientBasedBoundOnlyAlgorithmsOnLq) {
  const auto p = reference::linear_quadratic(20, 3);
  expect_reference(p, Form::kSingle, nlopt("lbfgs"), 1e-8);
  expect_reference(p, Form::kSingle, nlopt("mma"), 1e-6);
  expect_reference(p, Form::kSingle, nlopt("ccsaq"), 1e-6);
}

TEST(Conformance, DerivativeFreeLocalAlgorithmsOnSmallLq) {
  const auto p = reference::linear_quadratic(5, 4);  // n = 10
  expect_reference(p, Form::kSingle, nlopt("bobyqa"), 1e-6);
  expect_reference(p, Form::kSingle, nlopt("cobyla", 20000), 1e-5);
}

TEST(Conformance, GlobalAlgorithmsOnTinyLq) {
  // n = 4 in [-5, 5]^4; global methods to 1e-3 relative within their evaluation budgets.
  const auto p = reference::linear_quadratic(2, 5, 5.0);
  expect_reference(p, Form::kSingle, nlopt("direct", 20000, 1e-10), 1e-3);
  expect_reference(p, Form::kSingle, nlopt("crs2", 20000, 1e-10), 1e-3);
  expect_reference(p, Form::kSingle, nlopt("isres", 40000, 1e-10), 1e-3);
  expect_reference(p, Form::kSingle, nlopt("mlsl", 5000, 1e-10), 1e-6);
}

TEST(Conformance, SingleShootingRefusesStatePathBounds) {
  const auto p = reference::bryson_denham(10);
  SingleShooting ss(p.ocp, p.controls, p.steps);
  EXPECT_THROW(SingleShootingNlp{ss}, std::invalid_argument);
}

// The S1 closed glider cycle (tests/problems/glider_fixtures.hpp, 200 steps, exact wind): Ipopt on
// multiple shooting from the fixture's 40-deg circle converges to a feasible cycle in 20 s. Which
// local optimum depends on Ipopt's path: 20.06 m while Ipopt saw the fixed initial states as
// relaxed variables (fixed_variable_treatment = relax_bounds), 18.38 m since NlpSolver eliminates
// them (Solve_Succeeded, violation 2e-8; measured). The bar is a converged feasible cycle, not
// one particular local optimum.
TEST(Conformance, IpoptReachesAFeasibleS1Cycle) {
  auto ocp = testing::make_cycle_ocp(false);
  const ControlParameterization controls = testing::cycle_controls(false);
  SingleShooting ss(ocp, controls, 200);
  MultipleShooting ms(ocp, controls, 200);
  MultipleShootingNlp nlp(ms);
  const SolverResult r =
      IpoptSolver().solve(nlp, ms.from_single_shooting(ss, testing::cycle_guess(ss, false)));
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.brief_report();
  EXPECT_LE(r.constraint_violation, 1e-6);
  // With every bound held at every instant (control rows between the nodes, V at the RK4 stage
  // states) Ipopt ends on a local optimum from this guess (measured 16.19 m, tf = 17.70 s); the
  // bar is a converged feasible cycle above the seed's HS figure (Table 2-9, 8.6 m).
  EXPECT_GT(-r.objective, 8.6) << r.brief_report();
  std::printf("[glider] S1 ipopt MS N=200 gain=%.6f m tf=%.4f s viol=%.1e t=%.1fs\n", -r.objective,
              r.solution(ms.tf_index()), r.constraint_violation, r.wall_time_s);
}

}  // namespace
}  // namespace updraft
