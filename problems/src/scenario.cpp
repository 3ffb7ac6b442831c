// Scenario files: strict loader, description and problem builder.
//
// File format (TOML). SI units; angles in radians in keys ending _rad / _rad_s, or in degrees in
// the same keys ending _deg / _deg_s (give one, never both). Unknown keys are errors at every
// level.
//
// Strictness. A file states every physical and numerical key listed below, or names its base:
//   base = "S1"                    a builtin id (S1, S2, M1, M2, M3) whose kind matches the file's
// and states only the keys it changes. Without a base, a missing key is an error
// "<file>: <path>.<key>: missing required key ...". The only keys that are not physical or
// numerical, and so never required, are `description` and `base`; besides them, a few keys apply
// only to one choice of another key and are refused (or, where noted, may only repeat the choice's
// value) outside it: `segments` of a constant control (1), `periodic` of a non-Hermite control
// (false), an Allen thermal's `thermal_height_m` and `downdraft_inner_ratio` (downdraft = true
// only), and the guess forms of [closed_cycle.guess.phi] / [closed_cycle.guess.CL] (one form).
//
// Base merge (at the TOML level, before validation): the base's tables take the file's keys key
// by key; a value or an array (e.g. [[wind.components]], rate_weight) replaces the base's whole;
// an angle stated in one unit replaces the base's key in the other (bank_max_rad over
// bank_max_deg); a guess channel table [closed_cycle.guess.phi] or [closed_cycle.guess.CL] that
// states any key replaces the base's whole (its form is the file's). `id` is always the file's own
// and `description` is never inherited (empty if absent); `kind` may be left to the base. Errors in
// a value taken from the base end in "(from base S1)". Scenario::base and
// Scenario::inherited_keys record the base and the key paths taken from it; `updraft show`
// lists them.
//
// The guess with a base. A closed cycle whose file changes the base's [glider] or [wind] but takes
// (any of) [closed_cycle.guess] from the base keeps the base's guess as it is: it is not re-trimmed
// (the builtin guesses are trims for their own glider and still air, or manoeuvres that do not
// close anyway; a general re-trim would be an optimization of its own). Scenario::guess_note then
// says so: `show` prints it, `simulate` and `solve` (default guess) print it on stderr. State
// [closed_cycle.guess] to give a guess for the changed glider or wind.
//
//   id = "S1"                      string of [A-Za-z0-9_-]
//   kind = "closed_cycle"          or "receding_horizon"
//   description = "..."            optional, one line
//   [glider]                       Table 2-7: mass_kg, wing_area_m2, cd0, lift_to_drag_max,
//                                  air_density_kgpm3, gravity_mps2 (all > 0)
//   [wind]
//     smoothing_m                   >= 0, applied to every component (0 = exact model)
//     [[wind.components]]           array of tables (may be empty: still air)
//       type = "allen_thermal":  x_center_m, y_center_m, peak_mps, outer_radius_m, k1, k2, k3, k4,
//                                environmental_sink_mps, downdraft (bool); with downdraft = true
//                                also thermal_height_m, downdraft_inner_ratio      (Table 2-8)
//       type = "cosine_thermal": x_center_m, y_center_m, radius_m, strength_mps,
//                                surrounding_sink_mps, ellipticity, decay,
//                                decay_form ("distance_squared" | "distance")     (Table 3-6)
//       type = "wind_gradient":  h_min_m, h_max_m, w_min_mps, w_max_mps, shape, direction_{rad,deg}
//                                                                                  (Table 2-11)
//       type = "uniform_wind":   speed_mps, direction_{rad,deg}
//     (thermal radii outer_radius_m and radius_m are >= 1 m: kMinThermalRadiusM, wind.hpp)
//   [bounds]                       bank_max_{rad,deg}, bank_rate_max_{rad_s,deg_s}, cl_min, cl_max,
//                                  cl_rate_max_per_s, airspeed_min_mps, airspeed_max_mps
//   [closed_cycle]                 kind = closed_cycle only
//     heading_change_{rad,deg}, objective ("altitude_gain" | "climb_rate"), steps (integer in
//     1..kMaxSteps), tf_min_s, tf_max_s
//     [closed_cycle.initial]        x0_m, h0_m (fixed), y0_min_m, y0_max_m, V0_min_mps,
//       V0_max_mps, gamma0_min_{rad,deg}, gamma0_max_*, psi0_min_*, psi0_max_*
//     [closed_cycle.controls.phi], [closed_cycle.controls.CL]
//       kind "constant" | "piecewise_constant" | "cubic_hermite"; segments (integer in
//       1..kMaxControlSegments; for a constant control absent or 1); periodic (bool; stated for
//       cubic_hermite, absent or false otherwise)
//     [closed_cycle.guess]          y0_m, V0_mps, gamma0_{rad,deg}, psi0_{rad,deg}, tf_s
//     [closed_cycle.guess.phi], [closed_cycle.guess.CL]   exactly one form:
//       value                        constant (Hermite rates 0)
//       amplitude, mean, cycles (integer >= 1): u = mean + amplitude sin(2 pi cycles t/tf),
//                                    Hermite rates amplitude (2 pi cycles / tf) cos(.)
//       values, rates                one value per parameter node (Hermite: per node, rates
//                                    required; piecewise constant: per segment; constant: one)
//       phi keys carry _rad/_deg (rates _rad_s/_deg_s); CL keys are plain, rates are rates_per_s.
//   [receding_horizon]             kind = receding_horizon only
//     horizon_s, update_interval_s, steps (= horizon / update interval), duration_s,
//     model_wind_smoothing_m (>= 0; the controller's model only, must fit every wind component)
//     [receding_horizon.start]      x_m, y_m, h_m, V_mps, gamma_{rad,deg}, psi_{rad,deg}
//     [receding_horizon.cost]       potential_weight, kinetic_weight, core_distance_weight_per_m2,
//       rate_weight [phi, CL], barrier_weight (all >= 0), rate_barrier_weight (> 0; holds
//       [bounds]' bank and CL rate bounds on every control step of the controller's plans)
//     [receding_horizon.guess]      phi_{rad,deg}, CL (constant controls)
//
// The file is read here (TOML syntax, the base merge, the top-level keys); its sections are
// validated in scenario_sections.cpp, the builtins and files are loaded in scenario_builtin.cpp,
// described in scenario_describe.cpp and turned into an Ocp in scenario_problem.cpp.

#include "updraft/problems/scenario.hpp"

#include <algorithm>
#include <cctype>
#include <string>

#include "scenario_sections.hpp"

namespace updraft {

using scenario_detail::parse_bounds;
using scenario_detail::parse_closed_cycle;
using scenario_detail::parse_glider;
using scenario_detail::parse_receding_horizon;
using scenario_detail::parse_wind;
using scenario_detail::quote_text;
using scenario_detail::TableReader;

std::string to_string(ScenarioKind kind) {
  return kind == ScenarioKind::kClosedCycle ? "closed_cycle" : "receding_horizon";
}

std::string to_string(CycleObjective objective) {
  return objective == CycleObjective::kClimbRate ? "climb_rate" : "altitude_gain";
}

namespace {

bool valid_id(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

toml::table parse_toml(const std::string& toml_text, const std::string& source_name) {
  try {
    return toml::parse(toml_text, source_name);
  } catch (const toml::parse_error& e) {
    std::string d(e.description());
    for (char& c : d) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    throw ScenarioError(source_name + ":" + std::to_string(e.source().begin.line) + ":" +
                        std::to_string(e.source().begin.column) + ": TOML syntax error: " + d);
  }
}

bool same_table(const toml::table& a, const toml::table& b, const char* key) {
  const toml::table* ta = a[key].as_table();
  const toml::table* tb = b[key].as_table();
  return ta && tb ? *ta == *tb : ta == tb;
}

}  // namespace

Scenario parse_scenario(const std::string& toml_text, const std::string& source_name) {
  const toml::table root = parse_toml(toml_text, source_name);
  Scenario s;
  s.source = source_name;
  scenario_detail::ReaderContext context{source_name, "", {}, {}};
  const toml::table* doc = &root;
  toml::table merged;
  std::string base_kind;
  if (root.contains("base")) {
    // `base = "S1"`: the file's keys over the builtin's (its id and description excepted).
    TableReader file(root, "", &context);
    s.base = file.required_string("base");
    const std::vector<std::string> ids = builtin_scenario_ids();
    if (std::find(ids.begin(), ids.end(), s.base) == ids.end()) {
      std::string list;
      for (const std::string& id : ids) list += (list.empty() ? "" : ", ") + id;
      file.fail("base", "must be a builtin scenario id (" + list + ")", quote_text(s.base));
    }
    toml::table base_root = parse_toml(builtin_scenario_text(s.base), "builtin:" + s.base);
    base_root.erase("id");
    base_root.erase("description");
    base_kind = base_root["kind"].value_or(std::string());
    toml::table over = root;
    over.erase("base");
    merged = scenario_detail::merge_over_base(base_root, over, &s.inherited_keys, &context.stated);
    context.base = s.base;
    context.inherited.insert(s.inherited_keys.begin(), s.inherited_keys.end());
    doc = &merged;

    // A closed cycle whose glider or wind differs from the base's but whose guess is (partly) the
    // base's: the guess was made for the base and may not suit this scenario.
    const bool glider_changed = !same_table(merged, base_root, "glider");
    const bool wind_changed = !same_table(merged, base_root, "wind");
    const bool guess_inherited =
        std::any_of(s.inherited_keys.begin(), s.inherited_keys.end(),
                    [](const std::string& k) { return k.rfind("closed_cycle.guess", 0) == 0; });
    if (base_kind == "closed_cycle" && (glider_changed || wind_changed) && guess_inherited) {
      const std::string what = glider_changed && wind_changed ? "glider and wind"
                               : glider_changed               ? "glider"
                                                              : "wind";
      s.guess_note = "the initial guess is " + s.base + "'s, made for " + s.base +
                     "'s glider and wind, not re-trimmed for this scenario's " + what +
                     " (state [closed_cycle.guess] to give one)";
    }
  }
  TableReader top(*doc, "", &context);
  s.id = top.required_string("id");
  if (!valid_id(s.id)) top.fail("id", "must be 1-64 characters of [A-Za-z0-9_-]", quote_text(s.id));
  const std::string kind = top.required_string("kind");
  if (!s.base.empty() && kind != base_kind) {
    top.fail("kind", "must match base " + s.base + "'s kind " + quote_text(base_kind),
             quote_text(kind));
  }
  if (kind == "closed_cycle") {
    s.kind = ScenarioKind::kClosedCycle;
  } else if (kind == "receding_horizon") {
    s.kind = ScenarioKind::kRecedingHorizon;
  } else {
    top.fail("kind", "must be \"closed_cycle\" or \"receding_horizon\"", quote_text(kind));
  }
  s.description = top.string("description").value_or("");
  s.glider = parse_glider(top.required_table("glider"));
  parse_wind(top.required_table("wind"), s);
  parse_bounds(top.required_table("bounds"), s);
  if (s.kind == ScenarioKind::kClosedCycle) {
    if (top.has("receding_horizon")) {
      top.fail("receding_horizon", "not allowed with kind = \"closed_cycle\"", "a table");
    }
    parse_closed_cycle(top.required_table("closed_cycle"), s);
  } else {
    if (top.has("closed_cycle")) {
      top.fail("closed_cycle", "not allowed with kind = \"receding_horizon\"", "a table");
    }
    parse_receding_horizon(top.required_table("receding_horizon"), s);
  }
  top.finish();
  return s;
}

}  // namespace updraft
