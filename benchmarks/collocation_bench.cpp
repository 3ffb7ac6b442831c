// Speed of direct collocation against RK4 multiple shooting on S1 (MODELS.md section 4, the exact
// model), both at N = 200 (200 Hermite-Simpson intervals with free controls; 200 RK4 steps with
// S1's 15-segment Hermite bank and constant CL), from the scenario's guess:
//  * BM_S1IpoptIterationDerivatives/<0 | 1>: what Ipopt evaluates per iteration through the
//    NlpProblem (objective, its gradient, the constraints, the constraint Jacobian and the
//    Hessian of the Lagrangian), 0 = Hermite-Simpson collocation (CollocationNlp), 1 = multiple
//    shooting (MultipleShootingNlp, one thread);
//  * BM_S1IpoptSolve/<0 | 1 | 2>: one whole Ipopt solve of the same NLP from the same guess (one
//    mesh, no refinement), wall time; counters: iterations, gain (m) at the solution; 2 = the
//    Hermite-Simpson NLP through its automatic scaling (solve_scaled, collocation_scaling.hpp),
//    0 unscaled; 3, 4, 5 = what the continuous control bounds cost (other problems, unscaled,
//    compare their time per iteration only): the Hermite-Simpson NLP without the lower rate rows
//    (the row count of one two-sided row per rate coefficient), without any rate row, without any
//    control row (no value or rate bounds).
// Run all in one process for ratios, e.g.
//   build/benchmarks/collocation_bench --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <limits>
#include <memory>

#include "updraft/core/collocation.hpp"
#include "updraft/core/multiple_shooting.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/glider.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/solvers/collocation_nlp.hpp"
#include "updraft/solvers/ipopt_solver.hpp"
#include "updraft/solvers/nlp_adapters.hpp"
#include "updraft/solvers/nlp_scaling.hpp"

namespace updraft {
namespace {

constexpr int kN = 200;

struct S1Problems {
  ScenarioProblem problem = build_problem(load_scenario("S1"));
  std::shared_ptr<const Ocp> ocp = problem.ocp;
  SingleShooting ss{ocp, problem.controls, kN};
  MultipleShooting ms{ocp, problem.controls, kN};
  Collocation hs{ocp, CollocationMethod::kHermiteSimpson,
                 CollocationMesh::uniform(kN, CollocationMethod::kHermiteSimpson),
                 CollocationOptions{true}};
  Collocation hs_auto{ocp, CollocationMethod::kHermiteSimpson,
                      CollocationMesh::uniform(kN, CollocationMethod::kHermiteSimpson),
                      CollocationOptions{true, ScalingOptions{ScalingMode::kAutomatic}}};
  Vector ms_guess = ms.from_single_shooting(ss, problem.guess);
  Vector hs_guess = hs.guess_from_trajectory(ss.simulate(problem.guess));
};

const S1Problems& s1() {
  static const S1Problems instance;
  return instance;
}

// S1's Hermite-Simpson NLP with fewer control bounds: 3 without the lower rate bounds, 4 without
// any rate bound, 5 without any control bound.
Collocation reduced_control_bounds(const S1Problems& p, int variant) {
  const auto src = std::dynamic_pointer_cast<const ClosedCycleOcp>(p.ocp);
  OcpInfo info = src->info();
  const double inf = std::numeric_limits<double>::infinity();
  for (int c = 0; c < static_cast<int>(info.control_names.size()); ++c) {
    info.control_rate_bounds.lower(c) = -inf;
    if (variant >= 4) info.control_rate_bounds.upper(c) = inf;
    if (variant >= 5) info.control_bounds = Bounds::unbounded(info.control_bounds.size());
  }
  return Collocation(std::make_shared<const ClosedCycleOcp>(src->model(), info),
                     CollocationMethod::kHermiteSimpson,
                     CollocationMesh::uniform(kN, CollocationMethod::kHermiteSimpson),
                     CollocationOptions{true});
}

void derivatives(benchmark::State& state, const NlpProblem& nlp, const Vector& x) {
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  Vector grad(n), g(m), jac(nlp.jacobian_rows().size()), hess(nlp.hessian_rows().size());
  const Vector lambda = Vector::Constant(m, 0.1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(nlp.objective(x));
    nlp.objective_gradient(x, grad);
    nlp.constraints(x, g);
    nlp.jacobian_values(x, jac);
    nlp.hessian_values(x, 1.0, lambda, hess);
    benchmark::DoNotOptimize(hess.data());
  }
  state.counters["variables"] = n;
  state.counters["constraints"] = m;
}

void BM_S1IpoptIterationDerivatives(benchmark::State& state) {
  const S1Problems& p = s1();
  if (state.range(0) == 0) {
    const CollocationNlp nlp(p.hs);
    derivatives(state, nlp, p.hs_guess);
  } else {
    const MultipleShootingNlp nlp(p.ms, 1);
    derivatives(state, nlp, p.ms_guess);
  }
}
BENCHMARK(BM_S1IpoptIterationDerivatives)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_S1IpoptSolve(benchmark::State& state) {
  const S1Problems& p = s1();
  IpoptSolver ipopt;
  SolverResult r;
  for (auto _ : state) {
    if (state.range(0) == 0) {
      const CollocationNlp nlp(p.hs);
      r = ipopt.solve(nlp, p.hs_guess);
    } else if (state.range(0) >= 3) {
      const Collocation hs = reduced_control_bounds(p, static_cast<int>(state.range(0)));
      const CollocationNlp nlp(hs);
      r = ipopt.solve(nlp, p.hs_guess);
      state.counters["constraints"] = hs.num_constraints();
    } else if (state.range(0) == 2) {
      const CollocationNlp nlp(p.hs_auto);
      r = solve_scaled(ipopt, nlp, p.hs_auto.scaling(), p.hs_guess);
    } else {
      const MultipleShootingNlp nlp(p.ms, 1);
      r = ipopt.solve(nlp, p.ms_guess);
    }
  }
  state.counters["iterations"] = r.iterations;
  state.counters["gain_m"] = -r.objective;
  state.counters["usable"] = is_usable(r.status) ? 1 : 0;
}
BENCHMARK(BM_S1IpoptSolve)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Arg(3)
    ->Arg(4)
    ->Arg(5)
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
}  // namespace updraft

BENCHMARK_MAIN();
