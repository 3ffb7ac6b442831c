// Speed of the foundation on S1 (Allen thermal, 200 RK4 steps, 36 unknowns): one dynamics
// evaluation, its Jacobian and Hessian, one RK4 step with Jacobians, a 200-step simulation, the
// objective with its adjoint gradient, the same gradient by central differences, and the
// multiple-shooting Jacobian and Lagrangian Hessian, apart and from one pass.

#include <benchmark/benchmark.h>

#include "problems/glider_fixtures.hpp"
#include "updraft/core/multiple_shooting.hpp"

namespace updraft::testing {
namespace {

struct S1 {
  std::shared_ptr<const ClosedCycleOcp> ocp = make_cycle_ocp(false);
  SingleShooting ss{ocp, cycle_controls(false), 200};
  Vector v = cycle_guess(ss, false);
};

const S1& s1() {
  static const S1 instance;
  return instance;
}

Vector sample_state() { return (Vector(6) << 5.0, 20.0, 50.0, 9.0, 0.05, 0.3).finished(); }

void BM_Dynamics(benchmark::State& state) {
  const auto& p = s1();
  const Vector x = sample_state(), u = Eigen::Vector2d(0.7, 1.0), none(0);
  Vector xd(6);
  for (auto _ : state) {
    p.ocp->dynamics(0.0, x, u, none, xd);
    benchmark::DoNotOptimize(xd.data());
  }
}
BENCHMARK(BM_Dynamics);

void BM_DynamicsJacobian(benchmark::State& state) {
  const auto& p = s1();
  const Vector x = sample_state(), u = Eigen::Vector2d(0.7, 1.0), none(0);
  Vector xd(6);
  Matrix j(6, 9);
  for (auto _ : state) {
    p.ocp->dynamics_jacobian(0.0, x, u, none, xd, j);
    benchmark::DoNotOptimize(j.data());
  }
}
BENCHMARK(BM_DynamicsJacobian);

void BM_DynamicsHessian(benchmark::State& state) {
  const auto& p = s1();
  const Vector x = sample_state(), u = Eigen::Vector2d(0.7, 1.0), none(0);
  const Vector mu = Vector::Constant(6, 0.5);
  Matrix h(9, 9);
  for (auto _ : state) {
    p.ocp->dynamics_hessian(0.0, x, u, none, mu, h);
    benchmark::DoNotOptimize(h.data());
  }
}
BENCHMARK(BM_DynamicsHessian);

// The two halves of BM_DynamicsHessian: the point (f, its Jacobian and what the Hessian needs),
// then the Hessian of mu' f for given weights.
void BM_GliderPointEvaluate(benchmark::State& state) {
  const auto& p = s1();
  const Eigen::Matrix<double, 6, 1> x = sample_state();
  const Eigen::Vector2d u(0.7, 1.0);
  GliderPointDerivatives d;
  for (auto _ : state) {
    d.evaluate(p.ocp->model().glider, p.ocp->model().wind, x, u);
    benchmark::DoNotOptimize(d.jacobian().data());
  }
}
BENCHMARK(BM_GliderPointEvaluate);

void BM_GliderPointHessian(benchmark::State& state) {
  const auto& p = s1();
  const Eigen::Matrix<double, 6, 1> x = sample_state(), mu = Eigen::Matrix<double, 6, 1>::Constant(0.5);
  GliderPointDerivatives d;
  d.evaluate(p.ocp->model().glider, p.ocp->model().wind, x, Eigen::Vector2d(0.7, 1.0));
  GliderPointDerivatives::Mat99 h;
  for (auto _ : state) {
    d.hessian(mu, h);
    benchmark::DoNotOptimize(h.data());
  }
}
BENCHMARK(BM_GliderPointHessian);

void BM_Rk4StepWithJacobians(benchmark::State& state) {
  const auto& p = s1();
  Rk4Integrator rk4(p.ocp.get(), 200);
  Rk4Scratch scratch;
  Rk4StepJacobian out;
  const Vector x = sample_state(), u = Eigen::Vector2d(0.7, 1.0), none(0);
  for (auto _ : state) {
    rk4.step_jacobian(10, 6.0, x, u, u, u, none, out, scratch);
    benchmark::DoNotOptimize(out.jacobian.data());
  }
}
BENCHMARK(BM_Rk4StepWithJacobians);

void BM_S1Simulation200Steps(benchmark::State& state) {
  const auto& p = s1();
  auto ws = p.ss.make_workspace();
  for (auto _ : state) benchmark::DoNotOptimize(p.ss.objective(p.v, ws));
}
BENCHMARK(BM_S1Simulation200Steps);

void BM_S1ObjectiveAndAdjointGradient(benchmark::State& state) {
  const auto& p = s1();
  auto ws = p.ss.make_workspace();
  Vector g(p.v.size());
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.ss.objective_gradient(p.v, g, ws));
    benchmark::DoNotOptimize(g.data());
  }
}
BENCHMARK(BM_S1ObjectiveAndAdjointGradient);

void BM_S1GradientByCentralDifferences(benchmark::State& state) {
  const auto& p = s1();
  auto ws = p.ss.make_workspace();
  Vector g(p.v.size()), v = p.v;
  for (auto _ : state) {
    for (int i = 0; i < v.size(); ++i) {
      const double h = 1e-5 * std::max(1.0, std::abs(v(i)));
      const double vi = v(i);
      v(i) = vi + h;
      const double jp = p.ss.objective(v, ws);
      v(i) = vi - h;
      const double jm = p.ss.objective(v, ws);
      v(i) = vi;
      g(i) = (jp - jm) / (2 * h);
    }
    benchmark::DoNotOptimize(g.data());
  }
}
BENCHMARK(BM_S1GradientByCentralDifferences);

// S1's multiple-shooting transcription at the guess, with multipliers 0.1.
struct S1MultipleShooting {
  MultipleShooting ms{s1().ocp, cycle_controls(false), 200};
  Vector z = ms.from_single_shooting(s1().ss, s1().v);
  Vector lambda = Vector::Constant(ms.num_constraints(), 0.1);
  MultipleShooting::Workspace ws = ms.make_workspace();
  Vector jacobian = Vector(ms.jacobian_rows().size());
  Vector hessian = Vector(ms.hessian_rows().size());
};

void BM_S1MultipleShootingJacobian(benchmark::State& state) {
  S1MultipleShooting p;
  for (auto _ : state) {
    p.ms.jacobian_values(p.z, p.jacobian, p.ws);
    benchmark::DoNotOptimize(p.jacobian.data());
  }
  state.counters["nnz"] = static_cast<double>(p.jacobian.size());
}
BENCHMARK(BM_S1MultipleShootingJacobian);

void BM_S1MultipleShootingLagrangianHessian(benchmark::State& state) {
  S1MultipleShooting p;
  for (auto _ : state) {
    p.ms.hessian_values(p.z, 1.0, p.lambda, p.hessian, p.ws);
    benchmark::DoNotOptimize(p.hessian.data());
  }
  state.counters["nnz"] = static_cast<double>(p.hessian.size());
}
BENCHMARK(BM_S1MultipleShootingLagrangianHessian);

// What the sparse SQP evaluates per accepted step: both from one pass over the steps (against the
// sum of the two benchmarks above).
void BM_S1MultipleShootingJacobianAndHessian(benchmark::State& state) {
  S1MultipleShooting p;
  for (auto _ : state) {
    p.ms.jacobian_and_hessian_values(p.z, 1.0, p.lambda, p.jacobian, p.hessian, p.ws);
    benchmark::DoNotOptimize(p.hessian.data());
  }
}
BENCHMARK(BM_S1MultipleShootingJacobianAndHessian);

}  // namespace
}  // namespace updraft::testing

BENCHMARK_MAIN();
