// NlpSolver's elimination of fixed variables: a converged solve with a large fixed initial state
// stays converged.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/core/multiple_shooting.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/solvers/ipopt_solver.hpp"
#include "updraft/solvers/nlp_adapters.hpp"

namespace updraft {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A vertical glide: altitude h (m) and climb rate w (m/s) under a lift-surplus control u (m/s^2)
// with linear damping, from h(0) = kH0, w(0) = -1 (both fixed), over tf = 10 s:
//   h' = w,  w' = u - 0.1 w,  minimize  integral u^2 / 2 dt - h(tf).
// The objective pulls h(0) up (dJ/dh(0) = -1), so a backend that relaxes the fixed bound of h(0)
// moves it to the relaxed side.
constexpr double kH0 = 1000.0;

struct GlideModel {
  static constexpr int kNx = 2, kNu = 1, kNp = 0, kNb = 0, kNc = 0;
  static constexpr bool kHasRunningCost = true;
  template <class T>
  void dynamics(const T&, const Vec<T, 2>& x, const Vec<T, 1>& u, const Vec<T, 0>&,
                Vec<T, 2>& xdot) const {
    xdot(0) = x(1);
    xdot(1) = u(0) - 0.1 * x(1);
  }
  template <class T>
  T running_cost(const T&, const Vec<T, 2>&, const Vec<T, 1>& u, const Vec<T, 0>&) const {
    return 0.5 * u(0) * u(0);
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, GlideModel>& z) const {
    return -z.xf(0);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, GlideModel>&, Vec<T, 0>&) const {}
  template <class T>
  void path_constraints(const T&, const Vec<T, 2>&, const Vec<T, 1>&, const Vec<T, 0>&,
                        Vec<T, 0>&) const {}
};

std::shared_ptr<const Ocp> make_glide() {
  OcpInfo info;
  info.name = "glide";
  info.state_names = {"h", "w"};
  info.control_names = {"u"};
  info.state_bounds = Bounds::unbounded(2);
  info.initial_state_bounds = Bounds::fixed(Eigen::Vector2d(kH0, -1.0));
  info.control_bounds = Bounds{Vector::Constant(1, -10.0), Vector::Constant(1, 10.0)};
  info.control_rate_bounds = Bounds::unbounded(1);
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = Bounds::unbounded(0);
  info.path_bounds = Bounds::unbounded(0);
  info.tf_lower = info.tf_upper = 10.0;
  return std::make_shared<AutoDiffOcp<GlideModel>>(GlideModel{}, info);
}

ControlParameterization glide_controls(const Ocp& ocp, int steps) {
  const OcpInfo& info = ocp.info();
  return ControlParameterization(
      std::vector<ControlChannelSpec>{{ControlKind::kPiecewiseConstant, steps, false}},
      info.control_bounds, info.control_rate_bounds);
}

// The glide by multiple shooting: Ipopt (exact Hessian and L-BFGS) and the sparse SQP converge,
// and the returned point keeps h(0) = 1000 exactly with every defect at rounding level. Before
// fixed variables were eliminated, Ipopt (fixed_variable_treatment = relax_bounds) converged with
// h(0) = 1000 + 1e-5 (its bound_relax_factor), the projection back onto the bounds put the 1e-5
// into the first defect, and the solve came back INFEASIBLE.
TEST(FeasibilityVerdict, FixedInitialAltitudeOf1000ConvergesWithEveryMultipleShootingBackend) {
  const auto ocp = make_glide();
  const int steps = 20;
  const MultipleShooting ms(ocp, glide_controls(*ocp, steps), steps);
  const MultipleShootingNlp nlp(ms);
  // Guess: the states at their fixed initial values on every node, u = 0.
  Vector z = Vector::Zero(nlp.num_variables());
  const Bounds& vb = nlp.variable_bounds();
  for (int i = 0; i < z.size(); ++i) {
    if (vb.lower(i) == vb.upper(i)) z(i) = vb.lower(i);
  }
  for (int k = 0; k <= steps; ++k) {
    z(ms.state_index(k)) = kH0;
    z(ms.state_index(k) + 1) = -1.0;
  }
  IpoptOptions limited;
  limited.hessian = IpoptHessian::kLimitedMemory;
  std::vector<std::unique_ptr<NlpSolver>> solvers;
  solvers.push_back(std::make_unique<IpoptSolver>());
  solvers.push_back(std::make_unique<IpoptSolver>(limited));
  solvers.push_back(backends::make_nlp_solver("sqp"));
  double reference = std::numeric_limits<double>::quiet_NaN();
  for (const auto& solver : solvers) {
    const SolverResult r = solver->solve(nlp, z);
    SCOPED_TRACE(r.brief_report());
    EXPECT_EQ(r.status, SolverStatus::kConverged);
    EXPECT_EQ(r.solution(ms.state_index(0)), kH0);
    EXPECT_EQ(r.solution(ms.state_index(0) + 1), -1.0);
    EXPECT_LE(r.constraint_violation, 1e-9);
    if (std::isnan(reference)) reference = r.objective;
    EXPECT_NEAR(r.objective, reference, 1e-6 * std::abs(reference));
  }
  // The same optimum as the free-h(0) problem shifted: h(tf) - h(0) does not depend on h(0).
  EXPECT_LT(reference, -kH0);
}

}  // namespace
}  // namespace updraft
