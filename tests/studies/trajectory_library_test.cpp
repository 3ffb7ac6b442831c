// The trajectory library on small synthetic libraries (hand-made cases and files, no solver):
// nearest cases by scaled distance (ties, k), inverse-distance weights, the blend in normalized
// time, resampling, the guesses on a scenario's transcription, load_library's validation and the
// warm-started sweep's schedule.

#include "updraft/studies/trajectory_library.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft::studies {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

// A case of a tiny transcription: 2 states (x, h), one periodic Hermite control on 2 segments
// (2 nodes: value, rate, value, rate), decision v = [h0, theta (4), tf], 4 steps.
LibraryCase tiny_case(const std::string& id, std::vector<double> params, double tf, double scale) {
  LibraryCase c;
  c.id = id;
  c.file = id + ".json";
  c.parameters = std::move(params);
  c.gain_m = 10.0 * scale;
  c.tf_s = tf;
  c.steps = 4;
  c.controls = {{"phi", ControlKind::kCubicHermite, 2, true}};
  c.decision_names = {"h0", "phi.value[0]", "phi.rate[0]", "phi.value[1]", "phi.rate[1]", "tf"};
  c.decision.resize(6);
  c.decision << 50.0 * scale, 0.2 * scale, 0.1 * scale, 0.4 * scale, -0.1 * scale, tf;
  c.theta_offset = 1;
  c.num_theta = 4;
  c.x0.resize(2);
  c.x0 << 0.0, 50.0 * scale;
  c.p.resize(0);
  c.state_names = {"x", "h"};
  c.tau.resize(5);
  c.tau << 0.0, 0.25, 0.5, 0.75, 1.0;
  c.states.resize(5, 2);
  c.control_values.resize(5, 1);
  for (int k = 0; k < 5; ++k) {
    c.states(k, 0) = scale * c.tau[k];
    c.states(k, 1) = 50.0 * scale + 10.0 * scale * c.tau[k];
    c.control_values(k, 0) = scale * c.tau[k] * c.tau[k];
  }
  return c;
}

TrajectoryLibrary tiny_library(const std::vector<std::vector<double>>& points,
                               std::vector<double> scales) {
  TrajectoryLibrary lib;
  lib.dir = "synthetic";
  lib.base = "S1";
  lib.solver = "hybrid+sqp";
  lib.parameter_names = {"wind.0.peak_mps", "wind.0.outer_radius_m"};
  lib.scales = std::move(scales);
  for (std::size_t i = 0; i < points.size(); ++i) {
    lib.cases.push_back(tiny_case("c000" + std::to_string(i), points[i], 10.0 + i, 1.0 + i));
  }
  return lib;
}

std::vector<std::string> ids(const TrajectoryLibrary& lib, const std::vector<Neighbour>& n) {
  std::vector<std::string> s;
  for (const Neighbour& x : n) s.push_back(lib.cases[x.index].id);
  return s;
}

TEST(TrajectoryLibrary, NearestCasesByScaledDistanceWithTiesInCaseOrder) {
  // Scales 1 and 10: a step of 5 in the second parameter counts as 0.5.
  const TrajectoryLibrary lib =
      tiny_library({{0.0, 0.0}, {1.0, 0.0}, {0.0, 5.0}, {2.0, 20.0}}, {1.0, 10.0});
  const std::vector<Neighbour> two = nearest_cases(lib, {0.5, 0.0}, 2);
  EXPECT_EQ(ids(lib, two), (std::vector<std::string>{"c0000", "c0001"}));  // tie at 0.5
  EXPECT_DOUBLE_EQ(two[0].distance, 0.5);
  EXPECT_DOUBLE_EQ(two[1].distance, 0.5);
  const std::vector<Neighbour> all = nearest_cases(lib, {0.5, 0.0}, 10);  // k > cases: all of them
  ASSERT_EQ(all.size(), 4u);
  EXPECT_EQ(ids(lib, all), (std::vector<std::string>{"c0000", "c0001", "c0002", "c0003"}));
  EXPECT_NEAR(all[2].distance, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(all[3].distance, 2.5, 1e-15);
  // Unscaled, the third case would be far; scaled, it is the nearest to (0, 4).
  EXPECT_EQ(ids(lib, nearest_cases(lib, {0.0, 4.0}, 1)), (std::vector<std::string>{"c0002"}));
  // The tie goes to the case listed first: reversed library, reversed answer.
  TrajectoryLibrary reversed = lib;
  std::swap(reversed.cases[0], reversed.cases[1]);
  EXPECT_EQ(ids(reversed, nearest_cases(reversed, {0.5, 0.0}, 2)),
            (std::vector<std::string>{"c0001", "c0000"}));
  EXPECT_THROW(nearest_cases(lib, {0.5, 0.0}, 0), LibraryError);
  EXPECT_THROW(nearest_cases(lib, {0.5}, 2), LibraryError);
  EXPECT_THROW(nearest_cases(lib, {NAN, 0.0}, 2), LibraryError);
  TrajectoryLibrary empty = lib;
  empty.cases.clear();
  EXPECT_THROW(nearest_cases(empty, {0.5, 0.0}, 2), LibraryError);
}

TEST(TrajectoryLibrary, InverseDistanceWeightsAreExactAtACase) {
  EXPECT_EQ(interpolation_weights({{0, 0.3}, {1, 0.0}, {2, 0.0}}),
            (std::vector<double>{0.0, 1.0, 0.0}));
  const std::vector<double> w = interpolation_weights({{0, 1.0}, {1, 2.0}});
  EXPECT_NEAR(w[0], 0.8, 1e-15);  // 1 / (1 + 1/4)
  EXPECT_NEAR(w[1], 0.2, 1e-15);
  const std::vector<double> w1 = interpolation_weights({{0, 1.0}, {1, 3.0}}, 1.0);
  EXPECT_NEAR(w1[0], 0.75, 1e-15);
}

TEST(TrajectoryLibrary, BlendIsTheCaseAtWeightOneAndLinearBetweenTwo) {
  const LibraryCase a = tiny_case("a", {1.0, 40.0}, 10.0, 1.0);
  const LibraryCase b = tiny_case("b", {2.0, 50.0}, 20.0, 3.0);
  const LibraryCase same = blend_cases({&a, &b}, {1.0, 0.0});
  EXPECT_EQ(same.decision, a.decision);
  EXPECT_EQ(same.states, a.states);
  EXPECT_EQ(same.tf_s, a.tf_s);
  const LibraryCase m = blend_cases({&a, &b}, {0.25, 0.75});
  EXPECT_EQ(m.id, "blend");
  EXPECT_DOUBLE_EQ(m.parameters[0], 1.75);
  EXPECT_DOUBLE_EQ(m.parameters[1], 47.5);
  EXPECT_DOUBLE_EQ(m.tf_s, 17.5);
  EXPECT_DOUBLE_EQ(m.decision[5], 17.5);                        // tf
  EXPECT_DOUBLE_EQ(m.decision[0], 0.25 * 50.0 + 0.75 * 150.0);  // h0
  EXPECT_DOUBLE_EQ(m.decision[1], 0.25 * 0.2 + 0.75 * 0.6);     // a node value
  // A rate (per second) blends as du/dtau = rate * tf, back by the blended tf.
  EXPECT_NEAR(m.decision[2], (0.25 * 0.1 * 10.0 + 0.75 * 0.3 * 20.0) / 17.5, 1e-15);
  EXPECT_NEAR(m.decision[4], (0.25 * -0.1 * 10.0 + 0.75 * -0.3 * 20.0) / 17.5, 1e-15);
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(m.states(k, 1), 0.25 * a.states(k, 1) + 0.75 * b.states(k, 1), 1e-12);
    EXPECT_NEAR(m.control_values(k, 0),
                0.25 * a.control_values(k, 0) + 0.75 * b.control_values(k, 0), 1e-15);
  }
  // A case on another tau grid is resampled onto the first case's in normalized time.
  LibraryCase fine = tiny_case("fine", {2.0, 50.0}, 20.0, 3.0);
  fine.tau.resize(9);
  fine.states.resize(9, 2);
  fine.control_values.resize(9, 1);
  for (int k = 0; k < 9; ++k) {
    fine.tau[k] = k / 8.0;
    fine.states(k, 0) = 3.0 * fine.tau[k];
    fine.states(k, 1) = 150.0 + 30.0 * fine.tau[k];
    fine.control_values(k, 0) = 0.0;
  }
  const LibraryCase mf = blend_cases({&a, &fine}, {0.5, 0.5});
  ASSERT_EQ(mf.states.rows(), 5);
  for (int k = 0; k < 5; ++k)
    EXPECT_NEAR(mf.states(k, 1), 0.5 * a.states(k, 1) + 0.5 * (150.0 + 30.0 * a.tau[k]), 1e-12);
  EXPECT_THROW(blend_cases({&a}, {0.5, 0.5}), LibraryError);
}

TEST(TrajectoryLibrary, ResamplingInNormalizedTimeRoundTrips) {
  Vector coarse(5), values(5), fine(17);
  for (int k = 0; k < 5; ++k) {
    coarse[k] = k / 4.0;
    values[k] = std::sin(3.0 * coarse[k]) + coarse[k];
  }
  for (int k = 0; k < 17; ++k) fine[k] = k / 16.0;
  const Vector up = resample(coarse, values, fine);
  const Vector back = resample(fine, up, coarse);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(back[k], values[k], 1e-15);
  // Linear in between the nodes, the end values outside.
  EXPECT_NEAR(up[2], 0.5 * (values[0] + values[1]), 1e-15);
  Vector outside(2);
  outside << -0.5, 1.5;
  const Vector ends = resample(coarse, values, outside);
  EXPECT_EQ(ends[0], values[0]);
  EXPECT_EQ(ends[1], values[4]);
}

// A candidate's analysis as choose_candidate and rank_candidates read it: feasibility, altitude
// gain (m) and largest closure ratio.
CycleAnalysis analysis(bool feasible, double gain, double ratio) {
  CycleAnalysis a;
  a.feasible = feasible;
  a.altitude_gain_m = gain;
  a.max_closure_ratio = ratio;
  return a;
}

TEST(TrajectoryLibrary, ChoosesFeasibleByGainElseTheBestGainAmongThoseNearClosure) {
  // None feasible: the closest to closure (1.24) admits ratios up to 12.4; of those the best gain.
  std::vector<CycleAnalysis> c = {analysis(false, 16.3, 62.5), analysis(false, 17.0, 2.97),
                                  analysis(false, 16.98, 2.78), analysis(false, 9.76, 1.24)};
  EXPECT_EQ(choose_candidate(c), 1);
  c[0].max_closure_ratio = 12.0;
  c[0].altitude_gain_m = 17.5;
  EXPECT_EQ(choose_candidate(c), 0);
  // A feasible candidate wins over any infeasible one; among feasible ones the higher gain.
  c[3].feasible = true;
  EXPECT_EQ(choose_candidate(c), 3);
  c[2].feasible = true;
  EXPECT_EQ(choose_candidate(c), 2);
  // Nothing finite: the first.
  EXPECT_EQ(choose_candidate({analysis(false, 1.0, NAN), analysis(false, 2.0, INFINITY)}), 0);
  EXPECT_THROW(choose_candidate({}), LibraryError);
}

TEST(TrajectoryLibrary, RanksCandidatesByChoosingTheBestOfThoseLeft) {
  // Feasible ones by gain first (3, 1), then of the infeasible ones those near closure by gain: of
  // 0 (62.5), 2 (2.78) and 4 (1.24) the smallest ratio 1.24 admits 2 and 4 (4 gains more); then
  // of 0 and 2 the smallest is 2.78, which admits 2 only; 0 last.
  const std::vector<CycleAnalysis> c = {analysis(false, 16.3, 62.5), analysis(true, 17.0, 0.5),
                                        analysis(false, 16.98, 2.78), analysis(true, 18.2, 0.9),
                                        analysis(false, 17.1, 1.24)};
  const std::vector<int> ranking = rank_candidates(c);
  EXPECT_EQ(ranking, (std::vector<int>{3, 1, 4, 2, 0}));
  EXPECT_EQ(ranking.front(), choose_candidate(c));
  // Equal evaluations: the earlier first.
  EXPECT_EQ(rank_candidates({analysis(true, 5.0, 0.1), analysis(true, 5.0, 0.1)}),
            (std::vector<int>{0, 1}));
  EXPECT_THROW(rank_candidates({}), LibraryError);
}

TEST(TrajectoryLibrary, DistancesEqualUpToRoundingAreTies) {
  // 1.6 - 1.55 and 1.65 - 1.6 differ in the last bits; both cases are at 0.25.
  TrajectoryLibrary lib = tiny_library({{1.45, 0.0}, {1.55, 0.0}, {1.65, 0.0}}, {0.2, 1.0});
  EXPECT_EQ(ids(lib, nearest_cases(lib, {1.6, 0.0}, 2)),
            (std::vector<std::string>{"c0001", "c0002"}));
}

// A library case made from a decision vector of S1's problem (what build_library stores).
LibraryCase case_of(const ScenarioProblem& problem, const Vector& v) {
  const SingleShooting ss(problem.ocp, problem.controls, problem.steps);
  LibraryCase c;
  c.id = "s1";
  c.steps = problem.steps;
  for (int k = 0; k < problem.controls.num_controls(); ++k) {
    const ControlChannelSpec& s = problem.controls.channels()[k];
    c.controls.push_back({problem.ocp->info().control_names[k], s.kind, s.segments, s.periodic});
  }
  c.decision_names = ss.layout().names();
  c.decision = v;
  c.theta_offset = ss.layout().theta_offset();
  c.num_theta = ss.layout().num_theta();
  c.x0.resize(problem.ocp->dimensions().nx);
  c.p.resize(problem.ocp->dimensions().np);
  Vector theta(c.num_theta);
  ss.layout().unpack(v, c.x0, theta, c.p, c.tf_s);
  return c;
}

TEST(TrajectoryLibrary, CaseGuessIsExactOnTheSameTranscriptionAndResamplesOnAnother) {
  const Scenario s1 = load_scenario("S1");
  const ScenarioProblem p15 = build_problem(s1);
  const SingleShooting ss15(p15.ocp, p15.controls, p15.steps);
  // A bank history with one sine period over the cycle (15 Hermite nodes).
  Vector v = p15.guess;
  Vector theta = v.segment(ss15.layout().theta_offset(), ss15.layout().num_theta());
  p15.controls.set_sine(0, 0.4, 0.2, 1, 0.3, 15.0, theta);
  v.segment(ss15.layout().theta_offset(), ss15.layout().num_theta()) = theta;
  const LibraryCase c = case_of(p15, v);
  EXPECT_EQ(case_guess(c, p15), v);

  // The same scenario with 30 bank segments and 100 steps: every other node is one of the 15.
  const Scenario s30 = parse_scenario(
      "id = \"s30\"\nbase = \"S1\"\n[closed_cycle]\nsteps = 100\n[closed_cycle.controls.phi]\nkind "
      "= "
      "\"cubic_hermite\"\nsegments = 30\nperiodic = true\n",
      "s30.toml");
  const ScenarioProblem p30 = build_problem(s30);
  const SingleShooting ss30(p30.ocp, p30.controls, p30.steps);
  const Vector g = case_guess(c, p30);
  ASSERT_EQ(g.size(), ss30.num_variables());
  const int o15 = ss15.layout().theta_offset(), o30 = ss30.layout().theta_offset();
  for (int j = 0; j < 15; ++j) {
    EXPECT_NEAR(g[o30 + 4 * j], v[o15 + 2 * j], 1e-12) << "value at node " << j;
    EXPECT_NEAR(g[o30 + 4 * j + 1], v[o15 + 2 * j + 1], 1e-12) << "rate at node " << j;
  }
  // The constant CL, the free initial states and tf carry over.
  EXPECT_NEAR(g[ss30.layout().tf_index()], v[ss15.layout().tf_index()], 1e-15);
  for (int k = 0; k < ss15.layout().theta_offset(); ++k) EXPECT_NEAR(g[k], v[k], 1e-15);
  EXPECT_NEAR(g[o30 + 60], v[o15 + 30], 1e-12);  // CL
  // And back onto 15 segments: the case itself.
  const Vector back = case_guess(case_of(p30, g), p15);
  for (int i = 0; i < v.size(); ++i) EXPECT_NEAR(back[i], v[i], 1e-12) << i;
}

TEST(TrajectoryLibrary, ScenarioParametersReadTheKeysAndNameAMissingOne) {
  Scenario s1 = load_scenario("S1");
  TrajectoryLibrary lib = tiny_library({{1.0, 40.0}}, {1.0, 1.0});
  const std::vector<double> q = scenario_parameters(lib, s1);
  EXPECT_EQ(q, (std::vector<double>{1.55, 41.2}));
  lib.parameter_names[1] = "wind.0.radius_m";  // a cosine thermal's field: not S1's
  try {
    scenario_parameters(lib, s1);
    FAIL() << "no error";
  } catch (const LibraryError& e) {
    EXPECT_EQ(std::string(e.what()),
              "synthetic/index.json: parameters: 'wind.0.radius_m' is not a key of scenario S1 "
              "(unknown field 'radius_m')");
  }
}

// --- files ---

Json case_file(const LibraryCase& c) {
  Json j;
  j["format"] = "updraft-trajectory-library-case";
  j["version"] = 1;
  j["case"] = c.id;
  j["parameters"] = {{"wind.0.peak_mps", c.parameters[0]},
                     {"wind.0.outer_radius_m", c.parameters[1]}};
  j["gain_m"] = c.gain_m;
  j["tf_s"] = c.tf_s;
  j["steps"] = c.steps;
  j["controls"] = Json::array(
      {{{"name", "phi"}, {"kind", "cubic_hermite"}, {"segments", 2}, {"periodic", true}}});
  j["decision"] = {{"names", c.decision_names},
                   {"values", std::vector<double>(c.decision.data(), c.decision.data() + 6)},
                   {"theta_offset", 1},
                   {"num_theta", 4}};
  j["x0"] = {c.x0[0], c.x0[1]};
  j["p"] = Json::array();
  j["state_names"] = c.state_names;
  j["tau"] = std::vector<double>(c.tau.data(), c.tau.data() + 5);
  Json states = Json::array(), controls = Json::array();
  for (int k = 0; k < 5; ++k) {
    states.push_back({c.states(k, 0), c.states(k, 1)});
    controls.push_back({c.control_values(k, 0)});
  }
  j["states"] = states;
  j["control_values"] = controls;
  return j;
}

class LibraryFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("updraft_library_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const TrajectoryLibrary lib = tiny_library({{1.0, 40.0}, {2.0, 45.0}}, {1.0, 5.0});
    index_ = Json::object();
    cases_.clear();
    index_["format"] = "updraft-trajectory-library";
    index_["version"] = 1;
    index_["base"] = "S1";
    index_["solver"] = "hybrid+sqp";
    index_["parameters"] = lib.parameter_names;
    index_["scales"] = lib.scales;
    index_["cases"] = Json::array();
    for (const LibraryCase& c : lib.cases) {
      index_["cases"].push_back({{"case", c.id},
                                 {"parameters", case_file(c)["parameters"]},
                                 {"gain_m", c.gain_m},
                                 {"tf_s", c.tf_s},
                                 {"file", c.file}});
      cases_.push_back(case_file(c));
    }
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  void write() const {
    std::ofstream(dir_ / "index.json") << index_.dump(1);
    for (const Json& c : cases_)
      std::ofstream(dir_ / (c["case"].get<std::string>() + ".json")) << c.dump(1);
  }
  // load_library's message after `change` (written), "" if it loads.
  std::string error_after(const std::function<void(Json&, std::vector<Json>&)>& change) {
    change(index_, cases_);
    write();
    try {
      load_library(dir_.string());
    } catch (const LibraryError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
  Json index_;
  std::vector<Json> cases_;
};

TEST_F(LibraryFiles, AValidLibraryLoadsFromItsFolderOrItsSweepFolder) {
  write();
  const TrajectoryLibrary lib = load_library(dir_.string());
  ASSERT_EQ(lib.cases.size(), 2u);
  EXPECT_EQ(lib.cases[1].id, "c0001");
  EXPECT_EQ(lib.cases[1].parameters, (std::vector<double>{2.0, 45.0}));
  EXPECT_EQ(lib.scales, (std::vector<double>{1.0, 5.0}));
  EXPECT_EQ(lib.cases[1].decision, tiny_case("x", {}, 11.0, 2.0).decision);
  EXPECT_EQ(lib.cases[0].controls[0].kind, ControlKind::kCubicHermite);
  // A sweep folder holding library/.
  const fs::path sweep = dir_ / "sweep";
  fs::create_directories(sweep);
  fs::rename(dir_ / "index.json", dir_ / "i");
  fs::create_directories(sweep / "library");
  fs::rename(dir_ / "i", sweep / "library" / "index.json");
  for (const char* f : {"c0000.json", "c0001.json"}) fs::rename(dir_ / f, sweep / "library" / f);
  EXPECT_EQ(load_library(sweep.string()).cases.size(), 2u);
}

TEST_F(LibraryFiles, ValidationErrorsNameTheFileAndTheField) {
  const std::string idx = (dir_ / "index.json").string();
  const std::string c1 = (dir_ / "c0001.json").string();
  struct Case {
    std::function<void(Json&, std::vector<Json>&)> change;
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](Json& i, auto&) { i["version"] = 2; },
       idx + ": version: 2 is not supported (expected 1)"},
      {[](Json& i, auto&) { i["format"] = "x"; },
       idx + ": format: 'x', expected 'updraft-trajectory-library'"},
      {[](Json& i, auto&) { i["scales"][1] = 0.0; }, idx + ": scales[1]: must be > 0, got 0"},
      {[](Json& i, auto&) { i["scales"] = {1.0}; }, idx + ": scales: has 1 numbers, expected 2"},
      {[](Json& i, auto&) { i["parameters"][1] = "wind.0.peak_mps"; },
       idx + ": parameters[1]: 'wind.0.peak_mps' is listed twice"},
      {[](Json& i, auto&) { i.erase("cases"); }, idx + ": cases: missing"},
      {[](Json& i, auto&) { i["cases"][1]["tf_s"] = -1.0; },
       idx + ": cases[1].tf_s: must be > 0, got -1"},
      {[](Json& i, auto&) { i["cases"][0]["parameters"].erase("wind.0.peak_mps"); },
       idx + ": cases[0].parameters: has 1 values, the library has 2 parameters"},
      {[](Json& i, auto&) { i["cases"][1]["file"] = "../x.json"; },
       idx + ": cases[1].file: '../x.json' is not a file name in the library folder"},
      {[](Json& i, auto&) { i["cases"][1]["file"] = "missing.json"; },
       (dir_ / "missing.json").string() + ": no such file"},
      {[](Json&, std::vector<Json>& c) { c[1]["parameters"]["wind.0.outer_radius_m"] = 46.0; },
       c1 + ": parameters.wind.0.outer_radius_m: is 46, the index says 45"},
      {[](Json&, std::vector<Json>& c) { c[1]["decision"]["values"].erase(0); },
       c1 + ": decision.values: has 5 numbers, expected 6"},
      {[](Json&, std::vector<Json>& c) { c[1]["decision"]["values"][2] = "x"; },
       c1 + ": decision.values[2]: is \"x\", not a number"},
      {[](Json&, std::vector<Json>& c) { c[1]["tau"][2] = 0.1; },
       c1 + ": tau[2]: must increase strictly"},
      {[](Json&, std::vector<Json>& c) { c[1]["states"][4] = {1.0}; },
       c1 + ": states[4]: has 1 numbers, expected 2"},
      {[](Json&, std::vector<Json>& c) { c[1]["controls"][0]["kind"] = "spline"; },
       c1 + ": controls[0].kind: 'spline' is not constant, piecewise_constant or cubic_hermite"},
      {[](Json&, std::vector<Json>& c) { c[1]["decision"]["names"][0] = "y0"; },
       c1 + ": decision.names: differs from c0000.json's (every case of a library shares one "
            "transcription)"},
  };
  for (const Case& c : cases) {
    SetUp();
    EXPECT_EQ(error_after(c.change), c.message);
  }
  SetUp();
  std::ofstream(dir_ / "index.json") << "{ not json";
  try {
    load_library(dir_.string());
    FAIL();
  } catch (const LibraryError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(idx + ": not valid JSON (", 0), 0u) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos);
  }
  EXPECT_THROW(load_library((dir_ / "nowhere").string()), LibraryError);
}

// --- the warm-started sweep's order ---

TEST(WarmStartSchedule, EveryCaseOnceEachWaveNextToTheSolvedSet) {
  std::vector<std::vector<double>> grid;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) grid.push_back({1.0 + 0.1 * i, 35.0 + 2.5 * j});
  }
  const std::vector<double> scales = {0.4, 10.0};
  const WarmStartSchedule s = warm_start_schedule(grid, scales);
  ASSERT_EQ(s.cold.size(), 4u);  // ceil(25 / 8)
  // Farthest-point sampling: the first case, then the opposite corner.
  EXPECT_EQ(s.cold[0], 0);
  EXPECT_EQ(s.cold[1], 24);
  std::set<int> solved(s.cold.begin(), s.cold.end());
  std::size_t total = s.cold.size();
  auto distance = [&](int a, int b) {
    double d = 0.0;
    for (int k = 0; k < 2; ++k) d += std::pow((grid[a][k] - grid[b][k]) / scales[k], 2);
    return std::sqrt(d);
  };
  auto to_solved = [&](int i) {
    double d = INFINITY;
    for (int j : solved) d = std::min(d, distance(i, j));
    return d;
  };
  for (const std::vector<int>& wave : s.waves) {
    ASSERT_FALSE(wave.empty());
    double dmin = INFINITY;
    for (int i = 0; i < 25; ++i) {
      if (!solved.count(i)) dmin = std::min(dmin, to_solved(i));
    }
    for (int i : wave) {
      EXPECT_FALSE(solved.count(i)) << i << " twice";
      EXPECT_LE(to_solved(i), 1.5 * dmin * (1.0 + 1e-9));
    }
    solved.insert(wave.begin(), wave.end());
    total += wave.size();
  }
  EXPECT_EQ(total, 25u);
  EXPECT_EQ(solved.size(), 25u);
  // A cap on the wave size (the number of workers).
  WarmStartScheduleOptions o;
  o.cold_cases = 1;
  o.wave_size = 2;
  const WarmStartSchedule capped = warm_start_schedule(grid, scales, o);
  EXPECT_EQ(capped.cold, (std::vector<int>{0}));
  std::size_t n = 1;
  for (const auto& w : capped.waves) {
    EXPECT_LE(w.size(), 2u);
    n += w.size();
  }
  EXPECT_EQ(n, 25u);
  EXPECT_EQ(capped.waves[0], (std::vector<int>{1, 5}));  // both neighbours of case 0 at 0.25
  o.reach = 0.5;
  EXPECT_THROW(warm_start_schedule(grid, scales, o), LibraryError);
  EXPECT_THROW(warm_start_schedule(grid, {0.4}, {}), LibraryError);
  EXPECT_TRUE(warm_start_schedule({}, scales).cold.empty());
}

}  // namespace
}  // namespace updraft::studies
