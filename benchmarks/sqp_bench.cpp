// Riccati SQP speed (paper 3: 12.5 ms per iteration at N = 200 on a 2006 laptop; target 0.5 ms).
// Run with --benchmark_repetitions=N --benchmark_report_aggregates_only=true for medians; the
// ratio of BM_SqpIteration to BM_StageJacobians200 is the cost of one iteration in units of the
// bare first-order linearization of the horizon. BM_HorizonSolveSqp / BM_HorizonSolveIpopt /
// BM_HorizonSolveSparseSqp solve the same horizon problem (the M1 plan after 8 s of closed loop) to
// convergence: the Riccati SQP on the controls, Ipopt (exact Hessian, MUMPS) and the sparse-KKT
// SQP on its multiple-shooting form (HorizonNlp); the counters report the final cost, iterations
// and (Riccati SQP) the projected gradient. BM_Riccati<Nx, Nu>/N times the Riccati recursion alone
// (backward and forward sweeps) on a random positive-definite LQ problem of 8 x 2 and 12 x 4 at
// N = 50, 200, 800; the floor for 12 x 4 over 8 x 2 is their flop ratio, about 3.7.
// BM_StepHessian (GliderStepModel: the step kernel on one step) and BM_StepKernelHessianLanes
// (eight steps in SIMD lanes) time a step's forward sweep and Hessian per item
// (items_per_second).

#include <benchmark/benchmark.h>

#include <random>

#include "glider_lanes.hpp"
#include "updraft/control/mpc.hpp"
#include "updraft/core/stagewise.hpp"
#include "updraft/problems/receding_horizon.hpp"
#include "updraft/solvers/ipopt_solver.hpp"
#include "updraft/sqp/horizon_nlp.hpp"
#include "updraft/sqp/riccati_sqp.hpp"
#include "updraft/sqp/sparse_sqp.hpp"

namespace {

using namespace updraft;

// A realistic plan: M1 after 8 s of closed loop (the controller's warm-started plan).
struct Fixture {
  std::unique_ptr<SoaringStageProblem> problem;
  std::vector<Eigen::Vector2d> plan;
  Fixture() {
    control::WarmHorizon warm = control::warm_horizon(load_scenario("M1"), 160);
    problem = std::move(warm.problem);
    plan.assign(warm.plan.begin(), warm.plan.end());
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_StepValue(benchmark::State& st) {
  auto& f = fixture();
  GliderState6 x = f.problem->initial_state().head<6>(), xn;
  for (auto _ : st) {
    f.problem->model().step(x, f.plan[0], xn);
    benchmark::DoNotOptimize(xn);
  }
}
BENCHMARK(BM_StepValue);

void BM_StepJacobian(benchmark::State& st) {
  auto& f = fixture();
  GliderState6 x = f.problem->initial_state().head<6>(), xn;
  Eigen::Matrix<double, 6, 6> a;
  Eigen::Matrix<double, 6, 2> b;
  for (auto _ : st) {
    f.problem->model().step_jacobian(x, f.plan[0], xn, a, b);
    benchmark::DoNotOptimize(a);
  }
}
BENCHMARK(BM_StepJacobian);

// One RK4 step Hessian: the analytic second-order adjoint, or the hyper-dual reference.
void step_hessian_loop(benchmark::State& st, bool hyper_dual) {
  auto& f = fixture();
  GliderState6 x = f.problem->initial_state().head<6>(), xn, lambda = GliderState6::Ones();
  Eigen::Matrix<double, 6, 6> a;
  Eigen::Matrix<double, 6, 2> b;
  Eigen::Matrix<double, 8, 8> h;
  const auto& model = f.problem->model();
  for (auto _ : st) {
    if (hyper_dual) {
      model.step_hessian_hyperdual(x, f.plan[0], lambda, xn, a, b, h);
    } else {
      model.step_hessian(x, f.plan[0], lambda, xn, a, b, h);
    }
    benchmark::DoNotOptimize(h);
  }
  st.SetItemsProcessed(st.iterations());
}

void BM_StepHessianHyperDual(benchmark::State& st) { step_hessian_loop(st, true); }
BENCHMARK(BM_StepHessianHyperDual);

void BM_StepHessian(benchmark::State& st) { step_hessian_loop(st, false); }
BENCHMARK(BM_StepHessian);

// The step kernel (glider_step_kernel.hpp) on the first eight steps of the plan at once in SIMD
// lanes (AVX-512 builds): forward sweep and Hessian, bit for bit BM_StepHessian's one-step result.
// Items are steps: compare items_per_second.
struct KernelSteps {
  double x[8][6], u[8][2], lambda[6];
  KernelSteps() {
    auto& f = fixture();
    GliderState6 xs = f.problem->initial_state().head<6>(), xn;
    for (int k = 0; k < 8; ++k) {
      for (int r = 0; r < 6; ++r) x[k][r] = xs(r);
      for (int r = 0; r < 2; ++r) u[k][r] = f.plan[k](r);
      f.problem->model().step(xs, f.plan[k], xn);
      xs = xn;
    }
    for (double& l : lambda) l = 1.0;
  }
};

#if defined(UPDRAFT_HAVE_GLIDER_LANES)
void BM_StepKernelHessianLanes(benchmark::State& st) {
  using lanes::D;
  const auto& model = fixture().problem->model();
  const KernelSteps k;
  D x[6], u[2], lambda[6], h[8][8];
  for (int s = 0; s < 8; ++s) {
    for (int r = 0; r < 6; ++r) x[r][s] = k.x[s][r], lambda[r][s] = k.lambda[r];
    for (int r = 0; r < 2; ++r) u[r][s] = k.u[s][r];
  }
  auto fw = std::make_unique<StepKernelForward<D>>();
  for (auto _ : st) {
    step_kernel_forward(model.glider(), model.wind(), model.dt(), model.substeps(), x, u, *fw);
    step_kernel_hessian(model.dt(), model.substeps(), *fw, lambda, h);
    benchmark::DoNotOptimize(h);
  }
  st.SetItemsProcessed(8 * st.iterations());
}
BENCHMARK(BM_StepKernelHessianLanes);
#endif

// The bare cost of the 200 stage Jacobians (A, B) along the plan.
void BM_StageJacobians200(benchmark::State& st) {
  auto& f = fixture();
  sqp::RiccatiSqp<8, 2> s(*f.problem, sqp::SqpOptions{});
  for (int i = 0; i < s.horizon(); ++i) s.controls()[i] = f.plan[i];
  s.rollout();
  StageProblem<8, 2>::VectorX zn;
  StageProblem<8, 2>::MatrixXX a;
  StageProblem<8, 2>::MatrixXU b;
  for (auto _ : st) {
    for (int i = 0; i < s.horizon(); ++i)
      f.problem->dynamics_jacobian(i, s.states()[i], s.controls()[i], zn, a, b);
    benchmark::DoNotOptimize(a);
  }
}
BENCHMARK(BM_StageJacobians200)->Unit(benchmark::kMicrosecond);

// The existing core path (StagewiseDynamics::linearize, analytic glider Jacobian + RK4 chain).
void BM_CoreStagewiseLinearize200(benchmark::State& st) {
  auto& f = fixture();
  const Scenario s = load_scenario("M1");
  ClosedCycleModel m;
  m.glider = s.glider;
  m.wind = s.wind;
  OcpInfo info;
  info.state_bounds = Bounds::unbounded(6);
  info.initial_state_bounds = Bounds::unbounded(6);
  info.control_bounds = Bounds::unbounded(2);
  info.control_rate_bounds = Bounds::unbounded(2);
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = Bounds{Vector::Zero(5), Vector::Zero(5)};
  info.path_bounds = Bounds::unbounded(0);
  info.tf_lower = info.tf_upper = 10.0;
  auto ocp = std::make_shared<ClosedCycleOcp>(m, info);
  StagewiseDynamics sd(ocp, 200, 10.0, Vector());
  auto ws = sd.make_workspace();
  StageDerivatives der;
  sqp::RiccatiSqp<8, 2> q(*f.problem, sqp::SqpOptions{});
  for (int i = 0; i < q.horizon(); ++i) q.controls()[i] = f.plan[i];
  q.rollout();
  std::vector<Vector> xs, us;
  for (int i = 0; i < 200; ++i) {
    xs.push_back(q.states()[i].head<6>());
    us.push_back(q.controls()[i]);
  }
  for (auto _ : st) {
    for (int i = 0; i < 200; ++i) sd.linearize(i, xs[i], us[i], der, ws);
    benchmark::DoNotOptimize(der.a);
  }
}
BENCHMARK(BM_CoreStagewiseLinearize200)->Unit(benchmark::kMicrosecond);

void BM_Rollout200(benchmark::State& st) {
  auto& f = fixture();
  sqp::RiccatiSqp<8, 2> s(*f.problem, sqp::SqpOptions{});
  for (int i = 0; i < s.horizon(); ++i) s.controls()[i] = f.plan[i];
  for (auto _ : st) benchmark::DoNotOptimize(s.rollout());
}
BENCHMARK(BM_Rollout200)->Unit(benchmark::kMicrosecond);

// Making the solver for M1's horizon (N = 200), destroying it untimed; Args = SqpOptions::threads
// and adaptive_threads. With two threads the worker thread is started; always on (adaptive 0)
// the constructor waits for it to make its workspaces, adaptive it does not.
void BM_RiccatiSqpConstruction(benchmark::State& st) {
  auto& f = fixture();
  sqp::SqpOptions o;
  o.threads = static_cast<int>(st.range(0));
  o.adaptive_threads = st.range(1) != 0;
  for (auto _ : st) {
    auto s = std::make_unique<sqp::RiccatiSqp<8, 2>>(*f.problem, o);
    benchmark::DoNotOptimize(s.get());
    st.PauseTiming();
    s.reset();
    st.ResumeTiming();
  }
}
BENCHMARK(BM_RiccatiSqpConstruction)
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({2, 0})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

// One SQP iteration at N = 200 (Newton step + line search), always from the same plan; Arg =
// SqpOptions::threads (2: the stage work of the Newton step shared with a worker thread).
void BM_SqpIteration(benchmark::State& st) {
  auto& f = fixture();
  sqp::SqpOptions o;
  o.threads = static_cast<int>(st.range(0));
  sqp::RiccatiSqp<8, 2> s(*f.problem, o);
  for (auto _ : st) {
    st.PauseTiming();
    for (int i = 0; i < s.horizon(); ++i) s.controls()[i] = f.plan[i];
    s.rollout();
    s.settle();  // the worker's forward stages are those done during the rollout, as in a solve
    st.ResumeTiming();
    sqp::SqpResult r;
    benchmark::DoNotOptimize(s.iterate(r));
    st.counters["sweeps"] = r.riccati_sweeps;
    st.counters["rollouts"] = r.cost_evaluations;
    st.counters["reused"] = r.reused_forward_stages;
  }
}
BENCHMARK(BM_SqpIteration)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();

// The Newton step alone (derivatives + Riccati), and the Riccati sweeps alone.
void BM_NewtonStep(benchmark::State& st) {
  auto& f = fixture();
  sqp::SqpOptions o;
  o.threads = static_cast<int>(st.range(0));
  sqp::RiccatiSqp<8, 2> s(*f.problem, o);
  for (int i = 0; i < s.horizon(); ++i) s.controls()[i] = f.plan[i];
  s.rollout();
  for (auto _ : st) benchmark::DoNotOptimize(s.compute_newton_step());
}
BENCHMARK(BM_NewtonStep)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_RiccatiOnly200(benchmark::State& st) {
  auto& f = fixture();
  sqp::RiccatiSqp<8, 2> s(*f.problem, sqp::SqpOptions{});
  for (int i = 0; i < s.horizon(); ++i) s.controls()[i] = f.plan[i];
  s.rollout();
  s.compute_newton_step();
  std::vector<sqp::LqStage<8, 2>> work = s.lq_stages();
  std::vector<sqp::LqStage<8, 2>::VectorU> du(200);
  std::vector<sqp::LqStage<8, 2>::VectorX> dx(201);
  sqp::RiccatiRecursion<8, 2> ric(1e-6);
  for (auto _ : st) {
    ric.regularized_backward(work, s.lq_terminal(), s.active_set(), s.reduced_gradient(), 0.0, 1e-4,
                             10.0, 1, nullptr);
    sqp::RiccatiRecursion<8, 2>::forward(work, du, dx);
    benchmark::DoNotOptimize(du[0]);
  }
}
BENCHMARK(BM_RiccatiOnly200)->Unit(benchmark::kMicrosecond);

// The Riccati recursion alone (backward sweep and forward step, as one SQP iteration runs them)
// on a random positive-definite LQ problem: Nx states x Nu controls, N = st.range(0) stages, no
// active bounds. A = I + 0.1 G, B = G (G standard normal, fixed seed), Q = I, R = I, M = 0. The
// ratio of 12 x 4 to 8 x 2 at the same N is compared with the ratio of their flops (about 3.7).
template <int Nx, int Nu>
struct RandomLqBench {
  std::vector<sqp::LqStage<Nx, Nu>> stages;
  sqp::LqTerminal<Nx, Nu> terminal;
  std::vector<Eigen::Matrix<bool, Nu, 1>> active;
  std::vector<Eigen::Matrix<double, Nu, 1>> gradient;
  explicit RandomLqBench(int n)
      : stages(n),
        active(n, Eigen::Matrix<bool, Nu, 1>::Constant(false)),
        gradient(n, Eigen::Matrix<double, Nu, 1>::Zero()) {
    std::mt19937 rng(7);
    std::normal_distribution<double> nd(0.0, 1.0);
    auto fill = [&](auto& m, double scale) {
      for (int i = 0; i < m.rows(); ++i)
        for (int j = 0; j < m.cols(); ++j) m(i, j) = scale * nd(rng);
    };
    for (auto& s : stages) {
      fill(s.a, 0.1);
      s.a += Eigen::Matrix<double, Nx, Nx>::Identity();
      fill(s.b, 1.0);
      s.q.setIdentity();
      s.r.setIdentity();
      fill(s.qx, 1.0);
      fill(s.qu, 1.0);
    }
    terminal.q.setIdentity();
    fill(terminal.qx, 1.0);
  }
};

template <int Nx, int Nu>
void BM_Riccati(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  RandomLqBench<Nx, Nu> p(n);
  std::vector<Eigen::Matrix<double, Nu, 1>> du(n);
  std::vector<Eigen::Matrix<double, Nx, 1>> dx(n + 1);
  sqp::RiccatiRecursion<Nx, Nu> ric(1e-6);
  for (auto _ : st) {
    const double mu = ric.regularized_backward(p.stages, p.terminal, p.active, p.gradient, 0.0,
                                               1e-4, 10.0, 1, nullptr);
    sqp::RiccatiRecursion<Nx, Nu>::forward(p.stages, du, dx);
    benchmark::DoNotOptimize(mu);
    benchmark::DoNotOptimize(du[0]);
  }
}
BENCHMARK(BM_Riccati<8, 2>)->Arg(50)->Arg(200)->Arg(800)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Riccati<12, 4>)->Arg(50)->Arg(200)->Arg(800)->Unit(benchmark::kMicrosecond);

// The starting plan of a horizon solve: Arg 0 = warm (the fixture plan: the controller's plan
// after 8 s), Arg 1 = cold (wings-level bank 0, CL = 0.8, reached from the previous control as
// fast as the rate bounds allow, from the same initial state;
// the closed loop's own first plan, CL = CL max, stalls below the airspeed barrier from there).
// Both converge to the same optimum.
std::vector<Eigen::Vector2d> start_plan(int which) {
  auto& f = fixture();
  if (which == 0) return f.plan;
  // Ramped from the previous control within the rate bounds (the rate boundary function is +inf
  // outside them).
  std::vector<Eigen::Vector2d> plan(f.plan.size());
  Eigen::Vector2d prev = f.problem->initial_state().tail<2>();
  for (auto& u : plan) {
    u = f.problem->rate_limited(Eigen::Vector2d(0.0, 0.8), prev);
    prev = u;
  }
  return plan;
}

// A converged horizon solve by the Riccati SQP (projected gradient <= 1e-6 or no further descent,
// at most 500 iterations).
void BM_HorizonSolveSqp(benchmark::State& st) {
  auto& f = fixture();
  const std::vector<Eigen::Vector2d> plan = start_plan(static_cast<int>(st.range(0)));
  sqp::SqpOptions o;
  o.max_iterations = 500;
  o.gradient_tolerance = 1e-6;
  sqp::RiccatiSqp<8, 2> s(*f.problem, o);
  sqp::SqpResult r;
  for (auto _ : st) {
    st.PauseTiming();
    for (int i = 0; i < s.horizon(); ++i) s.controls()[i] = plan[i];
    st.ResumeTiming();
    r = s.solve();
    benchmark::DoNotOptimize(r);
  }
  st.counters["cost"] = r.cost;
  st.counters["iterations"] = r.iterations;
  st.counters["grad"] = r.projected_gradient_norm;
  st.counters["converged"] = r.status == sqp::SqpStatus::kConverged;
}
BENCHMARK(BM_HorizonSolveSqp)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The same horizon problem on its multiple-shooting form (HorizonNlp), started at the same plan and
// its rollout, by a general NLP solver: Ipopt (exact Hessian of the Lagrangian from the same stage
// derivatives, MUMPS, tol 1e-6) or the sparse-KKT SQP (the same Newton steps as one CHOLMOD LDL'
// factorization each instead of the Riccati recursion). The airspeed and flight-path limits of the
// boundary function are simple bounds, not relaxed, so that neither solver evaluates outside the
// barrier's domain.
void horizon_solve_nlp(benchmark::State& st, const NlpSolver& solver) {
  auto& f = fixture();
  const std::vector<Eigen::Vector2d> plan = start_plan(static_cast<int>(st.range(0)));
  const control::StateBounds8 domain = control::barrier_domain_bounds(f.problem->cost_options());
  sqp::HorizonNlp<8, 2> nlp(*f.problem, domain.lower, domain.upper);
  sqp::RiccatiSqp<8, 2> s(*f.problem, sqp::SqpOptions{});
  for (int i = 0; i < s.horizon(); ++i) s.controls()[i] = plan[i];
  s.rollout();
  const Vector w0 = nlp.pack(s.controls(), s.states());
  SolverResult r;
  for (auto _ : st) {
    r = solver.solve(nlp, w0);
    benchmark::DoNotOptimize(r);
  }
  st.counters["cost"] = r.objective;
  st.counters["iterations"] = r.iterations;
  st.counters["usable"] = is_usable(r.status);
  st.counters["violation"] = r.constraint_violation;
}

void BM_HorizonSolveIpopt(benchmark::State& st) {
  IpoptOptions io;
  io.tolerance = 1e-6;
  io.hessian = IpoptHessian::kExact;
  io.numeric_options["bound_relax_factor"] = 0.0;
  io.string_options["honor_original_bounds"] = "yes";
  horizon_solve_nlp(st, IpoptSolver(io));
}
BENCHMARK(BM_HorizonSolveIpopt)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_HorizonSolveSparseSqp(benchmark::State& st) {
  sqp::SparseSqpOptions o;
  o.tolerance = 1e-6;
  o.bound_relax = 0.0;
  horizon_solve_nlp(st, sqp::SparseSqpSolver(o));
}
BENCHMARK(BM_HorizonSolveSparseSqp)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
