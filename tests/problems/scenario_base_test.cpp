// Scenario files' strictness and bases: every key of S1.toml is required without a base and taken
// from the base with one; bases merge key by key, must be builtins of the same kind, and their
// errors and guess notes say where a value came from.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "updraft/problems/scenario.hpp"

namespace updraft {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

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
