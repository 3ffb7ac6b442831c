// The one feasibility verdict of NlpSolver (CommonOptions::feasibility_tolerance, scaled by the
// violated bound) and the elimination of fixed variables: every backend gives the same verdict on
// the same point, and a converged solve with a large fixed initial state stays converged.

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

// A problem whose variables are all fixed, with two constraint rows: g0 = x0 + x1 in
// [kBig, kBig] (a bound of magnitude 1000) and g1 = x0 - x1 in [0, +inf). Every backend sees
// the same point, so every backend must give the same verdict.
class FixedPoint : public NlpProblem {
 public:
  static constexpr double kBig = 1000.0;
  FixedPoint(double x0, double x1)
      : vb_(Bounds::fixed(Eigen::Vector2d(x0, x1))),
        cb_{Eigen::Vector2d(kBig, 0.0), Eigen::Vector2d(kBig, kInf)} {}
  int num_variables() const override { return 2; }
  int num_constraints() const override { return 2; }
  const Bounds& variable_bounds() const override { return vb_; }
  const Bounds& constraint_bounds() const override { return cb_; }
  double objective(const ConstVectorRef& x) const override { return x.squaredNorm(); }
  double objective_gradient(const ConstVectorRef& x, VectorRef g) const override {
    g = 2.0 * x;
    return objective(x);
  }
  void constraints(const ConstVectorRef& x, VectorRef g) const override {
    g << x(0) + x(1), x(0) - x(1);
  }
  const std::vector<int>& jacobian_rows() const override { return rows_; }
  const std::vector<int>& jacobian_cols() const override { return cols_; }
  void jacobian_values(const ConstVectorRef&, VectorRef v) const override { v << 1, 1, 1, -1; }
  bool has_hessian() const override { return true; }  // the SQP needs one: sigma 2 I (g linear)
  const std::vector<int>& hessian_rows() const override { return diagonal_; }
  const std::vector<int>& hessian_cols() const override { return diagonal_; }
  void hessian_values(const ConstVectorRef&, double sigma, const ConstVectorRef&,
                      VectorRef v) const override {
    v << 2 * sigma, 2 * sigma;
  }

 private:
  Bounds vb_, cb_;
  std::vector<int> rows_{0, 0, 1, 1}, cols_{0, 1, 0, 1}, diagonal_{0, 1};
};

// Ipopt, NLopt (SLSQP, COBYLA) and the sparse SQP agree on the verdict of the same point: a
// violation of 5e-7 of a bound 0 (NLopt's former absolute 1e-8 called it INFEASIBLE), or of 5e-4
// of a bound 1000 (5e-7 relative), is feasible; 2e-6 of 0 or 2e-3 of 1000 is not.
TEST(FeasibilityVerdict, NloptIpoptAndSqpAgreeOnTheFeasibilityOfTheSamePoint) {
  struct Case {
    double x0, x1;
    bool feasible;
  };
  const double b = FixedPoint::kBig;
  const std::vector<Case> cases = {
      {500.0, 500.0, true},                    // on both bounds
      {500.0 - 2.5e-7, 500.0 + 2.5e-7, true},  // g1 = -5e-7 below 0
      {500.0 - 1e-6, 500.0 + 1e-6, false},     // g1 = -2e-6 below 0
      {500.0 + 2.5e-4, 500.0 + 2.5e-4, true},  // g0 = b + 5e-4: 5e-7 of b
      {500.0 + 1e-3, 500.0 + 1e-3, false},     // g0 = b + 2e-3: 2e-6 of b
      {500.0 - 2.5e-4, 500.0 - 2.5e-4, true},  // g0 = b - 5e-4
  };
  for (const Case& c : cases) {
    const FixedPoint p(c.x0, c.x1);
    Vector g(2);
    p.constraints(Eigen::Vector2d(c.x0, c.x1), g);
    EXPECT_EQ(scaled_constraint_violation(p.constraint_bounds(), g) <= 1e-6, c.feasible)
        << "g = " << g.transpose() << " (b = " << b << ")";
    for (const std::string name : {"ipopt", "nlopt:slsqp", "nlopt:cobyla", "sqp"}) {
      const auto solver = backends::make_nlp_solver(name);
      const SolverResult r = solver->solve(p, Eigen::Vector2d(c.x0, c.x1));
      SCOPED_TRACE(name + " at g = (" + std::to_string(g(0)) + ", " + std::to_string(g(1)) +
                   "): " + r.brief_report());
      EXPECT_EQ(r.status, c.feasible ? SolverStatus::kConverged : SolverStatus::kInfeasible);
      EXPECT_EQ(r.solution, Eigen::Vector2d(c.x0, c.x1));
    }
  }
}

// The verdict follows CommonOptions::feasibility_tolerance, the same for every backend.
TEST(FeasibilityVerdict, ToleranceIsCommonOptionsFeasibilityTolerance) {
  const FixedPoint p(500.0 + 1e-3, 500.0 + 1e-3);  // 2e-6 of the bound 1000
  for (const std::string name : {"ipopt", "nlopt:slsqp", "sqp"}) {
    auto solver = backends::make_nlp_solver(name);
    EXPECT_EQ(solver->feasibility_tolerance(), 1e-6) << name;
    EXPECT_EQ(solver->solve(p, Eigen::Vector2d(0, 0)).status, SolverStatus::kInfeasible) << name;
    solver->mutable_common_options().feasibility_tolerance = 3e-6;
    const SolverResult r = solver->solve(p, Eigen::Vector2d(0, 0));
    EXPECT_EQ(r.status, SolverStatus::kConverged) << name << ": " << r.brief_report();
    EXPECT_NE(r.message.find("every variable is fixed"), std::string::npos) << r.message;
  }
  for (const double bad : {0.0, -1e-6, kInf, std::nan("")}) {
    IpoptSolver solver;
    solver.mutable_common_options().feasibility_tolerance = bad;
    const SolverResult r = solver.solve(p, Eigen::Vector2d(0, 0));
    EXPECT_EQ(r.status, SolverStatus::kInvalidOptions) << bad;
    EXPECT_NE(r.message.find("CommonOptions.feasibility_tolerance"), std::string::npos)
        << r.message;
  }
}

TEST(FeasibilityVerdict, ScaledViolationIsRelativeToTheViolatedBoundBeyondOne) {
  const Bounds cb{Eigen::Vector4d(-0.5, 1000.0, -kInf, -2000.0),
                  Eigen::Vector4d(0.5, kInf, 10.0, 2000.0)};
  EXPECT_EQ(scaled_constraint_violation(cb, Eigen::Vector4d(0.0, 1000.0, 10.0, 0.0)), 0.0);
  EXPECT_DOUBLE_EQ(scaled_constraint_violation(cb, Eigen::Vector4d(0.5 + 1e-3, 1e3, 0, 0)), 1e-3);
  EXPECT_DOUBLE_EQ(scaled_constraint_violation(cb, Eigen::Vector4d(0, 999.0, 0, 0)), 1e-3);
  EXPECT_DOUBLE_EQ(scaled_constraint_violation(cb, Eigen::Vector4d(0, 1e3, 10.5, 0)), 0.05);
  EXPECT_DOUBLE_EQ(scaled_constraint_violation(cb, Eigen::Vector4d(0, 1e3, 0, -2004.0)), 2e-3);
  EXPECT_DOUBLE_EQ(constraint_violation(cb, Eigen::Vector4d(0, 1e3, 0, -2004.0)), 4.0);
  EXPECT_EQ(scaled_constraint_violation(cb, Eigen::Vector4d(0, std::nan(""), 0, 0)), kInf);
}

}  // namespace
}  // namespace updraft
