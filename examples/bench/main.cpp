// Benchmarks Ipopt against the sparse SQP on a problem of one's own: Zermelo's navigation
// problem, a boat of speed 1 crossing a river whose current grows linearly across it,
//   minimize   tf
//   subject to x' = cos(theta) + c y,  y' = sin(theta),  (x, y)(0) = (0, 0),  (x, y)(tf) = (xf, yf)
// with the heading theta a cubic Hermite control. Prints bench.md's text and writes
// bench.json / bench.csv into the current directory.

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/studies/bench.hpp"
#include "updraft/studies/ocp_bench.hpp"

namespace {

using namespace updraft;

struct Zermelo {
  static constexpr int kNx = 2, kNu = 1, kNp = 0, kNb = 2, kNc = 0;
  double current = 0.5;  // 1/s: the current at y is current * y
  double x_final = 1.0, y_final = 1.0;
  template <class T>
  void dynamics(const T&, const Vec<T, 2>& x, const Vec<T, 1>& u, const Vec<T, 0>&,
                Vec<T, 2>& xdot) const {
    using std::cos;
    using std::sin;
    xdot(0) = cos(u(0)) + current * x(1);
    xdot(1) = sin(u(0));
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, Zermelo>& z) const {
    return z.tf;
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, Zermelo>& z, Vec<T, 2>& b) const {
    b(0) = z.xf(0) - x_final;
    b(1) = z.xf(1) - y_final;
  }
  template <class T>
  void path_constraints(const T&, const Vec<T, 2>&, const Vec<T, 1>&, const Vec<T, 0>&,
                        Vec<T, 0>&) const {}
};

studies::OcpBenchSpec zermelo_spec() {
  OcpInfo info;
  info.name = "zermelo";
  info.state_names = {"x", "y"};
  info.control_names = {"theta"};
  info.state_bounds = Bounds::unbounded(2);
  info.initial_state_bounds = Bounds::fixed(Eigen::Vector2d::Zero());
  info.control_bounds = Bounds{Vector::Constant(1, -3.0), Vector::Constant(1, 3.0)};
  info.control_rate_bounds = Bounds{Vector::Constant(1, -5.0), Vector::Constant(1, 5.0)};
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = Bounds{Vector::Zero(2), Vector::Zero(2)};
  info.path_bounds = Bounds::unbounded(0);
  info.tf_lower = 0.1;
  info.tf_upper = 10.0;
  studies::OcpBenchSpec spec;
  spec.name = "zermelo";
  spec.ocp = std::make_shared<AutoDiffOcp<Zermelo>>(Zermelo{}, info);
  spec.controls = ControlParameterization({{ControlKind::kCubicHermite, 10, false}},
                                          info.control_bounds, info.control_rate_bounds);
  spec.steps = 100;
  const SingleShooting ss(spec.ocp, spec.controls, spec.steps);
  spec.single_shooting_guess =
      ss.layout().pack(Vector::Zero(2), spec.controls.constant(Vector::Constant(1, 0.8)),
                       Vector::Zero(0), 1.5);
  return spec;
}

}  // namespace

int main() {
  studies::Bench bench;
  bench.add_problem(std::make_shared<studies::OcpBenchProblem>(zermelo_spec()));
  studies::BenchOptions options;
  options.solvers = {"ipopt", "sqp"};
  options.seeds = {1, 2, 3};
  options.guesses = {"default", "random"};
  options.baseline_solver = "ipopt";
  const studies::BenchReport report = bench.run(options);
  std::ofstream("bench.json") << studies::bench_json(report).dump(2) << '\n';
  std::ofstream("bench.csv") << studies::bench_csv(report);
  std::cout << studies::bench_markdown(report);
  int feasible = 0;
  for (const auto& r : report.records) feasible += r.feasible ? 1 : 0;
  std::printf("\nfeasible runs %d of %zu\n", feasible, report.records.size());
  return feasible > 0 ? 0 : 1;
}
