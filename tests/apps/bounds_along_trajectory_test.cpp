// Every closed cycle that a backend writes is checked against MODELS.md section 4 as a user would
// check it: row by row of trajectory.csv (every RK4 step), the control values within their bounds
// and the secant rates between consecutive rows within the rate bounds, V within 3..30 m/s. A
// cycle that result.json calls feasible must pass; and result.json's bound_violations must say
// the same as the rows.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "apps/app_run.hpp"

namespace updraft {
namespace {


constexpr double kDeg = std::numbers::pi / 180.0;

struct RowCheck {
  double phi = 0.0, phi_rate = 0.0, cl_low = 0.0, cl_high = 0.0, cl_rate = 0.0, v_low = 0.0,
         v_high = 0.0;  // largest excess of each bound over the rows (0 = held)
};

RowCheck check_rows(const apptest::CsvTable& t) {
  RowCheck c;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const double phi = t.number(i, "phi"), cl = t.number(i, "CL"), v = t.number(i, "V");
    c.phi = std::max(c.phi, std::abs(phi) - 130 * kDeg);
    c.cl_low = std::max(c.cl_low, -0.2 - cl);
    c.cl_high = std::max(c.cl_high, cl - 1.2);
    c.v_low = std::max(c.v_low, 3.0 - v);
    c.v_high = std::max(c.v_high, v - 30.0);
    if (i == 0) continue;
    const double dt = t.number(i, "t") - t.number(i - 1, "t");
    c.phi_rate = std::max(c.phi_rate, std::abs(phi - t.number(i - 1, "phi")) / dt - 45 * kDeg);
    c.cl_rate = std::max(c.cl_rate, std::abs(cl - t.number(i - 1, "CL")) / dt - 0.5);
  }
  return c;
}

void check_solver(const std::string& scenario, const std::string& solver,
                  const std::vector<std::string>& extra, bool must_be_feasible) {
  ScratchDir dir("bounds");
  std::vector<std::string> args = {"solve", scenario, "--solver", solver, "--out", "res"};
  args.insert(args.end(), extra.begin(), extra.end());
  const auto r = run_updraft(args, dir.path());
  // A solve that ends unusable (a small budget) exits 1 and still writes its cycle.
  if (must_be_feasible || r.code != 1)
    ASSERT_EQ(r.code, 0) << scenario << " " << solver << ": " << r.err;
  const auto j = nlohmann::json::parse(read_text(dir.path() / "res" / "result.json"));
  const auto t = read_csv_table(dir.path() / "res" / "trajectory.csv");
  ASSERT_GT(t.rows.size(), 100u);
  const RowCheck c = check_rows(t);
  const auto& bv = j["bound_violations"];
  // The rows sample the continuous history: its exact extremes bound theirs.
  const double slack = 1e-9;
  EXPECT_LE(c.phi, bv["phi_rad"].get<double>() + slack) << solver;
  EXPECT_LE(c.phi_rate, bv["phi_rate_rad_s"].get<double>() + slack) << solver;
  EXPECT_LE(std::max(c.cl_low, c.cl_high), bv["CL"].get<double>() + slack) << solver;
  EXPECT_LE(c.cl_rate, bv["CL_rate_per_s"].get<double>() + slack) << solver;
  EXPECT_LE(std::max(c.v_low, c.v_high), bv["V_mps"].get<double>() + slack) << solver;
  if (must_be_feasible) {
    EXPECT_TRUE(j["feasible"].get<bool>()) << scenario << " " << solver << ": " << j["violation"];
  }
  if (j["feasible"].get<bool>()) {
    const double tol = 1e-6 * 30.0;  // CycleTolerances::bound_relative at the largest bound
    EXPECT_LE(c.phi, tol) << solver;
    EXPECT_LE(c.phi_rate, tol) << solver;
    EXPECT_LE(std::max(c.cl_low, c.cl_high), tol) << solver;
    EXPECT_LE(c.cl_rate, tol) << solver;
    EXPECT_LE(std::max(c.v_low, c.v_high), tol) << solver;
    EXPECT_TRUE(j["bounds_held"].get<bool>());
  } else {
    EXPECT_FALSE(j["violation"].get<std::string>().empty());
  }
}

TEST(BoundsAlongTrajectory, EveryBackendOnS1) {
  for (const char* solver : {"pso", "ds", "hybrid", "ipopt", "sqp", "nlopt:slsqp"})
    check_solver("S1", solver, {"--budget", "small"}, false);
  check_solver("S1", "hybrid+sqp", {"--budget", "fast"}, true);
}

TEST(BoundsAlongTrajectory, EveryBackendOnS2) {
  for (const char* solver : {"pso", "ds", "hybrid", "ipopt", "sqp", "nlopt:slsqp"})
    check_solver("S2", solver, {"--budget", "small"}, false);
  check_solver("S2", "hybrid+sqp", {"--budget", "fast"}, true);
}

}  // namespace
}  // namespace updraft
