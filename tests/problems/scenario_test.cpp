// Scenario files: builtins, MODELS.md values, the strict loader's error corpus, custom files;
// their strictness and bases are in scenario_base_test.cpp.

#include "updraft/problems/scenario.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/receding_horizon.hpp"

namespace updraft {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Scenario, BuiltinIds) {
  EXPECT_EQ(builtin_scenario_ids(), (std::vector<std::string>{"S1", "S2", "M1", "M2", "M3"}));
}

TEST(Scenario, EveryBuiltinLoadsBuildsAndDescribes) {
  for (const std::string& id : builtin_scenario_ids()) {
    SCOPED_TRACE(id);
    const Scenario s = load_scenario(id);
    EXPECT_EQ(s.id, id);
    EXPECT_EQ(s.source, "builtin:" + id);
    EXPECT_FALSE(s.description.empty());
    EXPECT_EQ(s.description.find('\n'), std::string::npos);
    const ScenarioProblem p = build_problem(s);
    ASSERT_TRUE(p.ocp);
    const SingleShooting ss(p.ocp, p.controls, p.steps);
    EXPECT_EQ(ss.num_variables(), p.guess.size());
    const Bounds& b = ss.variable_bounds();
    for (int i = 0; i < p.guess.size(); ++i) {
      EXPECT_GE(p.guess(i), b.lower(i)) << ss.layout().names()[i];
      EXPECT_LE(p.guess(i), b.upper(i)) << ss.layout().names()[i];
    }
    const std::string d = describe(s);
    EXPECT_NE(d.find("builtin:" + id), std::string::npos);
    EXPECT_NE(d.find("embedded at build time from problems/scenarios/" + id + ".toml"),
              std::string::npos);
    EXPECT_NE(d.find("induced-drag factor k"), std::string::npos);
  }
}

TEST(Scenario, EmbeddedTextMatchesSourceFiles) {
  for (const std::string& id : builtin_scenario_ids()) {
    const fs::path file = fs::path(UPDRAFT_SOURCE_DIR) / "problems/scenarios" / (id + ".toml");
    EXPECT_EQ(builtin_scenario_text(id), read_text(file)) << id << ": rebuild to re-embed";
    // Loading the file by path gives the same scenario, with the path as its source.
    const Scenario by_path = load_scenario(file.string());
    EXPECT_EQ(by_path.source, file.string());
    EXPECT_EQ(by_path.id, id);
  }
  EXPECT_THROW(builtin_scenario_text("S9"), ScenarioError);
}

TEST(Scenario, IdsAreCaseSensitive) {
  try {
    load_scenario("s1");
    FAIL() << "s1 must be treated as a (missing) file";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()),
              "s1: cannot open scenario file (not a file, nor a built-in id: S1, S2, M1, M2, M3)");
  }
}

TEST(Scenario, ParameterCountsMatchModelsTable) {
  const ScenarioProblem s1 = build_problem(load_scenario("S1"));
  const ScenarioProblem s2 = build_problem(load_scenario("S2"));
  EXPECT_EQ(s1.controls.num_parameters(), 31);
  EXPECT_EQ(s1.guess.size(), 36);
  EXPECT_EQ(s2.controls.num_parameters(), 50);
  EXPECT_EQ(s2.guess.size(), 55);
  EXPECT_EQ(s1.steps, 200);
  EXPECT_EQ(s2.steps, 200);
  for (const ScenarioProblem* p : {&s1, &s2}) {
    const SingleShooting ss(p->ocp, p->controls, p->steps);
    EXPECT_EQ(ss.layout().num_free_initial_states(), 4);  // y0, V0, gamma0, psi0
    EXPECT_TRUE(ss.layout().tf_free());
  }
}

void expect_glider_table_2_7(const GliderParameters& g) {
  EXPECT_EQ(g.mass_kg, 1.55);
  EXPECT_EQ(g.wing_area_m2, 0.3406);
  EXPECT_EQ(g.cd0, 0.010);
  EXPECT_EQ(g.lift_to_drag_max, 38.0);
  EXPECT_EQ(g.air_density_kgpm3, 1.225);
  EXPECT_EQ(g.gravity_mps2, 9.81);
  EXPECT_NEAR(g.induced_drag_factor(), 0.0173130, 5e-8);
}

void expect_allen_table_2_8(const WindComponent& c) {
  ASSERT_TRUE(std::holds_alternative<AllenThermal>(c));
  const AllenThermal& a = std::get<AllenThermal>(c);
  EXPECT_EQ(a.x_center_m, 0.0);
  EXPECT_EQ(a.y_center_m, 0.0);
  EXPECT_EQ(a.peak_mps, 1.55);
  EXPECT_EQ(a.outer_radius_m, 41.2);
  EXPECT_EQ(a.k1, 1.93);
  EXPECT_EQ(a.k2, 2.63);
  EXPECT_EQ(a.k3, -0.015);
  EXPECT_EQ(a.k4, -0.050);
  EXPECT_EQ(a.environmental_sink_mps, -0.10);
  EXPECT_FALSE(a.downdraft);
  EXPECT_EQ(a.smoothing_m, 0.0);
}

void expect_cosine(const WindComponent& c, double ellipticity) {
  ASSERT_TRUE(std::holds_alternative<CosineThermal>(c));
  const CosineThermal& t = std::get<CosineThermal>(c);
  EXPECT_EQ(t.x_center_m, 0.0);
  EXPECT_EQ(t.y_center_m, 0.0);
  EXPECT_EQ(t.radius_m, 30.0);
  EXPECT_EQ(t.strength_mps, 2.0);
  EXPECT_EQ(t.surrounding_sink_mps, -0.1);
  EXPECT_EQ(t.ellipticity, ellipticity);
  EXPECT_EQ(t.decay, -0.0015);
  EXPECT_EQ(t.decay_form, CosineDecay::kDistanceSquared);
}

void expect_gradient(const WindComponent& c, double h_min, double h_max, double w_min,
                     double w_max) {
  ASSERT_TRUE(std::holds_alternative<WindGradient>(c));
  const WindGradient& g = std::get<WindGradient>(c);
  EXPECT_EQ(g.h_min_m, h_min);
  EXPECT_EQ(g.h_max_m, h_max);
  EXPECT_EQ(g.w_min_mps, w_min);
  EXPECT_EQ(g.w_max_mps, w_max);
  EXPECT_EQ(g.shape, 1.0);
  EXPECT_DOUBLE_EQ(g.direction_rad, std::numbers::pi);  // toward -x
}

void expect_control_bounds(const Scenario& s, double v_min) {
  EXPECT_DOUBLE_EQ(s.control_bounds.upper(kPhi), 130.0 * kDeg);
  EXPECT_DOUBLE_EQ(s.control_bounds.lower(kPhi), -130.0 * kDeg);
  EXPECT_DOUBLE_EQ(s.control_rate_bounds.upper(kPhi), 45.0 * kDeg);
  EXPECT_DOUBLE_EQ(s.control_rate_bounds.lower(kPhi), -45.0 * kDeg);
  EXPECT_EQ(s.control_bounds.lower(kCL), -0.2);
  EXPECT_EQ(s.control_bounds.upper(kCL), 1.2);
  EXPECT_EQ(s.control_rate_bounds.lower(kCL), -0.5);
  EXPECT_EQ(s.control_rate_bounds.upper(kCL), 0.5);
  EXPECT_EQ(s.airspeed_min_mps, v_min);
  EXPECT_EQ(s.airspeed_max_mps, 30.0);
}

void expect_closed_cycle_section_4(const Scenario& s) {
  ASSERT_EQ(s.kind, ScenarioKind::kClosedCycle);
  const ClosedCycleSpec& cc = s.closed_cycle;
  EXPECT_EQ(cc.objective, CycleObjective::kAltitudeGain);
  EXPECT_EQ(cc.steps, 200);
  EXPECT_EQ(cc.tf_min_s, 2.0);
  EXPECT_EQ(cc.tf_max_s, 20.0);
  const Bounds& b = cc.initial_state_bounds;
  EXPECT_EQ(b.lower(kX), 0.0);
  EXPECT_EQ(b.upper(kX), 0.0);
  EXPECT_EQ(b.lower(kH), 50.0);
  EXPECT_EQ(b.upper(kH), 50.0);
  EXPECT_EQ(b.lower(kY), 0.0);
  EXPECT_EQ(b.upper(kY), 80.0);
  EXPECT_EQ(b.lower(kV), 3.0);
  EXPECT_EQ(b.upper(kV), 30.0);
  EXPECT_DOUBLE_EQ(b.lower(kGamma), -50.0 * kDeg);
  EXPECT_DOUBLE_EQ(b.upper(kGamma), 50.0 * kDeg);
  EXPECT_DOUBLE_EQ(b.lower(kPsi), -90.0 * kDeg);
  EXPECT_DOUBLE_EQ(b.upper(kPsi), 90.0 * kDeg);
  expect_control_bounds(s, 3.0);
  // The OCP carries the same bounds, the airspeed path bound as a state bound.
  const ScenarioProblem p = build_problem(s);
  const OcpInfo& info = p.ocp->info();
  EXPECT_EQ(info.state_bounds.lower(kV), 3.0);
  EXPECT_EQ(info.state_bounds.upper(kV), 30.0);
  EXPECT_TRUE(std::isinf(info.state_bounds.upper(kH)));
  EXPECT_EQ(info.tf_lower, 2.0);
  EXPECT_EQ(info.tf_upper, 20.0);
  EXPECT_EQ(info.boundary_bounds.lower, Vector::Zero(5));
  EXPECT_EQ(info.boundary_bounds.upper, Vector::Zero(5));
}

TEST(Scenario, S1MatchesModels) {
  const Scenario s = load_scenario("S1");
  expect_glider_table_2_7(s.glider);
  ASSERT_EQ(s.wind.components().size(), 1u);
  expect_allen_table_2_8(s.wind.components()[0]);
  expect_closed_cycle_section_4(s);
  EXPECT_DOUBLE_EQ(s.closed_cycle.heading_change_rad, 2.0 * std::numbers::pi);
  ASSERT_EQ(s.closed_cycle.channels.size(), 2u);
  EXPECT_EQ(s.closed_cycle.channels[kPhi].kind, ControlKind::kCubicHermite);
  EXPECT_EQ(s.closed_cycle.channels[kPhi].segments, 15);
  EXPECT_TRUE(s.closed_cycle.channels[kPhi].periodic);
  EXPECT_EQ(s.closed_cycle.channels[kCL].kind, ControlKind::kConstant);
  // Guess: the steady 20 deg gliding turn at CL = 1.0 documented in S1.toml.
  const ClosedCycleSpec& cc = s.closed_cycle;
  for (int j = 0; j < 15; ++j) {
    EXPECT_DOUBLE_EQ(cc.guess_theta(2 * j), 20.0 * kDeg);
    EXPECT_EQ(cc.guess_theta(2 * j + 1), 0.0);
  }
  EXPECT_EQ(cc.guess_theta(30), 1.0);
  const GliderParameters& g = s.glider;
  const double cl = 1.0, phi = 20.0 * kDeg;
  const double dl = (g.cd0 + g.induced_drag_factor() * cl * cl) / cl;
  const double gamma = std::atan(-dl / std::cos(phi));
  const double v = std::sqrt(2.0 * g.mass_kg * g.gravity_mps2 * std::cos(gamma) /
                             (g.air_density_kgpm3 * g.wing_area_m2 * cl * std::cos(phi)));
  EXPECT_NEAR(cc.guess_x0(kGamma), gamma, 1e-6);
  EXPECT_NEAR(cc.guess_x0(kV), v, 1e-4);
  EXPECT_NEAR(cc.guess_tf_s, 2.0 * std::numbers::pi * v / (g.gravity_mps2 * std::tan(phi)), 1e-4);
}

TEST(Scenario, S2MatchesModels) {
  const Scenario s = load_scenario("S2");
  expect_glider_table_2_7(s.glider);
  ASSERT_EQ(s.wind.components().size(), 2u);
  expect_allen_table_2_8(s.wind.components()[0]);
  expect_gradient(s.wind.components()[1], 40.0, 70.0, 4.0, 9.0);
  expect_closed_cycle_section_4(s);
  EXPECT_EQ(s.closed_cycle.heading_change_rad, 0.0);
  EXPECT_EQ(s.closed_cycle.channels[kPhi].segments, 15);
  EXPECT_EQ(s.closed_cycle.channels[kCL].kind, ControlKind::kCubicHermite);
  EXPECT_EQ(s.closed_cycle.channels[kCL].segments, 10);
  EXPECT_TRUE(s.closed_cycle.channels[kCL].periodic);
  // Guess: phi = 30 deg sin(2 pi t / tf) at the Hermite nodes, CL = 1.2.
  const ClosedCycleSpec& cc = s.closed_cycle;
  const double a = 30.0 * kDeg, w = 2.0 * std::numbers::pi;
  for (int j = 0; j < 15; ++j) {
    EXPECT_NEAR(cc.guess_theta(2 * j), a * std::sin(w * j / 15.0), 1e-15);
    EXPECT_NEAR(cc.guess_theta(2 * j + 1), a * w / cc.guess_tf_s * std::cos(w * j / 15.0), 1e-15);
  }
  for (int j = 0; j < 10; ++j) {
    EXPECT_EQ(cc.guess_theta(30 + 2 * j), 1.2);
    EXPECT_EQ(cc.guess_theta(31 + 2 * j), 0.0);
  }
}

void expect_receding_horizon_section_5(const Scenario& s) {
  ASSERT_EQ(s.kind, ScenarioKind::kRecedingHorizon);
  expect_glider_table_2_7(s.glider);
  expect_control_bounds(s, 2.5);
  const RecedingHorizonSpec& rh = s.receding_horizon;
  EXPECT_EQ(rh.horizon_s, 10.0);
  EXPECT_EQ(rh.update_interval_s, 0.05);
  EXPECT_EQ(rh.steps, 200);
  EXPECT_EQ(rh.duration_s, 60.0);
  Vector start(6);
  start << -50.0, 0.0, 0.0, 10.0, 0.0, 0.0;
  EXPECT_EQ(rh.start_state, start);
  EXPECT_EQ(rh.guess_controls(kPhi), 0.0);
  EXPECT_EQ(rh.guess_controls(kCL), 1.2);
  EXPECT_GT(rh.core_distance_weight_per_m2, 0.0);
  EXPECT_GT(rh.rate_weight.minCoeff(), 0.0);
  EXPECT_EQ(rh.model_wind_smoothing_m, 0.5);
  // The controller's problem holds the [bounds] rate bounds by its rate boundary function.
  EXPECT_EQ(rh.rate_barrier_weight, 0.01);
  const SoaringCostOptions c = soaring_cost_options(s);
  EXPECT_EQ(c.rate_max(kPhi), s.control_rate_bounds.upper(kPhi));
  EXPECT_NEAR(c.rate_max(kPhi), 45.0 * kDeg, 1e-15);
  EXPECT_EQ(c.rate_max(kCL), 0.5);
  EXPECT_EQ(c.rate_barrier_weight, rh.rate_barrier_weight);
  // Placeholder problem: one horizon, fixed start, piecewise-constant controls on every step.
  const ScenarioProblem p = build_problem(s);
  EXPECT_EQ(p.steps, 200);
  EXPECT_EQ(p.controls.num_parameters(), 400);
  EXPECT_EQ(p.guess.size(), 400);
  EXPECT_EQ(p.ocp->info().tf_lower, 10.0);
  EXPECT_EQ(p.ocp->info().tf_upper, 10.0);
  EXPECT_EQ(p.ocp->info().state_bounds.lower(kV), 2.5);
}

// [bounds]' rate bounds and receding_horizon.cost.rate_barrier_weight reach the controller's
// problem.
TEST(Scenario, RecedingHorizonRateBoundsReachTheStageProblem) {
  std::string text = builtin_scenario_text("M3");
  auto replace = [&](const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("bank_rate_max_deg_s = 45.0", "bank_rate_max_deg_s = 30.0");
  replace("cl_rate_max_per_s = 0.5", "cl_rate_max_per_s = 0.25");
  replace("\nrate_barrier_weight = 0.01", "\nrate_barrier_weight = 0.05");
  const Scenario s = parse_scenario(text, "M3-rates.toml");
  EXPECT_EQ(s.receding_horizon.rate_barrier_weight, 0.05);
  const auto problem = make_soaring_problem(s);
  EXPECT_NEAR(problem->cost_options().rate_max(kPhi), 30.0 * kDeg, 1e-15);
  EXPECT_EQ(problem->cost_options().rate_max(kCL), 0.25);
  EXPECT_EQ(problem->cost_options().rate_barrier_weight, 0.05);
  EXPECT_NE(describe(s).find("rate barrier weight 0.05 m"), std::string::npos) << describe(s);
}

TEST(Scenario, M1M2M3MatchModels) {
  const Scenario m1 = load_scenario("M1");
  expect_receding_horizon_section_5(m1);
  ASSERT_EQ(m1.wind.components().size(), 1u);
  expect_cosine(m1.wind.components()[0], 1.0);

  const Scenario m2 = load_scenario("M2");
  expect_receding_horizon_section_5(m2);
  ASSERT_EQ(m2.wind.components().size(), 1u);
  expect_cosine(m2.wind.components()[0], 0.7);

  const Scenario m3 = load_scenario("M3");
  expect_receding_horizon_section_5(m3);
  ASSERT_EQ(m3.wind.components().size(), 2u);
  expect_cosine(m3.wind.components()[0], 1.0);
  expect_gradient(m3.wind.components()[1], -1.0, 100.0, 0.0, 12.0);
}

// ------------------------------------------------------------------------------------------------
// The bad-file corpus: every file's first line is "# expect: <fragment of the message>".

TEST(Scenario, BadCorpusGivesOneLineMessagesNamingFileKeyAndValue) {
  const fs::path dir = fs::path(UPDRAFT_SOURCE_DIR) / "tests/problems/data/bad_scenarios";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".toml") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 15u);
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.filename().string());
    std::ifstream in(f);
    std::string first;
    std::getline(in, first);
    const std::string prefix = "# expect: ";
    ASSERT_EQ(first.rfind(prefix, 0), 0u) << "first line must be '# expect: ...'";
    const std::string expected = first.substr(prefix.size());
    ASSERT_FALSE(expected.empty());
    try {
      load_scenario(f.string());
      ADD_FAILURE() << "loaded without error";
    } catch (const ScenarioError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(expected), std::string::npos) << "message: " << what;
      EXPECT_EQ(what.rfind(f.string(), 0), 0u) << "must start with the file name: " << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
}

TEST(Scenario, ErrorsNameTheSourceGivenToParse) {
  try {
    parse_scenario("id = \"x\"\nkind = 3\n", "inline.toml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_STREQ(e.what(), "inline.toml: kind: must be a string, got 3");
  }
  try {
    parse_scenario("id = [", "broken.toml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("broken.toml:1:", 0), 0u) << e.what();
  }
}

// ------------------------------------------------------------------------------------------------
// A custom file exercising the other forms: radians, explicit guess values, piecewise-constant
// control, uniform wind, distance decay, smoothing, the climb-rate objective.

constexpr const char* kCustom = R"(
id = "custom-1"
kind = "closed_cycle"
description = "custom test scenario"

[glider]
mass_kg = 2.0
wing_area_m2 = 0.5
cd0 = 0.012
lift_to_drag_max = 30
air_density_kgpm3 = 1.2
gravity_mps2 = 9.8

[wind]
smoothing_m = 0.25

[[wind.components]]
type = "cosine_thermal"
x_center_m = 10.0
y_center_m = -5.0
radius_m = 40.0
strength_mps = 3.0
surrounding_sink_mps = -0.2
ellipticity = 0.8
decay = -0.005
decay_form = "distance"

[[wind.components]]
type = "uniform_wind"
speed_mps = 2.5
direction_rad = 1.0

[bounds]
bank_max_rad = 1.0
bank_rate_max_rad_s = 0.5
cl_min = 0.0
cl_max = 1.0
cl_rate_max_per_s = 0.25
airspeed_min_mps = 4.0
airspeed_max_mps = 25.0

[closed_cycle]
heading_change_rad = -6.283185307179586
objective = "climb_rate"
steps = 120
tf_min_s = 3.0
tf_max_s = 30.0

[closed_cycle.initial]
x0_m = 1.0
h0_m = 100.0
y0_min_m = -10.0
y0_max_m = 10.0
V0_min_mps = 5.0
V0_max_mps = 20.0
gamma0_min_rad = -0.5
gamma0_max_rad = 0.5
psi0_min_rad = -3.0
psi0_max_rad = 3.0

[closed_cycle.controls.phi]
kind = "cubic_hermite"
segments = 3
periodic = false

[closed_cycle.controls.CL]
kind = "piecewise_constant"
segments = 4

[closed_cycle.guess]
y0_m = 2.0
V0_mps = 11.0
gamma0_rad = -0.1
psi0_rad = 2.5
tf_s = 12.0

[closed_cycle.guess.phi]
values_rad = [-0.5, -0.25, 0.25, 0.5]
rates_rad_s = [0.1, 0.2, -0.2, -0.1]

[closed_cycle.guess.CL]
values = [0.5, 0.6, 0.7, 0.8]
)";

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("updraft_scenario_test_" + std::to_string(::getpid()) +
                                         "_" + std::to_string(counter_++));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  fs::path path_;
};

TEST(Scenario, CustomFileRoundTrip) {
  TempDir dir;
  const fs::path file = dir.path() / "custom.toml";
  std::ofstream(file) << kCustom;
  const Scenario s = load_scenario(file.string());
  EXPECT_EQ(s.id, "custom-1");
  EXPECT_EQ(s.source, file.string());
  EXPECT_EQ(s.description, "custom test scenario");
  const GliderParameters& g = s.glider;
  EXPECT_EQ(std::vector<double>({g.mass_kg, g.wing_area_m2, g.cd0, g.lift_to_drag_max,
                                 g.air_density_kgpm3, g.gravity_mps2}),
            std::vector<double>({2.0, 0.5, 0.012, 30.0, 1.2, 9.8}));
  EXPECT_TRUE(s.base.empty());
  EXPECT_TRUE(s.inherited_keys.empty());
  EXPECT_EQ(s.smoothing_m, 0.25);
  ASSERT_EQ(s.wind.components().size(), 2u);
  const CosineThermal& c = std::get<CosineThermal>(s.wind.components()[0]);
  EXPECT_EQ(c.x_center_m, 10.0);
  EXPECT_EQ(c.y_center_m, -5.0);
  EXPECT_EQ(c.radius_m, 40.0);
  EXPECT_EQ(c.strength_mps, 3.0);
  EXPECT_EQ(c.surrounding_sink_mps, -0.2);
  EXPECT_EQ(c.ellipticity, 0.8);
  EXPECT_EQ(c.decay, -0.005);
  EXPECT_EQ(c.decay_form, CosineDecay::kDistance);
  EXPECT_EQ(c.smoothing_m, 0.25);  // wind.smoothing_m reaches every component
  const UniformWind& u = std::get<UniformWind>(s.wind.components()[1]);
  EXPECT_EQ(u.speed_mps, 2.5);
  EXPECT_EQ(u.direction_rad, 1.0);

  EXPECT_EQ(s.control_bounds.upper(kPhi), 1.0);
  EXPECT_EQ(s.control_rate_bounds.upper(kPhi), 0.5);
  EXPECT_EQ(s.control_bounds.lower(kCL), 0.0);
  EXPECT_EQ(s.control_rate_bounds.upper(kCL), 0.25);
  EXPECT_EQ(s.airspeed_min_mps, 4.0);
  EXPECT_EQ(s.airspeed_max_mps, 25.0);

  const ClosedCycleSpec& cc = s.closed_cycle;
  EXPECT_EQ(cc.heading_change_rad, -6.283185307179586);
  EXPECT_EQ(cc.objective, CycleObjective::kClimbRate);
  EXPECT_EQ(cc.steps, 120);
  EXPECT_EQ(cc.tf_min_s, 3.0);
  EXPECT_EQ(cc.tf_max_s, 30.0);
  Vector lo(6), hi(6), x0(6);
  lo << 1.0, -10.0, 100.0, 5.0, -0.5, -3.0;
  hi << 1.0, 10.0, 100.0, 20.0, 0.5, 3.0;
  x0 << 1.0, 2.0, 100.0, 11.0, -0.1, 2.5;
  EXPECT_EQ(cc.initial_state_bounds.lower, lo);
  EXPECT_EQ(cc.initial_state_bounds.upper, hi);
  EXPECT_EQ(cc.guess_x0, x0);
  EXPECT_EQ(cc.guess_tf_s, 12.0);
  Vector theta(12);
  theta << -0.5, 0.1, -0.25, 0.2, 0.25, -0.2, 0.5, -0.1, 0.5, 0.6, 0.7, 0.8;
  EXPECT_EQ(cc.guess_theta, theta);

  const ScenarioProblem p = build_problem(s);
  EXPECT_EQ(p.steps, 120);
  // 4 free initial states (y, V, gamma, psi) + 8 Hermite + 4 piecewise constant + tf.
  EXPECT_EQ(p.guess.size(), 17);
  const SingleShooting ss(p.ocp, p.controls, p.steps);
  Vector x0_out(6), theta_out(12), p_out(0);
  double tf = 0.0;
  ss.layout().unpack(p.guess, x0_out, theta_out, p_out, tf);
  EXPECT_EQ(x0_out, x0);
  EXPECT_EQ(theta_out, theta);
  EXPECT_EQ(tf, 12.0);
  EXPECT_EQ(p.ocp->info().state_bounds.lower(kV), 4.0);

  // The same text parses identically from memory.
  const Scenario again = parse_scenario(kCustom, "memory");
  EXPECT_EQ(again.closed_cycle.guess_theta, cc.guess_theta);
  EXPECT_EQ(again.source, "memory");
  EXPECT_NE(describe(s).find("custom-1"), std::string::npos);
}

TEST(Scenario, BuiltinTextWrittenToAFileLoadsTheSame) {
  TempDir dir;
  for (const std::string& id : builtin_scenario_ids()) {
    const fs::path file = dir.path() / (id + "_copy.toml");
    std::ofstream(file) << builtin_scenario_text(id);
    const Scenario a = load_scenario(id), b = load_scenario(file.string());
    EXPECT_EQ(a.id, b.id);
    const ScenarioProblem pa = build_problem(a), pb = build_problem(b);
    EXPECT_EQ(pa.guess, pb.guess);
    // describe() differs only in the source line.
    std::string da = describe(a), db = describe(b);
    da = da.substr(da.find("\nglider"));
    db = db.substr(db.find("\nglider"));
    EXPECT_EQ(da, db);
  }
}

}  // namespace
}  // namespace updraft
