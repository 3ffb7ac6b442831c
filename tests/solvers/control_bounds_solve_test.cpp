// Control bounds at every instant, end to end: a problem whose optimum, with the bounds applied
// at the nodes only, overshoots them between the nodes. Each backend must keep the continuous
// control history within its bounds: the constrained ones (the sparse SQP and Ipopt on multiple
// shooting, NLopt's SLSQP on single shooting) by the ControlBoundConstraints rows, the box solvers
// (DS, PSO) by the control-bound penalty of ShootingBoxProblem.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/core/control_bounds.hpp"
#include "updraft/core/multiple_shooting.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/solvers/direct_shooting.hpp"
#include "updraft/solvers/nlp_adapters.hpp"
#include "updraft/solvers/shooting_problem.hpp"

namespace updraft {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// xdot = u, maximize x(tf) (tf = 2 s fixed, x(0) = 0), |u| <= 1, |du/dt| <= rate_max; the
// boundary row u(0) is pinned to -1 for the ramp case, free otherwise.
struct RampModel {
  static constexpr int kNx = 1, kNu = 1, kNp = 0, kNb = 1, kNc = 0;
  template <class T>
  void dynamics(const T&, const Vec<T, 1>&, const Vec<T, 1>& u, const Vec<T, 0>&,
                Vec<T, 1>& xdot) const {
    xdot(0) = u(0);
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, RampModel>& z) const {
    return -z.xf(0);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, RampModel>& z, Vec<T, 1>& b) const {
    b(0) = z.u0(0);
  }
  template <class T>
  void path_constraints(const T&, const Vec<T, 1>&, const Vec<T, 1>&, const Vec<T, 0>&,
                        Vec<T, 0>&) const {}
};

std::shared_ptr<const Ocp> make_ramp(bool pin_start, double rate_max) {
  OcpInfo info;
  info.name = "ramp";
  info.state_names = {"x"};
  info.control_names = {"u"};
  info.state_bounds = Bounds::unbounded(1);
  info.initial_state_bounds = Bounds::fixed(Vector::Zero(1));
  info.control_bounds = Bounds{Vector::Constant(1, -1.0), Vector::Constant(1, 1.0)};
  info.control_rate_bounds = Bounds{Vector::Constant(1, -rate_max), Vector::Constant(1, rate_max)};
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = pin_start ? Bounds::fixed(Vector::Constant(1, -1.0))
                                   : Bounds{Vector::Constant(1, -kInf), Vector::Constant(1, kInf)};
  info.path_bounds = Bounds::unbounded(0);
  info.tf_lower = info.tf_upper = 2.0;
  return std::make_shared<AutoDiffOcp<RampModel>>(RampModel{}, info);
}

ControlParameterization controls_of(const Ocp& ocp, ControlKind kind, int segments) {
  return ControlParameterization({{kind, segments, false}}, ocp.info().control_bounds,
                                 ocp.info().control_rate_bounds);
}

// The largest excess of the control history over its bounds: exact segment extremes and a dense
// sample of values and rates (Hermite), or the jumps over one step (piecewise constant).
double largest_excess(const ControlParameterization& c, int steps, const Vector& theta, double tf) {
  const ControlBoundConstraints rows(c, steps, ControlBoundConstraints::Form::kExactExtremes);
  Vector v(rows.size());
  rows.values(theta, tf, v);
  double worst = 0.0;
  for (int r = 0; r < rows.size(); ++r)
    worst = std::max(worst, ControlBoundConstraints::excess(v(r), rows.bounds().lower(r),
                                                            rows.bounds().upper(r)));
  Vector u(1), ud(1);
  const Bounds& cb = c.control_bounds();
  const Bounds& rb = c.rate_bounds();
  for (int i = 0; i <= 4000; ++i) {
    const double tau = i / 4000.0;
    c.evaluate(theta, tf, tau, -1.0, u);
    c.evaluate_rate(theta, tf, tau, ud);
    worst = std::max(
        {worst, u(0) - cb.upper(0), cb.lower(0) - u(0), ud(0) - rb.upper(0), rb.lower(0) - ud(0)});
  }
  return worst;
}

struct Case {
  ControlKind kind;
  int segments;
  bool pin_start;
  double rate_max;
  double best_gain;  // the optimum x(tf) under bounds at every instant
};

// Hermite, 4 segments, u(0) free, a loose rate bound: u = 1 throughout, x(tf) = 2. With bounds at
// the nodes only, node values 1 and node rates +-4 bulge above 1 and x(tf) exceeds 2.
// Piecewise constant, 20 steps of 0.1 s, u(0) = -1, jumps of at most 2 x 0.1: u climbs by 0.2 a
// step to 1 in 10 steps: x(tf) = 0.1 (-1 - 0.8 - ... + 0.8) + 1.0 = 0.9.
const Case kHermite{ControlKind::kCubicHermite, 4, false, 4.0, 2.0};
const Case kPiecewise{ControlKind::kPiecewiseConstant, 20, true, 2.0, 0.9};
constexpr int kSteps = 20;

void expect_bounds_held(const Case& k, const Ocp& ocp, const ControlParameterization& c,
                        const Vector& theta, double gain, const std::string& who) {
  EXPECT_LE(largest_excess(c, kSteps, theta, 2.0), 1e-6) << who;
  // Within the bounds the gain cannot beat the true optimum; it should reach it.
  EXPECT_LE(gain, k.best_gain + 1e-6) << who;
  EXPECT_GE(gain, k.best_gain - 2e-2) << who;
}

TEST(ControlBoundsSolve, NodeOnlyBoundsWouldOvershoot) {
  // The point the rows exist for: node values and rates at their bounds, interior outside.
  auto ocp = make_ramp(false, 4.0);
  const ControlParameterization c = controls_of(*ocp, ControlKind::kCubicHermite, 4);
  Vector theta(10);
  theta << 1, 4, 1, -4, 1, 4, 1, -4, 1, 0;
  EXPECT_GT(largest_excess(c, kSteps, theta, 2.0), 0.1);
}

TEST(ControlBoundsSolve, ConstrainedBackendsKeepTheBoundsBetweenNodes) {
  for (const Case& k : {kHermite, kPiecewise}) {
    auto ocp = make_ramp(k.pin_start, k.rate_max);
    const ControlParameterization c = controls_of(*ocp, k.kind, k.segments);
    const MultipleShooting ms(ocp, c, kSteps);
    const SingleShooting ss(ocp, c, kSteps);
    Vector v0 =
        ss.layout().pack(Vector::Zero(1), c.constant(Vector::Constant(1, 0.0)), Vector(0), 2.0);
    // Start from a point that overshoots (Hermite) / jumps (piecewise) to tempt the solver.
    for (const char* name : {"sqp", "ipopt"}) {
      auto solver = backends::make_nlp_solver(name);
      MultipleShootingNlp nlp(ms);
      const SolverResult r = solver->solve(nlp, ms.from_single_shooting(ss, v0));
      ASSERT_TRUE(is_usable(r.status)) << name << ": " << r.message;
      const Vector theta = r.solution.segment(ms.theta_offset(), c.num_parameters());
      expect_bounds_held(k, *ocp, c, theta, -r.objective, name);
    }
    auto slsqp = backends::make_nlp_solver("nlopt:slsqp");
    SingleShootingNlp nlp(ss);
    const SolverResult r = slsqp->solve(nlp, v0);
    ASSERT_TRUE(is_usable(r.status)) << "nlopt:slsqp: " << r.message;
    expect_bounds_held(k, *ocp, c,
                       r.solution.segment(ss.layout().theta_offset(), c.num_parameters()),
                       -r.objective, "nlopt:slsqp");
  }
}

TEST(ControlBoundsSolve, BoxSolversKeepTheBoundsByPenalty) {
  // The penalty form: the boundary row u(0) = -1 becomes a quadratic penalty too.
  for (const Case& k : {kHermite, kPiecewise}) {
    auto ocp = make_ramp(k.pin_start, k.rate_max);
    const ControlParameterization c = controls_of(*ocp, k.kind, k.segments);
    PenaltyWeights w{Vector::Constant(1, 1e4), Vector::Zero(1), Vector::Zero(0)};
    const ShootingBoxProblem problem(ocp, w, c, kSteps, VariableScaling::kNone,
                                     ControlBoundPenalty{100.0, 0.01, 1e-3});
    DsOptions o;
    o.direction = DsDirection::kLbfgs;
    o.max_iterations = 2000;
    const DirectShootingSolver ds(o);
    const Vector v0 = problem.shooting().layout().pack(
        Vector::Zero(1), c.constant(Vector::Constant(1, 0.0)), Vector(0), 2.0);
    const SolverResult r = ds.solve(problem, v0);
    ASSERT_TRUE(is_usable(r.status)) << r.message;
    const Vector theta =
        r.solution.segment(problem.shooting().layout().theta_offset(), c.num_parameters());
    const Trajectory tr = problem.shooting().simulate(r.solution);
    expect_bounds_held(k, *ocp, c, theta, tr.x(kSteps, 0), "ds");
  }
}

}  // namespace
}  // namespace updraft
