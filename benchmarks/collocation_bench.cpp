// Speed of direct collocation against RK4 multiple shooting on S1 (MODELS.md section 4, the exact
// model), both at N = 200, from the scenario's guess. Multiple shooting flies S1's own controls
// (200 RK4 steps, the 15-segment periodic Hermite bank and a constant CL); Hermite-Simpson
// collocation either the same controls (ParameterizedCollocation: the same problem) or free
// controls at its points (Collocation: a larger control space, a higher optimum):
//  * BM_S1IpoptIterationDerivatives/<0 ... 3>: what Ipopt evaluates per iteration through the
//    NlpProblem (objective, its gradient, the constraints, the constraint Jacobian and the
//    Hessian of the Lagrangian), 0 = Hermite-Simpson with free controls (CollocationNlp), 1 =
//    multiple shooting (MultipleShootingNlp, one thread), 2 = Hermite-Simpson with S1's controls
//    (ParameterizedCollocationNlp), 3 = the same in its compressed form (midpoint states
//    eliminated, compressed_hermite_simpson.hpp);
//  * BM_S1IpoptSolve/<0 ... 8>: one whole Ipopt solve of one NLP from the same guess (one mesh,
//    no refinement), wall time; counters: iterations, gain (m) at the solution. 1 = multiple
//    shooting, 6 = Hermite-Simpson with S1's controls (the same problem), 8 = the same in its
//    compressed form (the same NLP after eliminating the midpoint states), 0 = Hermite-Simpson
//    with free controls, 2 = the same through its automatic scaling (solve_scaled,
//    collocation_scaling.hpp); 3, 4, 5 = what free controls' continuous bounds cost (other
//    problems, unscaled, compare their time per iteration only): the free-control NLP without
//    the lower rate rows (the row count of one two-sided row per rate coefficient), without any
//    rate row, without any control row (no value or rate bounds); 7 = multiple shooting with
//    (nearly) free controls, periodic Hermite bank and CL with one segment per step
//    (examples/scenarios/S1_free_controls.toml): the control space to compare 0 with;
//  * BM_S1IpoptManoeuvreStarts/<0 | 1 | 2>/<seed>: the same problem (S1's own controls) from ten
//    random manoeuvres (draw_manoeuvre_guess, seeds 1-10), 0 = Hermite-Simpson collocation, 1 =
//    multiple shooting, 2 = compressed Hermite-Simpson, Ipopt limited to 400 iterations (some
//    starts stall); counters as above.
// Run all in one process for ratios, e.g.
//   build/benchmarks/collocation_bench --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <limits>
#include <memory>

#include "updraft/core/collocation.hpp"
#include "updraft/core/compressed_hermite_simpson.hpp"
#include "updraft/core/multiple_shooting.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/cycles/closed_cycle_solve.hpp"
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
  ParameterizedCollocation hs_controls{
      ocp, problem.controls, CollocationMethod::kHermiteSimpson,
      CollocationMesh::uniform(kN, CollocationMethod::kHermiteSimpson)};
  CompressedParameterizedCollocation hs_compressed{hs_controls};
  Vector ms_guess = ms.from_single_shooting(ss, problem.guess);
  Vector hs_guess = hs.guess_from_trajectory(ss.simulate(problem.guess));
  Vector hs_controls_guess =
      hs_controls.guess(ss.simulate(problem.guess),
                        problem.guess.segment(ss.layout().theta_offset(), ss.layout().num_theta()));
  Vector hs_compressed_guess = hs_compressed.compress(hs_controls_guess);
};

using CompressedNlp = BasicCollocationNlp<CompressedParameterizedCollocation>;

const S1Problems& s1() {
  static const S1Problems instance;
  return instance;
}

// Multiple shooting with (nearly) free controls: bank and CL both periodic cubic Hermite with one
// segment per RK4 step (examples/scenarios/S1_free_controls.toml), its guess S1's guess sampled
// at the nodes (values and rates).
struct S1FreeControlShooting {
  ControlParameterization controls;
  MultipleShooting ms;
  Vector guess;
};

const S1FreeControlShooting& s1_free_control_shooting() {
  static const S1FreeControlShooting instance = [] {
    const S1Problems& p = s1();
    const ControlChannelSpec free{ControlKind::kCubicHermite, kN, true};
    ControlParameterization controls({free, free}, p.problem.controls.control_bounds(),
                                     p.problem.controls.rate_bounds());
    const ShootingLayout& layout = p.ss.layout();
    const int nx = p.ocp->dimensions().nx, np = p.ocp->dimensions().np;
    Vector x0(nx), theta0(layout.num_theta()), par(np);
    double tf = 0.0;
    layout.unpack(p.problem.guess, x0, theta0, par, tf);
    Vector theta(controls.num_parameters()), u(2), udot(2);
    for (int j = 0; j < kN; ++j) {
      const double tau = static_cast<double>(j) / kN;
      p.problem.controls.evaluate(theta0, tf, tau, -1.0, u);
      p.problem.controls.evaluate_rate(theta0, tf, tau, udot);
      for (int c = 0; c < 2; ++c) {
        theta(controls.offset(c) + 2 * j) = u(c);
        theta(controls.offset(c) + 2 * j + 1) = udot(c);
      }
    }
    const SingleShooting ss(p.ocp, controls, kN);
    MultipleShooting ms(p.ocp, controls, kN);
    Vector guess = ms.from_single_shooting(ss, ss.layout().pack(x0, theta, par, tf));
    return S1FreeControlShooting{controls, std::move(ms), std::move(guess)};
  }();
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
  } else if (state.range(0) == 2) {
    const ParameterizedCollocationNlp nlp(p.hs_controls);
    derivatives(state, nlp, p.hs_controls_guess);
  } else if (state.range(0) == 3) {
    const CompressedNlp nlp(p.hs_compressed);
    derivatives(state, nlp, p.hs_compressed_guess);
  } else {
    const MultipleShootingNlp nlp(p.ms, 1);
    derivatives(state, nlp, p.ms_guess);
  }
}
BENCHMARK(BM_S1IpoptIterationDerivatives)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Arg(3)
    ->Unit(benchmark::kMicrosecond);

void BM_S1IpoptSolve(benchmark::State& state) {
  const S1Problems& p = s1();
  IpoptSolver ipopt;
  SolverResult r;
  for (auto _ : state) {
    if (state.range(0) == 0) {
      const CollocationNlp nlp(p.hs);
      r = ipopt.solve(nlp, p.hs_guess);
    } else if (state.range(0) == 7) {
      const S1FreeControlShooting& f = s1_free_control_shooting();
      const MultipleShootingNlp nlp(f.ms, 1);
      r = ipopt.solve(nlp, f.guess);
    } else if (state.range(0) == 6) {
      const ParameterizedCollocationNlp nlp(p.hs_controls);
      r = ipopt.solve(nlp, p.hs_controls_guess);
    } else if (state.range(0) == 8) {
      const CompressedNlp nlp(p.hs_compressed);
      r = ipopt.solve(nlp, p.hs_compressed_guess);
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
    ->Arg(6)
    ->Arg(7)
    ->Arg(8)
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

void BM_S1IpoptManoeuvreStarts(benchmark::State& state) {
  const S1Problems& p = s1();
  IpoptSolver ipopt;
  ipopt.mutable_options().max_iterations = 400;
  const auto cyc = std::dynamic_pointer_cast<const ClosedCycleOcp>(p.ocp);
  const Vector v = draw_manoeuvre_guess(*cyc, p.problem.controls, kN, state.range(1));
  SolverResult r;
  for (auto _ : state) {
    if (state.range(0) == 0) {
      const Vector z0 = p.hs_controls.guess(
          p.ss.simulate(v), v.segment(p.ss.layout().theta_offset(), p.ss.layout().num_theta()));
      const ParameterizedCollocationNlp nlp(p.hs_controls);
      r = ipopt.solve(nlp, z0);
    } else if (state.range(0) == 2) {
      const Vector z0 = p.hs_compressed.compress(p.hs_controls.guess(
          p.ss.simulate(v), v.segment(p.ss.layout().theta_offset(), p.ss.layout().num_theta())));
      const CompressedNlp nlp(p.hs_compressed);
      r = ipopt.solve(nlp, z0);
    } else {
      const MultipleShootingNlp nlp(p.ms, 1);
      r = ipopt.solve(nlp, p.ms.from_single_shooting(p.ss, v));
    }
  }
  state.counters["iterations"] = r.iterations;
  state.counters["gain_m"] = -r.objective;
  state.counters["usable"] = is_usable(r.status) ? 1 : 0;
}
BENCHMARK(BM_S1IpoptManoeuvreStarts)
    ->ArgsProduct({{0, 1, 2}, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10}})
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
}  // namespace updraft

BENCHMARK_MAIN();
