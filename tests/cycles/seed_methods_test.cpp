// The closed-cycle methods by name (closed_cycle_solve.hpp): pso, ds and hybrid are the seed's
// methods as paper 2 describes them (Tables 2-4, 2-5, 2-6 with the parameters of Tables 2-10 and
// 2-13), ds-lbfgs and hybrid-lbfgs the project's L-BFGS variants, and a composition's global phase
// keeps the tuned HS.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "problems/glider_fixtures.hpp"
#include "updraft/problems/closed_cycle.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/cycles/closed_cycle_solve.hpp"
#include "updraft/solvers/shooting_problem.hpp"

namespace updraft {
namespace {

std::string validation_message(const ClosedCycleSolveOptions& o) {
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(ClosedCycleMethods, NamesAndSettingsAreTheSeedsOrTheProjectsVariants) {
  EXPECT_EQ(closed_cycle_method_names(),
            (std::vector<std::string>{"pso", "ds", "ds-lbfgs", "hybrid", "hybrid-lbfgs"}));
  for (const std::string& name : closed_cycle_method_names()) {
    SCOPED_TRACE(name);
    const ClosedCycleSolveOptions o(name);
    EXPECT_EQ(o.solver, name);
    EXPECT_NO_THROW(o.validate());
  }
  EXPECT_EQ(ClosedCycleSolveOptions().solver, "hybrid");
  EXPECT_THROW(ClosedCycleSolveOptions("hybrid+sqp"), std::invalid_argument);
  EXPECT_FALSE(is_closed_cycle_method("ipopt"));

  // ds: Table 2-5's conjugate gradient in every stage (ds also drives the later stages).
  EXPECT_EQ(ClosedCycleSolveOptions("ds").ds.direction, DsDirection::kConjugateGradient);
  EXPECT_EQ(ClosedCycleSolveOptions("ds-lbfgs").ds.direction, DsDirection::kLbfgs);

  // hybrid: Table 2-6 with Tables 2-10 and 2-13 (MODELS.md section 4), CG in its DS blocks.
  const ClosedCycleSolveOptions hs("hybrid");
  EXPECT_EQ(hs.hybrid.pso.num_particles, 25);
  EXPECT_EQ(hs.hybrid.pso.neighbours, 8);
  EXPECT_EQ(hs.hybrid.pso.inertia_start, 0.9);
  EXPECT_EQ(hs.hybrid.pso.inertia_end, 0.4);
  EXPECT_EQ(hs.hybrid.pso.c1, 2.0);
  EXPECT_EQ(hs.hybrid.pso.c2, 2.0);
  EXPECT_EQ(hs.hybrid.init_region_fraction, 0.05);
  EXPECT_EQ(hs.hybrid.initial_pso_iterations, 40);
  EXPECT_EQ(hs.hybrid.ds_steps, 20);
  EXPECT_EQ(hs.hybrid.subsequent_pso_iterations, 30);
  EXPECT_EQ(hs.hybrid.ds.direction, DsDirection::kConjugateGradient);
  EXPECT_EQ(hs.ds.direction, DsDirection::kConjugateGradient);

  // hybrid-lbfgs: the project's tuned HS as it was the pipeline's default (and stays the global
  // phase of hybrid+sqp): L-BFGS memory 20, no first swarm, DS blocks of 60, polish 100.
  const ClosedCycleSolveOptions tuned("hybrid-lbfgs");
  EXPECT_EQ(tuned.hybrid.ds.direction, DsDirection::kLbfgs);
  EXPECT_EQ(tuned.hybrid.ds.lbfgs_memory, 20);
  EXPECT_EQ(tuned.ds.direction, DsDirection::kLbfgs);
  EXPECT_EQ(tuned.ds.lbfgs_memory, 20);
  EXPECT_EQ(tuned.ds.max_iterations, 400);
  EXPECT_EQ(tuned.hybrid.initial_pso_iterations, 0);
  EXPECT_EQ(tuned.hybrid.ds_steps, 60);
  EXPECT_EQ(tuned.hybrid.polish_max_iterations, 100);
  EXPECT_EQ(composition_global_method("hybrid"), "hybrid-lbfgs");
  EXPECT_EQ(composition_global_method("ds"), "ds-lbfgs");
  EXPECT_EQ(composition_global_method("pso"), "pso");
  EXPECT_EQ(composition_global_method("hybrid-lbfgs"), "hybrid-lbfgs");
  EXPECT_THROW(composition_global_method("sqp"), std::invalid_argument);
}

TEST(ClosedCycleMethods, TheDirectionMustMatchTheName) {
  ClosedCycleSolveOptions ds("ds");
  ds.ds.direction = DsDirection::kLbfgs;
  EXPECT_EQ(validation_message(ds),
            "ClosedCycleSolveOptions.ds.direction must be kConjugateGradient for solver ds, got "
            "kLbfgs");
  ClosedCycleSolveOptions lbfgs;  // hybrid's settings (CG)
  lbfgs.solver = "ds-lbfgs";
  EXPECT_EQ(validation_message(lbfgs),
            "ClosedCycleSolveOptions.ds.direction must be kLbfgs for solver ds-lbfgs, got "
            "kConjugateGradient");
  ClosedCycleSolveOptions hs("hybrid");
  hs.hybrid.ds.direction = DsDirection::kLbfgs;
  EXPECT_EQ(validation_message(hs),
            "ClosedCycleSolveOptions.hybrid.ds.direction must be kConjugateGradient for solver "
            "hybrid, got kLbfgs");
  ClosedCycleSolveOptions pso("pso");
  pso.ds.direction = DsDirection::kLbfgs;  // pso runs no DS
  EXPECT_NO_THROW(pso.validate());
}

// "ds" end to end: with one penalty stage on the exact model (no exact stage, restoration or
// rescue, no airspeed margin) the pipeline's result is the DirectShootingSolver with the
// conjugate-gradient direction on the same penalty problem, bit for bit; "ds-lbfgs" is another
// method (a different point).
TEST(ClosedCycleMethods, DsIsTheSeedsConjugateGradientMethodEndToEnd) {
  auto ocp = testing::make_cycle_ocp(false, /*smoothing_m=*/0.0);
  const auto controls = testing::cycle_controls(false);
  constexpr int kSteps = 200;
  const Vector guess = testing::soaring_guess(SingleShooting(ocp, controls, kSteps), false);
  auto configure = [](ClosedCycleSolveOptions o) {
    o.penalty_scales = {1.0};
    o.smoothing_m = 0.0;
    o.airspeed_margin_mps = 0.0;
    o.restore_feasibility = false;
    o.rescue_attempts = 0;
    o.ds.max_iterations = 60;
    return o;
  };
  const ClosedCycleSolveOptions o = configure(ClosedCycleSolveOptions("ds"));
  const ClosedCycleSolveResult r = solve_closed_cycle(ocp, controls, kSteps, guess, o);
  ASSERT_TRUE(is_usable(r.solve.status)) << r.solve.message;
  ASSERT_EQ(r.stages.size(), 1u);

  PenaltyWeights w;
  w.boundary.resize(5);
  for (int i = 0; i < 5; ++i) w.boundary[i] = 1.0 / (o.tolerances.of(i) * o.tolerances.of(i));
  w.state = Vector::Zero(6);
  w.state[kV] = o.airspeed_weight;
  w.path = Vector::Zero(0);
  const ShootingBoxProblem problem(ocp, w, controls, kSteps);
  DsOptions cg = o.ds;
  ASSERT_EQ(cg.direction, DsDirection::kConjugateGradient);
  const SolverResult direct = DirectShootingSolver(cg).solve(problem, problem.from_shooting(guess));
  EXPECT_EQ(r.solve.solution, problem.to_shooting(direct.solution));
  EXPECT_EQ(r.solve.objective, direct.objective);

  const ClosedCycleSolveResult l = solve_closed_cycle(
      ocp, controls, kSteps, guess, configure(ClosedCycleSolveOptions("ds-lbfgs")));
  ASSERT_TRUE(is_usable(l.solve.status)) << l.solve.message;
  EXPECT_NE(l.solve.solution, r.solve.solution);
}

// The first PSO phase of hybrid (Table 2-6, step 1) from the scenarios' default guesses, stopped by
// the callback when the first DS block starts: the swarm makes its 40 moves (41 records with the
// initial swarm's) and improves on the guess. The first record is the best of the initial swarm,
// which holds the guess, so it is never worse than the guess.
// Measured (docs/closed_cycle_solvers.md "The methods by name"): S2's poor guess
// (penalized cost about 7e4) falls 6x..700x in each of seeds 1-10; S1's guess is a nearly closed
// circle (cost -0.059 m): no point of the 5 % box beats it (0 of 400 draws: 39.5 m at best, 762 m
// median, the closure penalties dominate), and the swarm's best improves on it, by 2.5..2.7 m, in
// 3 of seeds 1-20 (seeds 5, 10, 14): asserted, at least one of seeds 1-10.
struct FirstSwarm {
  int records = 0;
  double first = NAN;
  double last = NAN;
};

FirstSwarm first_swarm(const std::string& scenario, std::uint64_t seed) {
  const ScenarioProblem p = build_problem(load_scenario(scenario));
  auto ocp = std::dynamic_pointer_cast<const ClosedCycleOcp>(p.ocp);
  ClosedCycleSolveOptions o("hybrid");
  o.seed = seed;
  FirstSwarm out;
  o.callback = [&out](const IterationRecord& r) {
    if (r.phase != "s1:hybrid/pso") return false;  // the first DS block: stop
    if (out.records++ == 0) out.first = r.objective;
    out.last = r.objective;
    return true;
  };
  const ClosedCycleSolveResult r = solve_closed_cycle(ocp, p.controls, p.steps, p.guess, o);
  EXPECT_EQ(r.solve.status, SolverStatus::kUserStopped) << r.solve.message;
  return out;
}

TEST(ClosedCycleMethods, HybridStartsWithTheSwarmWhichImprovesOnTheDefaultGuess) {
  int s1_improved = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    SCOPED_TRACE(seed);
    const FirstSwarm s1 = first_swarm("S1", seed);
    EXPECT_EQ(s1.records, 41);
    EXPECT_LE(s1.last, s1.first);
    s1_improved += s1.last < s1.first - 0.1 ? 1 : 0;
    if (seed <= 3) {
      const FirstSwarm s2 = first_swarm("S2", seed);
      EXPECT_EQ(s2.records, 41);
      EXPECT_LT(s2.last, 0.5 * s2.first);
    }
  }
  EXPECT_GE(s1_improved, 1);
}

}  // namespace
}  // namespace updraft
