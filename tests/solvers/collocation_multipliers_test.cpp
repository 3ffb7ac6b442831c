// The costates, path and boundary multipliers and the Hamiltonian recovered from collocation
// solves (updraft/core/collocation_multipliers.hpp) against the analytic ones of catalogue
// problems, through Ipopt and the sparse SQP (the real backends):
//   brachistochrone (free tf, minimum time): p_x, p_y constant, p_v(t) from the cycloid, H = -1;
//   smooth LQ (x' = u, J = int (x^2 + u^2) / 2, x(0) = x(2) = 1): p = -sinh(t - 1) / cosh(1);
//   path-constrained LQ (the same with x >= 0.7 active on an arc): p, mu = -0.7 on the arc.
// Each line "[costates] ..." is a row of the table in docs/collocation.md.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/problems/reference/catalogue.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/solvers/collocation_nlp.hpp"

namespace updraft {
namespace {

constexpr CollocationMethod kMethods[] = {
    CollocationMethod::kTrapezoidal, CollocationMethod::kHermiteSimpson, CollocationMethod::kRadau};
constexpr const char* kSolvers[] = {"ipopt", "sqp"};

// The analytic solution of a problem at time t.
struct Exact {
  std::function<Vector(double)> costate;
  std::function<Vector(double)> path;  // empty: no path constraint
  double hamiltonian = 0.0;
  Vector boundary;
};

struct Errors {
  double costate = 0.0, hamiltonian = 0.0, spread = 0.0, boundary = 0.0, path = 0.0;
  double transversality = 0.0;  // |H(tf) - hamiltonian_transversality| (free tf)
};

Errors measure(const CollocationMultipliers& m, const Exact& e) {
  Errors out;
  for (int j = 0; j < m.t.size(); ++j) {
    out.costate = std::max(
        out.costate, (m.costate.row(j).transpose() - e.costate(m.t(j))).lpNorm<Eigen::Infinity>());
    out.hamiltonian = std::max(out.hamiltonian, std::abs(m.hamiltonian(j) - e.hamiltonian));
    // Radau's t = 0 path multiplier is an impulse (not a density): not compared.
    if (e.path && m.point_weight(j) > 0.0)
      out.path = std::max(out.path,
                          (m.path.row(j).transpose() - e.path(m.t(j))).lpNorm<Eigen::Infinity>());
  }
  out.spread = m.hamiltonian_spread();
  if (e.boundary.size() > 0) out.boundary = (m.boundary - e.boundary).lpNorm<Eigen::Infinity>();
  out.transversality = std::abs(m.hamiltonian(m.t.size() - 1) - m.hamiltonian_transversality);
  return out;
}

// Solves `ocp` on a uniform mesh of `intervals` (no refinement) from `z0` built by `guess`.
MeshRefinementResult solve_uniform(const std::shared_ptr<const Ocp>& ocp, CollocationMethod method,
                                   int intervals, const char* solver,
                                   const std::function<Vector(const Collocation&)>& guess) {
  const Collocation c(ocp, method, CollocationMesh::uniform(intervals, method, 3));
  MeshRefinementOptions options;
  options.max_refinements = 0;
  return solve_with_mesh_refinement(c, guess(c), *backends::make_nlp_solver(solver), options);
}

Vector constant_guess(const Collocation& c, double x, double u, double tf) {
  const Vector t = Eigen::Vector2d(0.0, tf);
  const int nx = c.ocp().dimensions().nx, nu = c.ocp().dimensions().nu;
  return c.guess_from_samples(t, Matrix::Constant(2, nx, x), Matrix::Constant(2, nu, u),
                              Vector::Zero(0), tf);
}

// ---------------------------------------------------------------------------------------------
// Brachistochrone: theta = omega t / 2 on the cycloid of radius R, omega = sqrt(g / R); with
// H = -1 and p_v(tf) = 0, (p_x, p_y) = -(sin theta_f, cos theta_f) / v_f and
// p_v(t) = 2 sin(theta(t) - theta_f) / (omega v_f).

Exact brachistochrone_exact() {
  const double g = 9.8, R = 1.14583407506, phi = 2.41201114391;
  const double omega = std::sqrt(g / R), theta_f = phi / 2.0, v_f = std::sqrt(2.0 * g * 2.0);
  Exact e;
  const double px = -std::sin(theta_f) / v_f, py = -std::cos(theta_f) / v_f;
  e.costate = [=](double t) {
    return Vector(
        Eigen::Vector3d(px, py, 2.0 * std::sin(omega * t / 2.0 - theta_f) / (omega * v_f)));
  };
  e.hamiltonian = -1.0;
  e.boundary = Eigen::Vector2d(px, py);
  return e;
}

Vector brachistochrone_guess(const Collocation& c) {
  const reference::ReferenceProblem p = reference::brachistochrone(10);
  const Matrix& xs = p.node_state_guess;
  const int n = static_cast<int>(xs.rows());
  Vector t(n);
  for (int i = 0; i < n; ++i) t(i) = i / (n - 1.0);
  return c.guess_from_samples(t, xs, Matrix::Constant(n, 1, 0.8), Vector::Zero(0), 1.0);
}

// ---------------------------------------------------------------------------------------------
// The catalogue's path-constrained LQ (x' = u, J = int_0^2 (x^2 + u^2) / 2, x(0) = x(2) = 1):
// with the constraint x >= a inactive (a = -10) x = cosh(t - 1) / cosh(1), p = -u =
// -sinh(t - 1) / cosh(1), H = (x^2 - u^2) / 2 = 1 / (2 cosh^2 1), nu = p(2) = -tanh(1).
// With a = 0.7 active on [t1, 2 - t1], t1 = acosh(1 / a): off the arc x = a cosh(t - t_j),
// p = -a sinh(t - t_j) (t_j the nearer junction), on it p = 0 and mu = -a; H = a^2 / 2.

std::shared_ptr<const Ocp> lq_ocp(double a) {
  OcpInfo info = reference::path_constrained_lq(10).ocp->info();
  info.path_bounds.lower(0) = a;
  return std::make_shared<AutoDiffOcp<reference::PathConstrainedLqModel>>(
      reference::PathConstrainedLqModel{}, info);
}

Exact smooth_lq_exact() {
  Exact e;
  e.costate = [](double t) {
    return Vector(Vector::Constant(1, -std::sinh(t - 1.0) / std::cosh(1.0)));
  };
  e.path = [](double) { return Vector(Vector::Zero(1)); };
  e.hamiltonian = 0.5 / (std::cosh(1.0) * std::cosh(1.0));
  e.boundary = Vector::Constant(1, -std::tanh(1.0));
  return e;
}

Exact constrained_lq_exact() {
  const double a = 0.7, t1 = std::acosh(1.0 / a);
  Exact e;
  e.costate = [=](double t) {
    double p = 0.0;
    if (t < t1) p = -a * std::sinh(t - t1);
    if (t > 2.0 - t1) p = -a * std::sinh(t - (2.0 - t1));
    return Vector(Vector::Constant(1, p));
  };
  e.path = [=](double t) { return Vector(Vector::Constant(1, t > t1 && t < 2.0 - t1 ? -a : 0.0)); };
  e.hamiltonian = 0.5 * a * a;
  e.boundary = Vector::Constant(1, -a * std::sinh(t1));  // nu = p(2)
  return e;
}

void print_row(const char* problem, CollocationMethod method, const char* solver, int intervals,
               const Errors& e) {
  std::printf(
      "[costates] %-20s %-15s %-5s K = %3d  costate %.2e  H %.2e  spread %.2e  nu %.2e  "
      "mu %.2e\n",
      problem, to_string(method).c_str(), solver, intervals, e.costate, e.hamiltonian, e.spread,
      e.boundary, e.path);
}

TEST(CollocationMultipliers, BrachistochroneCostatesConvergeToTheCycloidsAndHIsMinusOne) {
  const reference::ReferenceProblem p = reference::brachistochrone(10);
  const Exact exact = brachistochrone_exact();
  for (CollocationMethod method : kMethods) {
    Matrix ipopt_costate;
    for (const char* solver : kSolvers) {
      Errors coarse, fine;
      for (int intervals : {10, 40}) {
        const MeshRefinementResult r =
            solve_uniform(p.ocp, method, intervals, solver, brachistochrone_guess);
        ASSERT_TRUE(is_usable(r.result.status)) << r.brief_report();
        const CollocationMultipliers& m = r.multipliers;
        ASSERT_TRUE(m.available);
        ASSERT_EQ(m.costate.rows(), r.collocation->num_points());
        EXPECT_TRUE(m.tf_free);
        EXPECT_FALSE(m.tf_at_bound);
        // The discrete transversality: -(dPhi/dtf + nu' db/dtf) = -1 for minimum time.
        EXPECT_DOUBLE_EQ(m.hamiltonian_transversality, -1.0);
        const Errors e = measure(m, exact);
        print_row("brachistochrone", method, solver, intervals, e);
        (intervals == 10 ? coarse : fine) = e;
        if (intervals == 40) {
          if (std::string(solver) == "ipopt") {
            ipopt_costate = m.costate;
          } else {
            // Both backends' multipliers at the same optimum.
            ASSERT_EQ(m.costate.rows(), ipopt_costate.rows());
            EXPECT_LE((m.costate - ipopt_costate).lpNorm<Eigen::Infinity>(), 1e-5);
          }
        }
      }
      // Second order at least: 16x on 4x the intervals for the O(h^2) schemes, leaving room.
      EXPECT_LT(fine.costate, coarse.costate / 8.0) << to_string(method) << " " << solver;
      EXPECT_LT(fine.hamiltonian, coarse.hamiltonian / 8.0) << to_string(method) << " " << solver;
      EXPECT_LE(fine.costate, 2e-3) << to_string(method) << " " << solver;
      EXPECT_LE(fine.hamiltonian, 2e-3) << to_string(method) << " " << solver;
      EXPECT_LE(fine.boundary, 2e-3) << to_string(method) << " " << solver;
      EXPECT_LE(fine.transversality, 2e-3) << to_string(method) << " " << solver;
    }
  }
}

TEST(CollocationMultipliers, TheHamiltonianIsConstantOnARefinedFreeTfMesh) {
  const reference::ReferenceProblem p = reference::brachistochrone(10);
  for (CollocationMethod method : kMethods)
    for (const char* solver : kSolvers) {
      const Collocation mesh0(p.ocp, method, CollocationMesh::uniform(8, method, 3));
      // Refined to the local error tolerance 1e-7 (trapezoidal: 192 intervals), 1e-11
      // (Hermite-Simpson, which meets 1e-7 on 16 intervals where H is still 5e-4 off) or 1e-10.
      MeshRefinementOptions options;
      options.tolerance = method == CollocationMethod::kTrapezoidal      ? 1e-7
                          : method == CollocationMethod::kHermiteSimpson ? 1e-11
                                                                         : 1e-10;
      const MeshRefinementResult r = solve_with_mesh_refinement(
          mesh0, brachistochrone_guess(mesh0), *backends::make_nlp_solver(solver), options);
      ASSERT_TRUE(is_usable(r.result.status)) << r.brief_report();
      ASSERT_TRUE(r.multipliers.available);
      const Errors e = measure(r.multipliers, brachistochrone_exact());
      print_row("brachistochrone-ref", method, solver, r.collocation->intervals(), e);
      EXPECT_LE(e.spread, 1e-4) << to_string(method) << " " << solver;
      EXPECT_LE(e.hamiltonian, 1e-4) << to_string(method) << " " << solver;
    }
}

TEST(CollocationMultipliers, SmoothLqCostatesConvergeToTheAnalyticOnes) {
  const auto ocp = lq_ocp(-10.0);
  const Exact exact = smooth_lq_exact();
  const auto guess = [](const Collocation& c) { return constant_guess(c, 1.0, 0.0, 2.0); };
  for (CollocationMethod method : kMethods)
    for (const char* solver : kSolvers) {
      Errors coarse, fine;
      for (int intervals : {10, 40}) {
        const MeshRefinementResult r = solve_uniform(ocp, method, intervals, solver, guess);
        ASSERT_TRUE(is_usable(r.result.status)) << r.brief_report();
        ASSERT_TRUE(r.multipliers.available);
        EXPECT_FALSE(r.multipliers.tf_free);
        const Errors e = measure(r.multipliers, exact);
        print_row("lq", method, solver, intervals, e);
        (intervals == 10 ? coarse : fine) = e;
      }
      EXPECT_LT(fine.costate, coarse.costate / 8.0) << to_string(method) << " " << solver;
      EXPECT_LE(fine.costate, 1e-3) << to_string(method) << " " << solver;
      EXPECT_LE(fine.hamiltonian, 1e-3) << to_string(method) << " " << solver;
      EXPECT_LE(fine.boundary, 1e-3) << to_string(method) << " " << solver;
      EXPECT_LE(fine.path, 1e-6) << to_string(method) << " " << solver;
    }
}

TEST(CollocationMultipliers, PathMultiplierOfAnActiveArcIsTheAnalyticDensity) {
  const auto ocp = lq_ocp(0.7);
  const Exact exact = constrained_lq_exact();
  const auto guess = [](const Collocation& c) { return constant_guess(c, 1.0, 0.0, 2.0); };
  for (CollocationMethod method : kMethods)
    for (const char* solver : kSolvers) {
      for (int intervals : {20, 80}) {
        const MeshRefinementResult r = solve_uniform(ocp, method, intervals, solver, guess);
        ASSERT_TRUE(is_usable(r.result.status)) << r.brief_report();
        ASSERT_TRUE(r.multipliers.available);
        const CollocationMultipliers& m = r.multipliers;
        const Errors e = measure(m, exact);
        print_row("path-constrained-lq", method, solver, intervals, e);
        // The junctions are corners of u: slower than the smooth case, still converging.
        if (intervals == 80) {
          EXPECT_LE(e.costate, 2e-2) << to_string(method) << " " << solver;
          EXPECT_LE(e.hamiltonian, 2e-2) << to_string(method) << " " << solver;
          EXPECT_LE(e.boundary, 2e-2) << to_string(method) << " " << solver;
        }
        // The densities oscillate from point to point along the arc (a state constraint at
        // every point: the NLP spreads its multiplier unevenly over neighbouring points, by
        // differences of O(h) costate errors divided by h), but their integral, the sum of the
        // NLP's path multipliers, converges to that of mu = -a on [t1, 2 - t1]: sign and scale.
        const double t1 = std::acosh(1.0 / 0.7);
        double integral = 0.0;
        for (int j = 0; j < m.t.size(); ++j)
          integral += m.path(j, 0) * (m.point_weight(j) > 0.0 ? m.point_weight(j) : 1.0);
        const double exact_integral = -0.7 * (2.0 - 2.0 * t1);
        std::printf("[costates]   integral of mu %.6f (exact %.6f)\n", integral, exact_integral);
        EXPECT_NEAR(integral, exact_integral, intervals == 80 ? 2e-3 : 1e-2)
            << to_string(method) << " " << solver;
        // Off the arc (0.1 s from the junctions) the constraint is inactive: mu = 0 but for the
        // interior-point solvers' complementarity residue (mu c = barrier, ~1e-9, over W_j).
        double off_arc = 0.0;
        for (int j = 0; j < m.t.size(); ++j)
          if (m.t(j) < t1 - 0.1 || m.t(j) > 2.0 - t1 + 0.1)
            off_arc = std::max(off_arc, std::abs(m.path(j, 0)));
        EXPECT_LE(off_arc, 1e-3) << to_string(method) << " " << solver;
      }
    }
}

TEST(CollocationMultipliers, NoMultipliersGiveNoneAndAWrongSizeThrows) {
  const auto ocp = lq_ocp(-10.0);
  const Collocation c(ocp, CollocationMethod::kTrapezoidal,
                      CollocationMesh::uniform(4, CollocationMethod::kTrapezoidal));
  const Vector z = constant_guess(c, 1.0, 0.0, 2.0);
  EXPECT_FALSE(recover_multipliers(c, z, Vector()).available);
  EXPECT_THROW(recover_multipliers(c, z, Vector::Zero(3)), std::invalid_argument);
}

}  // namespace
}  // namespace updraft
