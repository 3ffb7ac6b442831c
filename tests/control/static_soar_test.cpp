// The two-thermal static-soaring mission of the 6DOF glider (control/static_soar.hpp): its circle
// guidance, scenario file and aerodynamics table, and its command line (issue 6).

#include "updraft/control/static_soar.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "apps/app_run.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft {
namespace {

using namespace updraft::control;
namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;

// ------------------------------------------------------------------------------------------------
// Guidance and mission

TEST(StaticSoar, CircleGuidanceOnTheCircleGivesEq66) {
  GuidanceOptions g;
  g.circle_radius_m = 30.0;
  SixDofState x = SixDofState::Zero();
  // On the circle around the origin at (0, -30), flying +x: psi increasing turns toward +y, the
  // centre is to the right (bearing +90 deg).
  x(sixdof::kY) = -30.0;
  x(sixdof::kPsi) = 0.0;
  const Eigen::Vector3d vel(12.0, 0.0, 0.0);
  const GuidanceOutput out = circle_guidance(g, 9.81, Eigen::Vector2d(0, 0), x, vel);
  EXPECT_NEAR(out.distance_m, 30.0, 1e-12);
  EXPECT_NEAR(out.reference.angle(0), 0.0, 1e-12);         // tangent heading
  EXPECT_NEAR(out.reference.rate(0), 12.0 / 30.0, 1e-12);  // eq 66
  EXPECT_NEAR(out.reference.angle(2), std::min(std::atan(12.0 * 0.4 / 9.81), g.bank_max_rad),
              1e-12);
  EXPECT_NEAR(out.reference.angle(1), g.pitch_rad, 1e-15);
  // Far away the heading points (nearly) at the centre.
  x(sixdof::kY) = -3000.0;
  const GuidanceOutput far = circle_guidance(g, 9.81, Eigen::Vector2d(0, 0), x, vel);
  EXPECT_NEAR(far.heading_desired_rad, std::numbers::pi / 2, 0.02);
  // ... and the reference handed to the attitude law is shaped to within 30 deg of psi = 0.
  EXPECT_NEAR(far.reference.angle(0), g.heading_error_max_rad, 1e-12);
}

TEST(StaticSoar, BuiltinScenarioMatchesTheFileAndTable11) {
  std::ifstream in(fs::path(UPDRAFT_SOURCE_DIR) / "problems/scenarios/static_soar.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), builtin_static_soar_text());
  const StaticSoarScenario s = load_static_soar_scenario("");
  EXPECT_EQ(s.source, "builtin:static_soar");
  EXPECT_DOUBLE_EQ(s.thermals[0].x_center_m, 340.0);
  EXPECT_DOUBLE_EQ(s.thermals[0].y_center_m, 250.0);
  EXPECT_DOUBLE_EQ(s.thermals[0].strength_mps, 2.5);
  EXPECT_DOUBLE_EQ(s.thermals[0].radius_m, 180.0);
  EXPECT_DOUBLE_EQ(s.thermals[0].decay, -0.005);
  const double sep = std::hypot(s.thermals[1].x_center_m - s.thermals[0].x_center_m,
                                s.thermals[1].y_center_m - s.thermals[0].y_center_m);
  EXPECT_NEAR(sep, 350.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.initial_state(sixdof::kU), 12.6);
  EXPECT_DOUBLE_EQ(s.initial_state(sixdof::kW), -0.25);
  EXPECT_DOUBLE_EQ(s.initial_state(sixdof::kH), 40.0);
  EXPECT_DOUBLE_EQ(s.controller.weights[2], 3.0);
  EXPECT_EQ(s.controller.expansion_order, 5);
}

TEST(StaticSoar, ScenarioErrorsNameTheKeyAndValue) {
  auto message = [](const std::string& text) {
    try {
      parse_static_soar_scenario(text, "bad.toml");
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string thermals = "[[thermals]]\nx_m = 0.0\n[[thermals]]\nx_m = 350.0\n";
  std::string m = message(thermals + "[mission]\nduration_s = nan\n");
  EXPECT_NE(m.find("bad.toml: mission.duration_s: must be finite, got nan"), std::string::npos)
      << m;
  m = message(thermals + "[guidance]\nbank_max_deg = 95.0\n");
  EXPECT_NE(m.find("guidance"), std::string::npos) << m;
  EXPECT_NE(m.find("bank_max_rad"), std::string::npos) << m;
  m = message(thermals + "[glider]\nwingspan = 1.0\n");
  EXPECT_NE(m.find("glider.wingspan: unknown key"), std::string::npos) << m;
  m = message("[[thermals]]\nx_m = 0.0\n");
  EXPECT_NE(m.find("thermals: must list exactly 2 thermals"), std::string::npos) << m;
  m = message(thermals + "[glider]\nmass_kg = \"heavy\"\n");
  EXPECT_NE(m.find("glider.mass_kg: must be a number, got \"heavy\""), std::string::npos) << m;
  m = message(thermals + "[mission]\ncontrol_interval_s = 0.015\n");
  EXPECT_NE(m.find("mission.control_interval_s: must be a positive multiple"), std::string::npos)
      << m;
  EXPECT_THROW(load_static_soar_scenario("/nonexistent/x.toml"), ScenarioError);
}

TEST(StaticSoar, AerodynamicsTableListsEveryCoefficientWithItsDefault) {
  // The builtin file spells out all 24 coefficients with the struct's defaults, so the mission
  // runs on the derived set of docs/sixdof_aero.md whether it is read from the file or not.
  const SixDofAerodynamics defaults;
  const StaticSoarScenario s = load_static_soar_scenario("");
  std::set<std::string> names;
  for (const SixDofCoefficient& c : sixdof_aero_coefficients()) {
    EXPECT_TRUE(names.insert(c.name).second) << c.name;
    EXPECT_EQ(s.glider.aero.*c.member, defaults.*c.member) << c.name;
    EXPECT_NE(builtin_static_soar_text().find("\n" + std::string(c.name) + " = "),
              std::string::npos)
        << c.name;
  }
  // Each name reaches its own field: write i to the i-th field and read every field back.
  SixDofAerodynamics a;
  const auto& all = sixdof_aero_coefficients();
  for (std::size_t i = 0; i < all.size(); ++i) a.*all[i].member = static_cast<double>(i);
  for (std::size_t i = 0; i < all.size(); ++i)
    EXPECT_EQ(a.*all[i].member, static_cast<double>(i)) << all[i].name;
  EXPECT_EQ(a.drag_0, 5.0);
  EXPECT_EQ(a.yaw_aileron, 23.0);
}

TEST(StaticSoar, AerodynamicsTableOverridesAndChecksTheCoefficients) {
  const std::string thermals = "[[thermals]]\nx_m = 0.0\n[[thermals]]\nx_m = 350.0\n";
  const StaticSoarScenario s = parse_static_soar_scenario(
      thermals + "[aerodynamics]\ndrag_0 = 0.026\nyaw_r = -0.2\n", "drag.toml");
  EXPECT_EQ(s.glider.aero.drag_0, 0.026);
  EXPECT_EQ(s.glider.aero.yaw_r, -0.2);
  EXPECT_EQ(s.glider.aero.lift_alpha, SixDofAerodynamics{}.lift_alpha);
  auto message = [&](const std::string& table) {
    try {
      parse_static_soar_scenario(thermals + "[aerodynamics]\n" + table, "bad.toml");
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string m = message("drag_0 = nan\n");
  EXPECT_NE(m.find("bad.toml: aerodynamics.drag_0: must be finite, got nan"), std::string::npos)
      << m;
  m = message("pitch_alpha = 0.1\n");
  EXPECT_NE(m.find("bad.toml: aerodynamics: "), std::string::npos) << m;
  EXPECT_NE(m.find("aero.pitch_alpha must be < 0 (stability), got 0.1"), std::string::npos) << m;
  m = message("cd0 = 0.02\n");
  EXPECT_NE(m.find("bad.toml: aerodynamics.cd0: unknown key"), std::string::npos) << m;
  m = message("drag_induced = -0.1\n");
  EXPECT_NE(m.find("aero.drag_induced must be > 0"), std::string::npos) << m;
  m = message("force_model = \"linear\"\n");
  EXPECT_NE(m.find("bad.toml: aerodynamics.force_model: must be \"drag_polar\" or "
                   "\"body_axis_linear\", got \"linear\""),
            std::string::npos)
      << m;
  // Eqs 6-7 as written: the body-axis coefficients come from the polar about the glide at the
  // start's airspeed.
  const StaticSoarScenario b = parse_static_soar_scenario(
      thermals + "[aerodynamics]\nforce_model = \"body_axis_linear\"\n", "b.toml");
  EXPECT_EQ(b.glider.aero.force_model, SixDofForceModel::kBodyAxisLinear);
  TrimOptions at;
  at.airspeed_mps = b.initial_state.segment<3>(sixdof::kU).norm();
  const SixDofParameters expected = with_body_axis_forces(SixDofParameters{}, at);
  EXPECT_EQ(b.glider.aero.body_axis.x_0, expected.aero.body_axis.x_0);
  EXPECT_EQ(b.glider.aero.body_axis.z_alpha, expected.aero.body_axis.z_alpha);
  EXPECT_LT(b.glider.aero.body_axis.z_alpha, -2.0);  // ~ -(CL_a + CD)
}

TEST(StaticSoar, TwoThermalMissionGainsAltitudeInEachThermal) {
  // The builtin mission (900 s simulated, well under a second of run time).
  const StaticSoarScenario s = load_static_soar_scenario("");
  const StaticSoarResult r = run_static_soar(s);
  ASSERT_GT(r.time_enter_thermal1_s, 0.0);
  ASSERT_GT(r.time_to_target_s, r.time_enter_thermal1_s);  // reached 200 m
  ASSERT_GT(r.time_enter_thermal2_s, r.time_to_target_s);  // reached the second thermal
  EXPECT_GT(r.climb_rate_thermal1_mps, 0.2);
  EXPECT_LT(r.climb_rate_thermal1_mps, 1.5);
  EXPECT_GT(r.climb_rate_thermal2_mps, 0.2);
  EXPECT_LT(r.climb_rate_thermal2_mps, 1.5);
  EXPECT_GT(r.circles_to_target, 3.0);
  EXPECT_GE(r.altitude_lost_in_transit_m, 0.0);
  EXPECT_LT(r.altitude_lost_in_transit_m, 60.0);
  // Net gain in thermal 2: the final altitude is above the altitude at leaving thermal 1.
  EXPECT_GT(r.final_altitude_m, s.target_altitude_m + 50.0);
  // Attitude stays in the flight envelope of the linear aerodynamics.
  for (const StaticSoarSample& x : r.samples) {
    if (x.t < 60.0) continue;
    ASSERT_LT(std::abs(x.alpha_rad), 10.0 * kDeg) << "t = " << x.t;
    ASSERT_LT(std::abs(x.beta_rad), 5.0 * kDeg) << "t = " << x.t;
    ASSERT_LT(std::abs(x.x(sixdof::kPhi)), 30.0 * kDeg) << "t = " << x.t;
  }
}

TEST(StaticSoar, ClimbRatePeaksAtAModerateBank) {
  // Table 1-5's first block (pitch -7 deg, radius 28.6 m): bank 10, 15, 20, 25 deg.
  const StaticSoarScenario base = load_static_soar_scenario("");
  std::vector<double> climb;
  for (double bank : {10.0, 15.0, 20.0, 25.0}) {
    StaticSoarScenario s = base;
    s.duration_s = 360.0;
    s.output_interval_s = 0.5;
    s.guidance.bank_max_rad = bank * kDeg;
    const StaticSoarResult r = run_static_soar(s, /*single_thermal=*/true);
    climb.push_back(fitted_climb_rate(r.samples, 240.0, 360.0));
  }
  const double peak = std::max(climb[1], climb[2]);
  EXPECT_GT(peak, climb[0] + 0.1);
  EXPECT_GT(peak, climb[3] + 0.05);
  EXPECT_GT(climb[0], 0.0);
}

// ------------------------------------------------------------------------------------------------
// Command line

TEST(StaticSoarCli, WritesTrajectoryAndSummary) {
  apptest::ScratchDir dir("static_soar");
  const apptest::RunResult r = apptest::run_updraft({"static-soar", "--out", "run"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(dir.path() / "run/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* key : {"climb_rate_thermal1_mps", "climb_rate_thermal2_mps", "circles_to_target",
                          "altitude_lost_in_transit_m", "duration_s", "final_altitude_m"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_GT(j["climb_rate_thermal1_mps"].get<double>(), 0.0);
  // The builtin scenario uses eqs 6-7 as written, linearized from the polar about the trim.
  EXPECT_EQ(j["force_model"], "body_axis_linear");
  TrimOptions at;
  at.airspeed_mps = std::hypot(12.6, 0.25);  // the start's |(u, v, w)|
  const SixDofParameters body = with_body_axis_forces(SixDofParameters{}, at);
  EXPECT_EQ(j["body_axis_forces"]["z_alpha"].get<double>(), body.aero.body_axis.z_alpha);
  EXPECT_EQ(j["body_axis_forces"]["x_0"].get<double>(), body.aero.body_axis.x_0);
  std::ifstream csv(dir.path() / "run/trajectory.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t,x,y,h,psi,theta,phi,u,v,w,p,q,r,aileron,flap,elevator,Wx,Wy,Wz", 0), 0u)
      << header;
  EXPECT_FALSE(fs::exists(dir.path() / "run/top_view.png"));  // figures only with --plot
}

TEST(StaticSoarCli, FiguresAreRenderedWithGnuplot) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "gnuplot not installed";
  apptest::ScratchDir dir("static_soar_fig");
  const apptest::RunResult r =
      apptest::run_updraft({"static-soar", "--out", "run", "--plot"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(apptest::read_text(dir.path() / "run/summary.json"));
  for (const char* f : {"top_view", "thermal_profile", "altitude_wind", "attitude", "deflections",
                        "body_velocity", "energy"}) {
    for (const char* ext : {".png", ".pdf", ".svg"}) {
      const std::string name = std::string(f) + ext;
      EXPECT_EQ(apptest::figure_problem(dir.path() / "run" / name,
                                        name == "top_view.svg" ? apptest::kMaxTopViewSvgBytes
                                                               : apptest::kMaxSvgBytes),
                "");
      EXPECT_NE(std::find(j["files"].begin(), j["files"].end(), name), j["files"].end()) << name;
    }
  }
  // The seed's Figure 1-1 for both thermals of the scenario: Wz(0) = M + 0 at the centre.
  const std::string profile = apptest::read_text(dir.path() / "run" / "thermal_profile.dat");
  EXPECT_NE(profile.find("\n0 "), std::string::npos);
}

// The figures never fail the mission: without gnuplot the run writes its files and exits 0.
TEST(StaticSoarCli, MissingGnuplotLeavesTheRunStanding) {
  apptest::ScratchDir dir("static_soar_nofig");
  const apptest::RunResult r =
      apptest::run_updraft({"static-soar", "--out", "run", "--plot"}, dir.path(),
                           {"UPDRAFT_GNUPLOT=/nonexistent/gnuplot"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("updraft: note: no figures: cannot run '/nonexistent/gnuplot'"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(apptest::entries(dir.path() / "run"),
            (std::vector<std::string>{".updraft-output", "summary.json", "trajectory.csv"}));
}

TEST(StaticSoarCli, MassTradeStudyAltitudeAndEnergyGainFallWithMass) {
  apptest::ScratchDir dir("trade_mass");
  const apptest::RunResult r =
      apptest::run_updraft({"trade-study", "mass", "--out", "t"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(dir.path() / "t/trade_mass.md"));
  if (apptest::has_gnuplot()) {  // the figure beside the table
    for (const char* ext : {".png", ".pdf", ".svg"}) {
      EXPECT_EQ(apptest::figure_problem(dir.path() / "t" / (std::string("trade_mass") + ext)), "");
    }
  }
  const apptest::CsvTable t = apptest::read_csv_table(dir.path() / "t/trade_mass.csv");
  ASSERT_EQ(t.rows.size(), 7u);
  const int col = t.column("final_altitude_m");
  ASSERT_GE(col, 0);
  auto h = [&](int row) { return std::stod(t.rows[row][col]); };
  // Rows (Table 1-6 order): 0.95, 1.13, 1.36, 0.68 kg at 0.4044 m^2.
  EXPECT_GT(h(3), h(0));
  EXPECT_GT(h(0), h(1));
  EXPECT_GT(h(1), h(2));
  // More wing area at the same mass: higher (rows 5: 0.5055 m^2, 6: 0.38 m^2).
  EXPECT_GT(h(5), h(0));
  EXPECT_GT(h(0), h(6));

  // The potential energy gained, m g (h(120 s) - h(0)) with h(0) = 40 m, falls with mass on the
  // seed's falling branch (0.95 -> 1.13 -> 1.36 kg: 568, 240, -397) and rises with wing area.
  const int gain_col = t.column("pe_gain_j");
  ASSERT_GE(gain_col, 0);
  auto gain = [&](int row) { return std::stod(t.rows[row][gain_col]); };
  const int mass_col = t.column("mass_kg");
  for (int row = 0; row < 7; ++row)
    EXPECT_NEAR(gain(row), std::stod(t.rows[row][mass_col]) * 9.81 * (h(row) - 40.0), 0.05)
        << "row " << row;
  EXPECT_GT(gain(0), gain(1));
  EXPECT_GT(gain(1), gain(2));
  EXPECT_GT(gain(5), gain(0));
  EXPECT_GT(gain(0), gain(6));
}

TEST(StaticSoarCli, DragTradeStudyClimbFollowsThePolar) {
  apptest::ScratchDir dir("trade_drag");
  const apptest::RunResult r =
      apptest::run_updraft({"trade-study", "drag", "--out", "t"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(dir.path() / "t/trade_drag.md"));
  if (apptest::has_gnuplot()) {
    for (const char* ext : {".png", ".pdf", ".svg"}) {
      EXPECT_EQ(apptest::figure_problem(dir.path() / "t" / (std::string("trade_drag") + ext)), "");
    }
  }
  const apptest::CsvTable t = apptest::read_csv_table(dir.path() / "t/trade_drag.csv");
  // 7 CD0 values (6 + the scenario's 0.0179) by 4 efficiencies (3 + the scenario's 0.90).
  ASSERT_EQ(t.rows.size(), 28u);
  auto value = [&](std::size_t row, const char* column) {
    const int c = t.column(column);
    EXPECT_GE(c, 0) << column;
    return std::stod(t.rows[row][c]);
  };
  const double aspect_ratio = 0.9144 * 0.9144 / 0.4044;
  int base_rows = 0;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const double cd0 = value(i, "drag_0"), k = value(i, "drag_induced");
    if (value(i, "scenario_polar") == 1.0) {
      ++base_rows;
      EXPECT_EQ(cd0, 0.0179);
      EXPECT_EQ(k, 0.1711);
    } else {
      EXPECT_NEAR(k, 1.0 / (std::numbers::pi * value(i, "oswald_efficiency") * aspect_ratio),
                  1e-12);
    }
    EXPECT_NEAR(value(i, "max_lift_to_drag"), 0.5 / std::sqrt(cd0 * k), 1e-9);
    // Same thermals, same guidance: the same climb in both (within 0.01 m/s), wherever the
    // glider reaches 200 m and so the second thermal (all but the most draggy polars).
    const bool reached = value(i, "time_to_target_s") > 0.0;
    if (reached) {
      EXPECT_NEAR(value(i, "climb_rate_thermal1_mps"), value(i, "climb_rate_thermal2_mps"), 0.01)
          << "row " << i;
    } else {
      EXPECT_GE(cd0, 0.034) << "row " << i;
    }
    if (i % 7 == 0) continue;
    // Within one efficiency, rows rise in CD0: less L/D, more sink, slower climb, later at 200 m.
    EXPECT_GT(cd0, value(i - 1, "drag_0"));
    EXPECT_LT(value(i, "trim_lift_to_drag"), value(i - 1, "trim_lift_to_drag")) << "row " << i;
    EXPECT_GT(value(i, "trim_sink_mps"), value(i - 1, "trim_sink_mps")) << "row " << i;
    EXPECT_LT(value(i, "climb_rate_thermal1_mps"), value(i - 1, "climb_rate_thermal1_mps"))
        << "row " << i;
    if (reached) {
      EXPECT_GT(value(i, "time_to_target_s"), value(i - 1, "time_to_target_s")) << "row " << i;
    }
  }
  EXPECT_EQ(base_rows, 1);
  // Falling efficiency at the same CD0 (blocks of 7 rows): slower climb.
  for (std::size_t i = 7; i < t.rows.size(); ++i) {
    EXPECT_EQ(value(i, "drag_0"), value(i - 7, "drag_0"));
    EXPECT_LT(value(i, "oswald_efficiency"), value(i - 7, "oswald_efficiency"));
    EXPECT_LT(value(i, "climb_rate_thermal1_mps"), value(i - 7, "climb_rate_thermal1_mps"))
        << "row " << i;
  }
  // The scenario's row is the mission itself: static-soar's summary, bit for bit.
  const apptest::RunResult m = apptest::run_updraft({"static-soar", "--out", "run"}, dir.path());
  ASSERT_EQ(m.code, 0) << m.err;
  std::ifstream in(dir.path() / "run/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    if (value(i, "scenario_polar") != 1.0) continue;
    EXPECT_EQ(value(i, "climb_rate_thermal1_mps"), j["climb_rate_thermal1_mps"].get<double>());
    EXPECT_EQ(value(i, "climb_rate_thermal2_mps"), j["climb_rate_thermal2_mps"].get<double>());
    EXPECT_EQ(value(i, "time_to_target_s"), j["time_to_target_s"].get<double>());
  }
}

TEST(StaticSoarCli, BadInputExitsTwoAndWritesNothing) {
  apptest::ScratchDir dir("static_soar_bad");
  auto expect_usage = [&](const std::vector<std::string>& args, const std::string& fragment) {
    const apptest::RunResult r = apptest::run_updraft(args, dir.path());
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("updraft: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir.path() / "out")) << "nothing half-written";
  };
  expect_usage({"static-soar", "missing.toml", "--out", "out"}, "missing.toml");
  expect_usage({"static-soar", "--bogus"}, "bogus");
  {
    std::ofstream f(dir.path() / "nan.toml");
    f << "[[thermals]]\nx_m = 0.0\n[[thermals]]\nx_m = 350.0\n[start]\nh_m = nan\n";
  }
  expect_usage({"static-soar", "nan.toml", "--out", "out"}, "start.h_m: must be finite, got nan");
  expect_usage({"trade-study", "speed", "--out", "out"}, "speed");
  {
    std::ofstream f(dir.path() / "unstable.toml");
    f << "[[thermals]]\nx_m = 0.0\n[[thermals]]\nx_m = 350.0\n[aerodynamics]\n"
         "yaw_beta = -0.1\n";
  }
  expect_usage({"trade-study", "drag", "--scenario", "unstable.toml", "--out", "out"},
               "unstable.toml: aerodynamics: sixdof: aero.yaw_beta must be > 0");
  expect_usage({"trade-study", "bank", "--scenario", "missing.toml", "--out", "out"},
               "missing.toml");
}

}  // namespace
}  // namespace updraft
