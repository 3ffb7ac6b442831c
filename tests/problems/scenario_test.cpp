// Scenario files: builtins, MODELS.md values, the strict loader's error corpus, custom files.

#include "updraft/problems/scenario.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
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

// ------------------------------------------------------------------------------------------------
// Strictness and bases: every key of S1.toml is required without a base and taken from the base
// with one.

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string join_without(const std::vector<std::string>& lines, std::size_t skip) {
  std::string text;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (i != skip) text += lines[i] + "\n";
  }
  return text;
}

// A `key = value` line of a scenario file: its line index, the key path of its table
// ("wind.components[0]", "" at the top) and the key.
struct KeyLine {
  std::size_t line;
  std::string table;
  std::string key;
  std::string path() const { return table.empty() ? key : table + "." + key; }
};

std::vector<KeyLine> key_lines(const std::vector<std::string>& lines) {
  std::vector<KeyLine> keys;
  std::string table;
  std::map<std::string, int> array_items;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (l.rfind("[[", 0) == 0) {
      const std::string name = l.substr(2, l.find("]]") - 2);
      table = name + "[" + std::to_string(array_items[name]++) + "]";
    } else if (l.rfind('[', 0) == 0) {
      table = l.substr(1, l.find(']') - 1);
    } else if (!l.empty() && l[0] != '#' && l.find(" = ") != std::string::npos) {
      keys.push_back({i, table, l.substr(0, l.find(" = "))});
    }
  }
  return keys;
}

// The key a missing-key message names first: an angle by its radian spelling.
std::string radian_spelling(const std::string& key) {
  for (const auto& [deg, rad] : {std::pair{"_deg_s", "_rad_s"}, std::pair{"_deg", "_rad"}}) {
    const std::string d(deg);
    if (key.size() > d.size() && key.compare(key.size() - d.size(), d.size(), d) == 0) {
      return key.substr(0, key.size() - d.size()) + rad;
    }
  }
  return key;
}

// describe() from the glider section on (the header names the source and the base).
std::string describe_values(const Scenario& s) {
  const std::string d = describe(s);
  return d.substr(d.find("\nglider\n"));
}

TEST(Scenario, EveryKeyOfS1IsRequiredWithoutABase) {
  const std::vector<std::string> lines = split_lines(builtin_scenario_text("S1"));
  const std::vector<KeyLine> keys = key_lines(lines);
  ASSERT_GE(keys.size(), 50u);
  std::size_t refused = 0;
  for (const KeyLine& k : keys) {
    SCOPED_TRACE(k.path());
    const std::string file = "S1-without-" + k.key + ".toml";
    const std::string text = join_without(lines, k.line);
    if (k.key == "description") {  // the one key that is neither physical nor numerical
      EXPECT_EQ(parse_scenario(text, file).description, "");
      continue;
    }
    try {
      parse_scenario(text, file);
      ADD_FAILURE() << "loaded without " << k.path();
    } catch (const ScenarioError& e) {
      const std::string what = e.what();
      const std::string k_rad =
          k.table.empty() ? radian_spelling(k.key) : k.table + "." + radian_spelling(k.key);
      EXPECT_EQ(what.rfind(file + ": " + k_rad + ": missing required key", 0), 0u) << what;
      EXPECT_NE(what.find(k.key), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
      ++refused;
    }
  }
  EXPECT_EQ(refused, keys.size() - 1);
}

TEST(Scenario, EveryKeyOfS1LeftOutWithBaseS1IsTakenFromIt) {
  const Scenario s1 = load_scenario("S1");
  const Vector guess = build_problem(s1).guess;
  const std::vector<std::string> lines =
      split_lines("base = \"S1\"\n" + builtin_scenario_text("S1"));
  // Stating every key, the file inherits nothing.
  const Scenario all = parse_scenario(join_without(lines, lines.size()), "S1-all.toml");
  EXPECT_EQ(all.base, "S1");
  EXPECT_TRUE(all.inherited_keys.empty());
  EXPECT_EQ(describe_values(all), describe_values(s1));
  EXPECT_NE(describe(all).find("base: S1 (builtin:S1); 0 value(s) inherited"), std::string::npos);

  std::size_t taken = 0;
  for (const KeyLine& k : key_lines(lines)) {
    if (k.key == "base" || k.key == "id") continue;  // the file's own
    SCOPED_TRACE(k.path());
    const std::string file = "S1-based-without-" + k.key + ".toml";
    const std::string text = join_without(lines, k.line);
    if (k.table.rfind("wind.components", 0) == 0) {
      // [[wind.components]] replaces the base's array whole: its keys are still required.
      try {
        parse_scenario(text, file);
        ADD_FAILURE() << "loaded without " << k.path();
      } catch (const ScenarioError& e) {
        EXPECT_NE(std::string(e.what()).find(k.table + "." + k.key + ": missing required key"),
                  std::string::npos)
            << e.what();
      }
      continue;
    }
    const Scenario s = parse_scenario(text, file);
    EXPECT_EQ(s.base, "S1");
    EXPECT_TRUE(s.guess_note.empty()) << s.guess_note;
    EXPECT_EQ(describe_values(s), describe_values(s1));
    EXPECT_EQ(build_problem(s).guess, guess);
    if (k.key == "description") {  // never inherited
      EXPECT_EQ(s.description, "");
      EXPECT_TRUE(s.inherited_keys.empty());
      continue;
    }
    EXPECT_EQ(s.inherited_keys, std::vector<std::string>{k.path()});
    const std::string d = describe(s);
    EXPECT_NE(d.find("base: S1 (builtin:S1); 1 value(s) inherited from it"), std::string::npos)
        << d;
    EXPECT_NE(d.find(" " + k.path() + "\n"), std::string::npos) << d;
    ++taken;
  }
  EXPECT_GE(taken, 40u);
}

// S2 with a heavier glider, one Allen thermal instead of S2's thermal and gradient, the bank bound
// in radians and a constant bank guess instead of S2's sine.
constexpr const char* kOverS2 = R"(
base = "S2"
id = "S2-variant"

[glider]
mass_kg = 2.0

[[wind.components]]
type = "allen_thermal"
x_center_m = 5.0
y_center_m = 0.0
peak_mps = 2.0
outer_radius_m = 50.0
k1 = 1.93
k2 = 2.63
k3 = -0.015
k4 = -0.050
environmental_sink_mps = -0.10
downdraft = false

[bounds]
bank_max_rad = 2.0

[closed_cycle.guess.phi]
value_deg = 10.0
)";

TEST(Scenario, BaseMergesTablesKeyByKeyAndReplacesValuesAndArraysWhole) {
  const Scenario s2 = load_scenario("S2");
  const Scenario s = parse_scenario(kOverS2, "over_s2.toml");
  EXPECT_EQ(s.id, "S2-variant");
  EXPECT_EQ(s.base, "S2");
  EXPECT_EQ(s.kind, ScenarioKind::kClosedCycle);
  EXPECT_EQ(s.description, "");
  // [glider]: key by key.
  EXPECT_EQ(s.glider.mass_kg, 2.0);
  EXPECT_EQ(s.glider.wing_area_m2, s2.glider.wing_area_m2);
  EXPECT_EQ(s.glider.cd0, s2.glider.cd0);
  // [[wind.components]]: the file's array replaces S2's two components.
  ASSERT_EQ(s.wind.components().size(), 1u);
  const AllenThermal& a = std::get<AllenThermal>(s.wind.components()[0]);
  EXPECT_EQ(a.x_center_m, 5.0);
  EXPECT_EQ(a.peak_mps, 2.0);
  EXPECT_EQ(s.smoothing_m, s2.smoothing_m);
  // bank_max_rad replaces S2's bank_max_deg; the other bounds are S2's.
  EXPECT_EQ(s.control_bounds.upper(kPhi), 2.0);
  EXPECT_EQ(s.control_bounds.lower(kPhi), -2.0);
  EXPECT_EQ(s.control_bounds.upper(kCL), s2.control_bounds.upper(kCL));
  EXPECT_EQ(s.control_rate_bounds.upper(kPhi), s2.control_rate_bounds.upper(kPhi));
  // The guess: the phi table (value form) replaces S2's sine form; CL, x0 and tf are S2's.
  const ControlParameterization cp(s.closed_cycle.channels, s.control_bounds,
                                   s.control_rate_bounds);
  for (int j = 0; j < 15; ++j) {
    EXPECT_NEAR(s.closed_cycle.guess_theta(2 * j), 10.0 * kDeg, 1e-15) << j;
    EXPECT_EQ(s.closed_cycle.guess_theta(2 * j + 1), 0.0) << j;
  }
  const int cl = cp.offset(kCL);
  EXPECT_EQ(s.closed_cycle.guess_theta.tail(s.closed_cycle.guess_theta.size() - cl),
            s2.closed_cycle.guess_theta.tail(s2.closed_cycle.guess_theta.size() - cl));
  EXPECT_EQ(s.closed_cycle.guess_x0, s2.closed_cycle.guess_x0);
  EXPECT_EQ(s.closed_cycle.guess_tf_s, s2.closed_cycle.guess_tf_s);

  const std::vector<std::string>& in = s.inherited_keys;
  const auto inherited = [&in](const std::string& k) {
    return std::find(in.begin(), in.end(), k) != in.end();
  };
  for (const char* k : {"kind", "glider.wing_area_m2", "glider.cd0", "wind.smoothing_m",
                        "bounds.bank_rate_max_deg_s", "bounds.cl_max", "closed_cycle.steps",
                        "closed_cycle.guess.CL.value", "closed_cycle.guess.tf_s",
                        "closed_cycle.controls.phi.segments"}) {
    EXPECT_TRUE(inherited(k)) << k;
  }
  for (const char* k : {"id", "description", "glider.mass_kg", "wind.components",
                        "bounds.bank_max_deg", "bounds.bank_max_rad",
                        "closed_cycle.guess.phi.value_deg", "closed_cycle.guess.phi.amplitude_deg",
                        "closed_cycle.guess.phi.mean_deg", "closed_cycle.guess.phi.cycles"}) {
    EXPECT_FALSE(inherited(k)) << k;
  }
  // In the base file's order.
  EXPECT_EQ(in.front(), "kind");
  EXPECT_EQ(in.back(), "closed_cycle.guess.CL.value");

  // The glider and wind differ from S2's but the guess is S2's: the user is told.
  EXPECT_NE(s.guess_note.find("S2's"), std::string::npos) << s.guess_note;
  EXPECT_NE(s.guess_note.find("glider and wind"), std::string::npos) << s.guess_note;
  const std::string d = describe(s);
  EXPECT_NE(d.find("base: S2 (builtin:S2)"), std::string::npos) << d;
  EXPECT_NE(d.find("glider.wing_area_m2"), std::string::npos) << d;
  EXPECT_EQ(d.find("glider.mass_kg"), std::string::npos) << d;
  EXPECT_NE(d.find("  note: " + s.guess_note + "\n"), std::string::npos) << d;
  EXPECT_NE(d.find("description: (none)"), std::string::npos) << d;
}

std::string load_error(const std::string& text) {
  try {
    parse_scenario(text, "x.toml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(loaded)";
}

TEST(Scenario, BaseMustBeABuiltinOfTheSameKind) {
  EXPECT_EQ(load_error("base = \"S9\"\nid = \"x\"\n"),
            "x.toml: base: must be a builtin scenario id (S1, S2, M1, M2, M3), got \"S9\"");
  EXPECT_EQ(load_error("base = \"s1\"\nid = \"x\"\n"),
            "x.toml: base: must be a builtin scenario id (S1, S2, M1, M2, M3), got \"s1\"");
  EXPECT_EQ(load_error("base = \"problems/scenarios/S1.toml\"\nid = \"x\"\n"),
            "x.toml: base: must be a builtin scenario id (S1, S2, M1, M2, M3), got "
            "\"problems/scenarios/S1.toml\"");
  EXPECT_EQ(load_error("base = 1\nid = \"x\"\n"), "x.toml: base: must be a string, got 1");
  EXPECT_EQ(load_error("base = \"M1\"\nid = \"x\"\nkind = \"closed_cycle\"\n"),
            "x.toml: kind: must match base M1's kind \"receding_horizon\", got \"closed_cycle\"");
  EXPECT_EQ(load_error("base = \"S2\"\nid = \"x\"\nkind = \"receding_horizon\"\n"),
            "x.toml: kind: must match base S2's kind \"closed_cycle\", got \"receding_horizon\"");
  // id is the file's own.
  EXPECT_EQ(load_error("base = \"S1\"\n"), "x.toml: id: missing required key (a string)");
  // Unknown keys stay errors, base or not.
  EXPECT_EQ(load_error("base = \"S1\"\nid = \"x\"\n[glider]\nwingspan = 1.0\n"),
            "x.toml: glider.wingspan: unknown key, got 1.0");
  EXPECT_EQ(load_error("base = \"M1\"\nid = \"x\"\n[closed_cycle]\nsteps = 10\n"),
            "x.toml: closed_cycle: not allowed with kind = \"receding_horizon\", got a table");
  // With a base of the same kind, kind may be stated or left to the base.
  EXPECT_EQ(parse_scenario("base = \"M2\"\nid = \"x\"\nkind = \"receding_horizon\"\n", "x.toml")
                .receding_horizon.horizon_s,
            10.0);
  EXPECT_EQ(parse_scenario("base = \"M3\"\nid = \"x\"\n", "x.toml").wind.components().size(), 2u);
}

TEST(Scenario, AnErrorInAValueFromTheBaseSaysSo) {
  // A tighter CL bound leaves S1's guess (CL = 1) outside it.
  EXPECT_EQ(load_error("base = \"S1\"\nid = \"x\"\n[bounds]\ncl_max = 0.8\n"),
            "x.toml: closed_cycle.guess.CL: CL[0] must be within [-0.2, 0.8] (SI), got 1 (from "
            "base S1)");
  EXPECT_EQ(load_error("base = \"S1\"\nid = \"x\"\n[closed_cycle]\ntf_max_s = 10.0\n"),
            "x.toml: closed_cycle.guess.tf_s: must be within its bounds [2, 10], got 15.4948 "
            "(from base S1)");
  // A stated value: no such note.
  EXPECT_EQ(load_error("base = \"S1\"\nid = \"x\"\n[glider]\nmass_kg = -1\n"),
            "x.toml: glider.mass_kg: must be > 0, got -1");
  // Switching a control's kind keeps the base's other keys of that table, which the message names.
  EXPECT_EQ(load_error("base = \"S2\"\nid = \"x\"\n[closed_cycle.controls.CL]\nkind = "
                       "\"constant\"\n"),
            "x.toml: closed_cycle.controls.CL.segments: must be 1 (or absent) for a constant "
            "control, got 10 (from base S2)");
}

TEST(Scenario, GuessNoteWhenTheGliderOrWindChangesUnderAnInheritedGuess) {
  const std::string heavy = "base = \"S1\"\nid = \"S1-heavy\"\n[glider]\nmass_kg = 2.5\n";
  const Scenario h = parse_scenario(heavy, "heavy.toml");
  EXPECT_NE(h.guess_note.find("not re-trimmed for this scenario's glider "), std::string::npos)
      << h.guess_note;
  EXPECT_EQ(h.guess_note.find('\n'), std::string::npos);
  const Scenario w =
      parse_scenario("base = \"S1\"\nid = \"x\"\n[wind]\nsmoothing_m = 0.5\n", "w.toml");
  EXPECT_NE(w.guess_note.find("scenario's wind "), std::string::npos) << w.guess_note;
  // The whole guess stated: the file's own guess, no note.
  const std::string text = builtin_scenario_text("S1");
  const std::string guess = text.substr(text.find("[closed_cycle.guess]"));
  EXPECT_EQ(parse_scenario(heavy + guess, "heavy.toml").guess_note, "");
  // Bounds only, or the same glider value restated: no note.
  EXPECT_EQ(parse_scenario("base = \"S1\"\nid = \"x\"\n[bounds]\nairspeed_max_mps = 25.0\n", "b")
                .guess_note,
            "");
  EXPECT_EQ(parse_scenario("base = \"S1\"\nid = \"x\"\n[glider]\nmass_kg = 1.55\n", "b").guess_note,
            "");
  // A receding horizon's guess is a constant control: no note.
  EXPECT_EQ(parse_scenario("base = \"M1\"\nid = \"x\"\n[glider]\nmass_kg = 2.5\n", "m").guess_note,
            "");
}

TEST(Scenario, AllenDowndraftKeysGoWithDowndraftOnly) {
  std::string text = builtin_scenario_text("S1");
  const std::string off = "downdraft = false";
  const std::size_t at = text.find(off);
  ASSERT_NE(at, std::string::npos);
  std::string stray = text;
  stray.replace(at, off.size(), "downdraft = false\nthermal_height_m = 500.0");
  EXPECT_EQ(load_error(stray),
            "x.toml: wind.components[0].thermal_height_m: applies only with downdraft = true");
  std::string on = text;
  on.replace(at, off.size(), "downdraft = true");
  EXPECT_NE(load_error(on).find("x.toml: wind.components[0].thermal_height_m: missing required "
                                "key"),
            std::string::npos)
      << load_error(on);
  on.replace(at, std::string("downdraft = true").size(),
             "downdraft = true\nthermal_height_m = 500.0\ndowndraft_inner_ratio = 0.36");
  const Scenario s = parse_scenario(on, "x.toml");
  const AllenThermal& a = std::get<AllenThermal>(s.wind.components()[0]);
  EXPECT_TRUE(a.downdraft);
  EXPECT_EQ(a.thermal_height_m, 500.0);
  EXPECT_EQ(a.downdraft_inner_ratio, 0.36);
}

}  // namespace
}  // namespace updraft
