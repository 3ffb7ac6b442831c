// Speed of the solver layer on the closed-cycle problems (MODELS.md section 4):
//  * BM_RawSimulation: one penalty-cost evaluation of S1 (200 RK4 steps) by SingleShooting with a
//    reused workspace, the floor for any evaluation through the solver stack;
//  * BM_PsoS1/threads: a 25-particle PSO search of 20 moves on the ShootingBoxProblem, 1 and 2
//    threads; items/s = cost evaluations per second (compare with BM_RawSimulation's items/s for
//    the overhead of the adapter, the counting wrapper and the swarm, and 1 vs 2 threads for the
//    parallel speed-up);
//  * BM_S1MultipleShootingDerivatives/threads: the constraint Jacobian and the Hessian of the
//    Lagrangian of S1's multiple shooting (200 steps) through MultipleShootingNlp, what one sparse
//    SQP iteration evaluates, on 1 and 2 threads (the values are the same bit for bit);
//  * BM_HybridSolveS1 / BM_HybridSolveS2: one full solve_closed_cycle (hybrid, seed 1, the
//    soaring_guess of glider_fixtures.hpp), wall time; counters report the gain (m) and feasibility.

#include <benchmark/benchmark.h>

#include "problems/glider_fixtures.hpp"
#include "updraft/cycles/closed_cycle_solve.hpp"
#include "updraft/solvers/nlp_adapters.hpp"
#include "updraft/solvers/pso.hpp"
#include "updraft/solvers/shooting_problem.hpp"

namespace updraft::testing {
namespace {

PenaltyWeights bench_weights() {
  PenaltyWeights w;
  w.boundary.resize(5);
  w.boundary << 4.0, 4.0, 100.0, 1e4, 1e4;
  w.state = Vector::Zero(6);
  w.state(kV) = 100.0;
  w.path = Vector::Zero(0);
  return w;
}

struct S1Penalty {
  std::shared_ptr<const ClosedCycleOcp> ocp = make_cycle_ocp(false, 0.1);
  ShootingBoxProblem problem{ocp, bench_weights(), cycle_controls(false), 200};
  Vector v = soaring_guess(problem.shooting(), false);
};

const S1Penalty& s1() {
  static const S1Penalty instance;
  return instance;
}

void BM_RawSimulation(benchmark::State& state) {
  const auto& p = s1();
  SingleShooting::Workspace ws = p.problem.shooting().make_workspace();
  for (auto _ : state) benchmark::DoNotOptimize(p.problem.shooting().objective(p.v, ws));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RawSimulation)->Unit(benchmark::kMicrosecond);

void BM_AdapterValue(benchmark::State& state) {
  const auto& p = s1();
  for (auto _ : state) benchmark::DoNotOptimize(p.problem.value(p.v));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AdapterValue)->Unit(benchmark::kMicrosecond);

void BM_AdapterGradient(benchmark::State& state) {
  const auto& p = s1();
  Vector g(p.problem.num_variables());
  for (auto _ : state) benchmark::DoNotOptimize(p.problem.value_and_gradient(p.v, g));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AdapterGradient)->Unit(benchmark::kMicrosecond);

void BM_S1MultipleShootingDerivatives(benchmark::State& state) {
  const auto ocp = make_cycle_ocp(false, 0.1);
  const MultipleShooting ms(ocp, cycle_controls(false), 200);
  const SingleShooting ss(ocp, cycle_controls(false), 200);
  const Vector z = ms.from_single_shooting(ss, soaring_guess(ss, false));
  const Vector lambda = Vector::Constant(ms.num_constraints(), 0.1);
  const MultipleShootingNlp nlp(ms, static_cast<int>(state.range(0)));
  Vector jac(ms.jacobian_rows().size()), hess(ms.hessian_rows().size());
  for (auto _ : state) {
    nlp.jacobian_values(z, jac);
    nlp.hessian_values(z, 1.0, lambda, hess);
    benchmark::DoNotOptimize(hess.data());
  }
}
BENCHMARK(BM_S1MultipleShootingDerivatives)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

void BM_PsoS1(benchmark::State& state) {
  const auto& p = s1();
  PsoOptions o;
  o.max_iterations = 20;
  o.num_threads = static_cast<int>(state.range(0));
  o.init_region_fraction = 0.05;
  o.collapse_tolerance = 0.0;
  const PsoSolver solver(o);
  long evals = 0;
  for (auto _ : state) {
    const SolverResult r = solver.solve(p.problem, p.v);
    evals += r.cost_evals;
    benchmark::DoNotOptimize(r.objective);
  }
  state.SetItemsProcessed(evals);
}
BENCHMARK(BM_PsoS1)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void solve_bench(benchmark::State& state, bool s2) {
  auto ocp = make_cycle_ocp(s2);
  const auto controls = cycle_controls(s2);
  const SingleShooting ss(ocp, controls, 200);
  const Vector guess = soaring_guess(ss, s2);
  ClosedCycleSolveOptions o("hybrid-lbfgs");  // the tuned HS these benchmarks have measured
  o.seed = 1;
  o.num_threads = static_cast<int>(state.range(0));
  ClosedCycleSolveResult r;
  for (auto _ : state) r = solve_closed_cycle(ocp, controls, 200, guess, o);
  state.counters["gain_m"] = r.cycle.altitude_gain_m;
  state.counters["feasible"] = r.cycle.feasible ? 1.0 : 0.0;
  state.counters["cost_evals"] = static_cast<double>(r.solve.cost_evals);
  state.counters["grad_evals"] = static_cast<double>(r.solve.grad_evals);
}
void BM_HybridSolveS1(benchmark::State& state) { solve_bench(state, false); }
void BM_HybridSolveS2(benchmark::State& state) { solve_bench(state, true); }
BENCHMARK(BM_HybridSolveS1)->Arg(2)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_HybridSolveS2)->Arg(2)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace
}  // namespace updraft::testing

BENCHMARK_MAIN();
