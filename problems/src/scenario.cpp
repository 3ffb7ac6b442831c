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

#include "updraft/problems/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <numbers>
#include <sstream>

#include "scenario_toml.hpp"
#include "updraft/core/single_shooting.hpp"

namespace updraft {

using scenario_detail::format_number;
using scenario_detail::TableReader;

std::string to_string(ScenarioKind kind) {
  return kind == ScenarioKind::kClosedCycle ? "closed_cycle" : "receding_horizon";
}

std::string to_string(CycleObjective objective) {
  return objective == CycleObjective::kClimbRate ? "climb_rate" : "altitude_gain";
}

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

std::string quote_text(const std::string& s) { return "\"" + s + "\""; }

// ---------------------------------------------------------------------------------------------
// Checks.

void require_positive(TableReader& t, const std::string& key, double v) {
  if (!(v > 0.0)) t.fail_number(key, "must be > 0", v);
}
void require_non_negative(TableReader& t, const std::string& key, double v) {
  if (!(v >= 0.0)) t.fail_number(key, "must be >= 0", v);
}
// upper must not be below lower.
void require_ordered(TableReader& t, const std::string& upper_key, double upper,
                     const std::string& lower_key, double lower) {
  if (upper < lower) {
    t.fail_number(upper_key, "must be >= " + lower_key + " (" + format_number(lower) + ")", upper);
  }
}
void require_within(TableReader& t, const std::string& key, double v, double lo, double hi) {
  if (!(v >= lo && v <= hi)) {
    t.fail_number(
        key, "must be within its bounds [" + format_number(lo) + ", " + format_number(hi) + "]", v);
  }
}

double required_positive(TableReader& t, const std::string& key) {
  const double v = t.required_number(key);
  require_positive(t, key, v);
  return v;
}

// ---------------------------------------------------------------------------------------------
// Sections.

GliderParameters parse_glider(TableReader t) {
  GliderParameters g;
  g.mass_kg = required_positive(t, "mass_kg");
  g.wing_area_m2 = required_positive(t, "wing_area_m2");
  g.cd0 = required_positive(t, "cd0");
  g.lift_to_drag_max = required_positive(t, "lift_to_drag_max");
  g.air_density_kgpm3 = required_positive(t, "air_density_kgpm3");
  g.gravity_mps2 = required_positive(t, "gravity_mps2");
  t.finish();
  return g;
}

// Rewrites a wind validation message "wind component i (type): field must be X, got v" as a key
// path error.
[[noreturn]] void rethrow_wind_error(TableReader& component, TableReader& wind,
                                     const std::string& type, const std::string& what) {
  std::string rest = what;
  if (rest.rfind(type + ": ", 0) == 0) rest = rest.substr(type.size() + 2);
  const std::size_t must = rest.find(" must be ");
  std::string field = must == std::string::npos ? "" : rest.substr(0, must);
  std::string problem = must == std::string::npos ? rest : rest.substr(must + 1);
  std::string got;
  const std::size_t got_pos = problem.rfind(", got ");
  if (got_pos != std::string::npos) {
    got = problem.substr(got_pos + 6);
    problem = problem.substr(0, got_pos);
  }
  if (field == "smoothing_m") {
    wind.fail("smoothing_m", problem + " for " + component.path(), got);
  }
  component.fail(field, problem, got);
}

template <class C>
void finish_component(C& c, double smoothing, TableReader& t, TableReader& wind) {
  if constexpr (requires { c.smoothing_m; }) c.smoothing_m = smoothing;
  t.finish();
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    rethrow_wind_error(t, wind, C::kTypeName, e.what());
  }
}

WindComponent parse_component(TableReader& t, TableReader& wind, double smoothing) {
  const std::string type = t.required_string("type");
  if (type == AllenThermal::kTypeName) {
    AllenThermal c;
    c.x_center_m = t.required_number("x_center_m");
    c.y_center_m = t.required_number("y_center_m");
    c.peak_mps = required_positive(t, "peak_mps");
    c.outer_radius_m = required_positive(t, "outer_radius_m");
    c.k1 = t.required_number("k1");
    c.k2 = t.required_number("k2");
    c.k3 = t.required_number("k3");
    c.k4 = t.required_number("k4");
    c.environmental_sink_mps = t.required_number("environmental_sink_mps");
    c.downdraft = t.required_boolean("downdraft");
    // The downdraft's shape: stated with downdraft = true, refused without it (it would not act).
    for (const auto& [key, field] :
         {std::pair{"thermal_height_m", &c.thermal_height_m},
          std::pair{"downdraft_inner_ratio", &c.downdraft_inner_ratio}}) {
      if (c.downdraft) {
        *field = t.required_number(key);
      } else if (t.has(key)) {
        t.fail(key, "applies only with downdraft = true", "");
      }
    }
    finish_component(c, smoothing, t, wind);
    return c;
  }
  if (type == CosineThermal::kTypeName) {
    CosineThermal c;
    c.x_center_m = t.required_number("x_center_m");
    c.y_center_m = t.required_number("y_center_m");
    c.radius_m = required_positive(t, "radius_m");
    c.strength_mps = required_positive(t, "strength_mps");
    c.surrounding_sink_mps = t.required_number("surrounding_sink_mps");
    c.ellipticity = required_positive(t, "ellipticity");
    c.decay = t.required_number("decay");
    const std::string form = t.required_string("decay_form");
    if (form == "distance_squared") {
      c.decay_form = CosineDecay::kDistanceSquared;
    } else if (form == "distance") {
      c.decay_form = CosineDecay::kDistance;
    } else {
      t.fail("decay_form", "must be \"distance_squared\" or \"distance\"", quote_text(form));
    }
    finish_component(c, smoothing, t, wind);
    return c;
  }
  if (type == WindGradient::kTypeName) {
    WindGradient c;
    c.h_min_m = t.required_number("h_min_m");
    c.h_max_m = t.required_number("h_max_m");
    c.w_min_mps = t.required_number("w_min_mps");
    c.w_max_mps = t.required_number("w_max_mps");
    c.shape = t.required_number("shape");
    c.direction_rad = t.required_angle("direction");
    finish_component(c, smoothing, t, wind);
    return c;
  }
  if (type == UniformWind::kTypeName) {
    UniformWind c;
    c.speed_mps = t.required_number("speed_mps");
    require_non_negative(t, "speed_mps", c.speed_mps);
    c.direction_rad = t.required_angle("direction");
    finish_component(c, smoothing, t, wind);
    return c;
  }
  t.fail("type",
         "unknown wind type (expected allen_thermal, cosine_thermal, wind_gradient, uniform_wind)",
         quote_text(type));
}

void parse_wind(TableReader wind, Scenario& s) {
  s.smoothing_m = wind.required_number("smoothing_m");
  require_non_negative(wind, "smoothing_m", s.smoothing_m);
  std::optional<std::vector<TableReader>> comps = wind.table_array("components");
  if (!comps) wind.fail("components", "missing required array of tables [[wind.components]]", "");
  std::vector<WindComponent> list;
  for (TableReader& c : *comps) list.push_back(parse_component(c, wind, s.smoothing_m));
  wind.finish();
  s.wind = WindField(std::move(list));
}

void parse_bounds(TableReader t, Scenario& s) {
  std::string key;
  const double bank_max = t.required_angle("bank_max", false, &key);
  require_positive(t, key, bank_max);
  const double bank_rate_max = t.required_angle("bank_rate_max", true, &key);
  require_positive(t, key, bank_rate_max);
  const double cl_min = t.required_number("cl_min");
  const double cl_max = t.required_number("cl_max");
  require_ordered(t, "cl_max", cl_max, "cl_min", cl_min);
  const double cl_rate_max = required_positive(t, "cl_rate_max_per_s");
  s.airspeed_min_mps = required_positive(t, "airspeed_min_mps");
  s.airspeed_max_mps = t.required_number("airspeed_max_mps");
  require_ordered(t, "airspeed_max_mps", s.airspeed_max_mps, "airspeed_min_mps",
                  s.airspeed_min_mps);
  t.finish();
  s.control_bounds.lower = Eigen::Vector2d(-bank_max, cl_min);
  s.control_bounds.upper = Eigen::Vector2d(bank_max, cl_max);
  s.control_rate_bounds.lower = Eigen::Vector2d(-bank_rate_max, -cl_rate_max);
  s.control_rate_bounds.upper = Eigen::Vector2d(bank_rate_max, cl_rate_max);
}

ControlChannelSpec parse_channel(TableReader t) {
  ControlChannelSpec c;
  const std::string kind = t.required_string("kind");
  try {
    c.kind = parse_control_kind(kind);
  } catch (const std::invalid_argument&) {
    t.fail("kind", "must be \"constant\", \"piecewise_constant\" or \"cubic_hermite\"",
           quote_text(kind));
  }
  const std::optional<int> segments = t.integer("segments");
  if (c.kind == ControlKind::kConstant) {
    if (segments && *segments != 1) {
      t.fail("segments", "must be 1 (or absent) for a constant control", std::to_string(*segments));
    }
    c.segments = 1;
  } else {
    if (!segments) t.fail("segments", "missing required key (an integer)", "");
    if (*segments < 1 || *segments > kMaxControlSegments)
      t.fail("segments", "must be in 1.." + std::to_string(kMaxControlSegments),
             std::to_string(*segments));
    c.segments = *segments;
  }
  // Whether the last Hermite node wraps to the first: stated for cubic_hermite (it changes the
  // parameterization); other kinds may only say false.
  const std::optional<bool> periodic = t.boolean("periodic");
  if (c.kind == ControlKind::kCubicHermite) {
    if (!periodic) t.fail("periodic", "missing required key (true or false)", "");
  } else if (periodic && *periodic) {
    t.fail("periodic", "applies to cubic_hermite controls only", "true");
  }
  c.periodic = periodic.value_or(false);
  t.finish();
  return c;
}

// Fills channel c's part of theta from a guess table (see the format at the top).
void parse_channel_guess(TableReader t, const ControlParameterization& cp, int c, bool angular,
                         double tf, Vector& theta) {
  const ControlChannelSpec& ch = cp.channels()[c];
  const int off = cp.offset(c);
  const bool hermite = ch.kind == ControlKind::kCubicHermite;
  const int n_values = ch.kind == ControlKind::kConstant ? 1
                       : hermite ? (ch.periodic ? ch.segments : ch.segments + 1)
                                 : ch.segments;
  auto set = [&](int j, double value, double rate) {
    if (hermite) {
      theta(off + 2 * j) = value;
      theta(off + 2 * j + 1) = rate;
    } else {
      theta(off + j) = value;
    }
  };
  std::string value_key, mean_key, amplitude_key, values_key, rates_key;
  std::optional<double> value, mean, amplitude;
  std::optional<std::vector<double>> values, rates;
  if (angular) {
    value = t.angle("value", false, &value_key);
    mean = t.angle("mean", false, &mean_key);
    amplitude = t.angle("amplitude", false, &amplitude_key);
    values = t.angles("values", false, &values_key);
    rates = t.angles("rates", true, &rates_key);
  } else {
    value_key = "value", mean_key = "mean", amplitude_key = "amplitude", values_key = "values";
    rates_key = "rates_per_s";
    value = t.number("value");
    mean = t.number("mean");
    amplitude = t.number("amplitude");
    values = t.numbers("values");
    rates = t.numbers(rates_key);
  }
  const std::optional<int> cycles = t.integer("cycles");
  const int forms = (value ? 1 : 0) + ((amplitude || mean || cycles) ? 1 : 0) + (values ? 1 : 0);
  if (forms == 0) {
    const std::string value_rad = angular ? "value_rad" : "value";
    t.fail(value_rad,
           "missing required key (" + std::string(angular ? "or value_deg, " : "") +
               "or the form " + amplitude_key + " with " + mean_key + " and cycles, or " +
               values_key + " with " + rates_key + ")",
           "");
  }
  if (forms != 1) {
    t.fail("",
           "give exactly one of " + value_key + ", " + amplitude_key + " (with " + mean_key +
               ", cycles) or " + values_key + " (with " + rates_key + ")",
           std::to_string(forms) + " forms");
  }
  if (rates && !values) t.fail(rates_key, "only goes with " + values_key, "an array");
  if (value) {
    for (int j = 0; j < n_values; ++j) set(j, *value, 0.0);
  } else if (values) {
    if (static_cast<int>(values->size()) != n_values) {
      t.fail(values_key, "must have " + std::to_string(n_values) + " entries",
             std::to_string(values->size()) + " entries");
    }
    if (hermite && !rates) t.fail(rates_key, "missing required key (with " + values_key + ")", "");
    if (!hermite && rates) {
      t.fail(rates_key, "applies to cubic_hermite controls only", "an array");
    }
    if (rates && static_cast<int>(rates->size()) != n_values) {
      t.fail(rates_key, "must have " + std::to_string(n_values) + " entries",
             std::to_string(rates->size()) + " entries");
    }
    for (int j = 0; j < n_values; ++j) set(j, (*values)[j], rates ? (*rates)[j] : 0.0);
  } else {
    if (!amplitude) {
      t.fail(amplitude_key, "missing required key (with " + mean_key + " and cycles)", "");
    }
    if (!mean) {
      t.fail(mean_key, "missing required key (with " + amplitude_key + " and cycles)", "");
    }
    if (!cycles) {
      t.fail("cycles", "missing required key (an integer, with " + amplitude_key + ")", "");
    }
    const int k = *cycles;
    if (k < 1) t.fail("cycles", "must be >= 1", std::to_string(k));
    cp.set_sine(c, *mean, *amplitude, k, 0.0, tf, theta);
  }
  t.finish();
  // Every parameter within the parameterization's bounds.
  const std::vector<std::string> names = cp.parameter_names(glider_control_names());
  const Bounds& b = cp.parameter_bounds();
  const int n = hermite ? 2 * n_values : n_values;
  for (int i = off; i < off + n; ++i) {
    if (!(theta(i) >= b.lower(i) && theta(i) <= b.upper(i))) {
      t.fail("",
             names[i] + " must be within [" + format_number(b.lower(i)) + ", " +
                 format_number(b.upper(i)) + "] (SI)",
             format_number(theta(i)));
    }
  }
}

void parse_closed_cycle(TableReader t, Scenario& s) {
  ClosedCycleSpec& cc = s.closed_cycle;
  cc.heading_change_rad = t.required_angle("heading_change");
  const std::string obj = t.required_string("objective");
  if (obj == "altitude_gain") {
    cc.objective = CycleObjective::kAltitudeGain;
  } else if (obj == "climb_rate") {
    cc.objective = CycleObjective::kClimbRate;
  } else {
    t.fail("objective", "must be \"altitude_gain\" or \"climb_rate\"", quote_text(obj));
  }
  cc.steps = t.required_integer("steps");
  if (cc.steps < 1 || cc.steps > kMaxSteps)
    t.fail("steps", "must be in 1.." + std::to_string(kMaxSteps), std::to_string(cc.steps));
  cc.tf_min_s = required_positive(t, "tf_min_s");
  cc.tf_max_s = t.required_number("tf_max_s");
  require_ordered(t, "tf_max_s", cc.tf_max_s, "tf_min_s", cc.tf_min_s);

  // Initial-state box.
  TableReader in = t.required_table("initial");
  const double x0 = in.required_number("x0_m");
  const double h0 = in.required_number("h0_m");
  const double y_lo = in.required_number("y0_min_m");
  const double y_hi = in.required_number("y0_max_m");
  require_ordered(in, "y0_max_m", y_hi, "y0_min_m", y_lo);
  const double v_lo = required_positive(in, "V0_min_mps");
  const double v_hi = in.required_number("V0_max_mps");
  require_ordered(in, "V0_max_mps", v_hi, "V0_min_mps", v_lo);
  std::string lo_key, hi_key;
  const double g_lo = in.required_angle("gamma0_min", false, &lo_key);
  const double g_hi = in.required_angle("gamma0_max", false, &hi_key);
  require_ordered(in, hi_key, g_hi, lo_key, g_lo);
  const double p_lo = in.required_angle("psi0_min", false, &lo_key);
  const double p_hi = in.required_angle("psi0_max", false, &hi_key);
  require_ordered(in, hi_key, p_hi, lo_key, p_lo);
  in.finish();
  cc.initial_state_bounds.lower.resize(6);
  cc.initial_state_bounds.upper.resize(6);
  cc.initial_state_bounds.lower << x0, y_lo, h0, v_lo, g_lo, p_lo;
  cc.initial_state_bounds.upper << x0, y_hi, h0, v_hi, g_hi, p_hi;

  TableReader controls = t.required_table("controls");
  cc.channels = {parse_channel(controls.required_table("phi")),
                 parse_channel(controls.required_table("CL"))};
  controls.finish();
  const ControlParameterization cp(cc.channels, s.control_bounds, s.control_rate_bounds);

  TableReader guess = t.required_table("guess");
  cc.guess_x0 = cc.initial_state_bounds.lower;
  const std::vector<std::string> state_names = glider_state_names();
  cc.guess_x0(kY) = guess.required_number("y0_m");
  require_within(guess, "y0_m", cc.guess_x0(kY), y_lo, y_hi);
  cc.guess_x0(kV) = guess.required_number("V0_mps");
  require_within(guess, "V0_mps", cc.guess_x0(kV), v_lo, v_hi);
  for (const auto& [base, lo, hi, index] :
       {std::tuple{"gamma0", g_lo, g_hi, static_cast<int>(kGamma)},
        std::tuple{"psi0", p_lo, p_hi, static_cast<int>(kPsi)}}) {
    std::string k;
    const double a = guess.required_angle(base, false, &k);
    require_within(guess, k, a, lo, hi);
    cc.guess_x0(index) = a;
  }
  cc.guess_tf_s = guess.required_number("tf_s");
  require_within(guess, "tf_s", cc.guess_tf_s, cc.tf_min_s, cc.tf_max_s);
  cc.guess_theta = Vector::Zero(cp.num_parameters());
  parse_channel_guess(guess.required_table("phi"), cp, kPhi, true, cc.guess_tf_s, cc.guess_theta);
  parse_channel_guess(guess.required_table("CL"), cp, kCL, false, cc.guess_tf_s, cc.guess_theta);
  guess.finish();
  t.finish();
}

void parse_receding_horizon(TableReader t, Scenario& s) {
  RecedingHorizonSpec& rh = s.receding_horizon;
  rh.horizon_s = required_positive(t, "horizon_s");
  rh.update_interval_s = required_positive(t, "update_interval_s");
  rh.steps = t.required_integer("steps");
  if (rh.steps < 1 || rh.steps > kMaxSteps)
    t.fail("steps", "must be in 1.." + std::to_string(kMaxSteps), std::to_string(rh.steps));
  const double step = rh.horizon_s / rh.steps;
  if (std::abs(step - rh.update_interval_s) > 1e-9 * rh.update_interval_s) {
    t.fail_number("update_interval_s", "must equal horizon_s / steps (" + format_number(step) + ")",
                  rh.update_interval_s);
  }
  rh.duration_s = required_positive(t, "duration_s");
  rh.model_wind_smoothing_m = t.required_number("model_wind_smoothing_m");
  require_non_negative(t, "model_wind_smoothing_m", rh.model_wind_smoothing_m);
  if (rh.model_wind_smoothing_m > 0.0) {
    try {
      with_smoothing(s.wind, rh.model_wind_smoothing_m).validate();
    } catch (const std::invalid_argument& e) {
      // "wind component i (type): smoothing_m must be < w, got v" -> "must be < w for wind ..."
      const std::string what = e.what();
      const std::size_t colon = what.find(": "), must = what.find(" must be ");
      const std::size_t got = what.rfind(", got ");
      std::string problem = "must fit every wind component (" + what + ")";
      if (colon != std::string::npos && must != std::string::npos && got != std::string::npos &&
          got > must) {
        problem = what.substr(must + 1, got - must - 1) + " for " + what.substr(0, colon);
      }
      t.fail_number("model_wind_smoothing_m", problem, rh.model_wind_smoothing_m);
    }
  }

  rh.start_state.resize(6);
  TableReader st = t.required_table("start");
  rh.start_state(kX) = st.required_number("x_m");
  rh.start_state(kY) = st.required_number("y_m");
  rh.start_state(kH) = st.required_number("h_m");
  rh.start_state(kV) = st.required_number("V_mps");
  require_within(st, "V_mps", rh.start_state(kV), s.airspeed_min_mps, s.airspeed_max_mps);
  std::string key;
  rh.start_state(kGamma) = st.required_angle("gamma", false, &key);
  if (!(std::abs(rh.start_state(kGamma)) < 0.5 * kPi)) {
    st.fail_number(key, "must be within (-pi/2, pi/2)", rh.start_state(kGamma));
  }
  rh.start_state(kPsi) = st.required_angle("psi");
  st.finish();

  TableReader c = t.required_table("cost");
  for (const auto& [cost_key, field] :
       {std::pair{"potential_weight", &rh.potential_weight},
        std::pair{"kinetic_weight", &rh.kinetic_weight},
        std::pair{"core_distance_weight_per_m2", &rh.core_distance_weight_per_m2},
        std::pair{"barrier_weight", &rh.barrier_weight}}) {
    *field = c.required_number(cost_key);
    require_non_negative(c, cost_key, *field);
  }
  rh.rate_barrier_weight = required_positive(c, "rate_barrier_weight");
  const std::optional<std::vector<double>> d = c.numbers("rate_weight");
  if (!d) c.fail("rate_weight", "missing required key (an array [phi, CL])", "");
  if (d->size() != 2) {
    c.fail("rate_weight", "must have 2 entries [phi, CL]", std::to_string(d->size()) + " entries");
  }
  for (int i = 0; i < 2; ++i) {
    require_non_negative(c, "rate_weight[" + std::to_string(i) + "]", (*d)[i]);
    rh.rate_weight(i) = (*d)[i];
  }
  c.finish();

  TableReader g = t.required_table("guess");
  const double phi = g.required_angle("phi", false, &key);
  require_within(g, key, phi, s.control_bounds.lower(kPhi), s.control_bounds.upper(kPhi));
  const double cl = g.required_number("CL");
  require_within(g, "CL", cl, s.control_bounds.lower(kCL), s.control_bounds.upper(kCL));
  rh.guess_controls = Eigen::Vector2d(phi, cl);
  g.finish();
  t.finish();
}

std::string read_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(std::filesystem::status(path, ec))) {
    std::string ids;
    for (const auto& id : builtin_scenario_ids()) ids += (ids.empty() ? "" : ", ") + id;
    throw ScenarioError(path +
                        ": cannot open scenario file (not a file, nor a built-in id: " + ids + ")");
  }
  return read_input_file(path, "scenario file");
}

bool valid_id(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

}  // namespace

// -----------------------------------------------------------------------------------------------

std::vector<std::string> builtin_scenario_ids() {
  std::vector<std::string> ids;
  for (const auto& e : scenario_detail::embedded_scenarios()) ids.emplace_back(e.id);
  return ids;
}

const std::string& builtin_scenario_text(const std::string& id) {
  static const std::vector<std::pair<std::string, std::string>> texts = [] {
    std::vector<std::pair<std::string, std::string>> t;
    for (const auto& e : scenario_detail::embedded_scenarios()) t.emplace_back(e.id, e.text);
    return t;
  }();
  for (const auto& [k, v] : texts) {
    if (k == id) return v;
  }
  throw ScenarioError("unknown builtin scenario '" + id + "'");
}

std::string read_input_file(const std::string& path, const std::string& kind) {
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(st))
    throw ScenarioError(path + ": cannot open " + kind + " (no such file)");
  const std::string limit = std::to_string(kMaxInputFileBytes >> 20) + " MiB";
  if (!std::filesystem::is_regular_file(st)) {
    throw ScenarioError(path + ": not a regular file (a " + kind +
                        " must be a regular file of at most " + limit + ")");
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw ScenarioError(path + ": cannot read " + kind + " (" + ec.message() + ")");
  if (size > kMaxInputFileBytes) {
    throw ScenarioError(path + ": " + kind + " too large (" + std::to_string(size) +
                        " bytes; at most " + limit + ")");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ": cannot open " + kind);
  // Read at most one byte beyond the measured size: a file that grew meanwhile is refused.
  std::string text(static_cast<std::size_t>(size) + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw ScenarioError(path + ": cannot read " + kind);
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > size) throw ScenarioError(path + ": " + kind + " changed while being read");
  return text;
}

Scenario load_scenario(const std::string& id_or_path) {
  for (const auto& e : scenario_detail::embedded_scenarios()) {
    if (id_or_path == e.id) return parse_scenario(e.text, std::string("builtin:") + e.id);
  }
  return parse_scenario(read_file(id_or_path), id_or_path);
}

namespace {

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

// -----------------------------------------------------------------------------------------------

ScenarioProblem build_problem(const Scenario& s) {
  ClosedCycleModel model;
  model.glider = s.glider;
  model.wind = s.wind;
  OcpInfo info;
  info.name = s.id;
  info.state_names = glider_state_names();
  info.control_names = glider_control_names();
  info.boundary_names = {"x(tf) - x(0)", "y(tf) - y(0)", "V(tf) - V(0)", "gamma(tf) - gamma(0)",
                         "psi(tf) - psi(0) - dpsi"};
  info.state_bounds = Bounds::unbounded(6);
  info.state_bounds.lower(kV) = s.airspeed_min_mps;
  info.state_bounds.upper(kV) = s.airspeed_max_mps;
  info.control_bounds = s.control_bounds;
  info.control_rate_bounds = s.control_rate_bounds;
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = Bounds::fixed(Vector::Zero(5));
  info.path_bounds = Bounds::unbounded(0);

  ScenarioProblem out;
  Vector x0;
  Vector theta;
  double tf = 0.0;
  if (s.kind == ScenarioKind::kClosedCycle) {
    const ClosedCycleSpec& cc = s.closed_cycle;
    model.heading_change_rad = cc.heading_change_rad;
    model.objective = cc.objective;
    info.initial_state_bounds = cc.initial_state_bounds;
    info.tf_lower = cc.tf_min_s;
    info.tf_upper = cc.tf_max_s;
    out.controls = ControlParameterization(cc.channels, s.control_bounds, s.control_rate_bounds);
    out.steps = cc.steps;
    x0 = cc.guess_x0;
    theta = cc.guess_theta;
    tf = cc.guess_tf_s;
  } else {
    const RecedingHorizonSpec& rh = s.receding_horizon;
    model.heading_change_rad = 0.0;
    info.name += " (one horizon)";
    info.initial_state_bounds = Bounds::fixed(rh.start_state);
    info.tf_lower = info.tf_upper = rh.horizon_s;
    const ControlChannelSpec pc{ControlKind::kPiecewiseConstant, rh.steps, false};
    out.controls = ControlParameterization({pc, pc}, s.control_bounds, s.control_rate_bounds);
    out.steps = rh.steps;
    x0 = rh.start_state;
    theta = out.controls.constant(rh.guess_controls);
    tf = rh.horizon_s;
  }
  auto ocp = std::make_shared<ClosedCycleOcp>(model, std::move(info));
  out.ocp = ocp;
  const SingleShooting ss(out.ocp, out.controls, out.steps);
  out.guess = ss.layout().pack(x0, theta, Vector(), tf);
  return out;
}

// -----------------------------------------------------------------------------------------------

namespace {

std::string num(double v) { return format_number(v); }
std::string deg(double rad) {
  std::ostringstream os;
  os << std::setprecision(6) << rad / kDeg;
  return os.str();
}
std::string angle(double rad) { return num(rad) + " rad (" + deg(rad) + " deg)"; }

struct ComponentWriter {
  std::ostringstream& os;
  void operator()(const AllenThermal& c) const {
    os << "    type allen_thermal: centre (" << num(c.x_center_m) << ", " << num(c.y_center_m)
       << ") m, peak " << num(c.peak_mps) << " m/s, outer radius r2 " << num(c.outer_radius_m)
       << " m, k1 " << num(c.k1) << ", k2 " << num(c.k2) << ", k3 " << num(c.k3) << ", k4 "
       << num(c.k4) << ", environmental sink " << num(c.environmental_sink_mps)
       << " m/s, downdraft "
       << (c.downdraft ? "on (thermal height " + num(c.thermal_height_m) + " m, r1/r2 " +
                             num(c.downdraft_inner_ratio) + ")"
                       : std::string("off"))
       << ", smoothing " << num(c.smoothing_m) << " m\n";
  }
  void operator()(const CosineThermal& c) const {
    os << "    type cosine_thermal: centre (" << num(c.x_center_m) << ", " << num(c.y_center_m)
       << ") m, radius rT " << num(c.radius_m) << " m, core strength " << num(c.strength_mps)
       << " m/s, surrounding sink " << num(c.surrounding_sink_mps) << " m/s, ellipticity "
       << num(c.ellipticity) << ", decay f " << num(c.decay)
       << (c.decay_form == CosineDecay::kDistanceSquared ? " 1/m^2 (exp(f rg^2))"
                                                         : " 1/m (exp(f rg))")
       << ", cut-off rg = " << num(std::sqrt(3.0) * c.radius_m) << " m, smoothing "
       << num(c.smoothing_m) << " m\n";
  }
  void operator()(const WindGradient& c) const {
    os << "    type wind_gradient: h " << num(c.h_min_m) << " .. " << num(c.h_max_m) << " m, w "
       << num(c.w_min_mps) << " .. " << num(c.w_max_mps) << " m/s, shape A " << num(c.shape)
       << ", mean slope wg " << num((c.w_max_mps - c.w_min_mps) / (c.h_max_m - c.h_min_m))
       << " 1/s, direction chi " << angle(c.direction_rad) << ", smoothing " << num(c.smoothing_m)
       << " m\n";
  }
  void operator()(const UniformWind& c) const {
    os << "    type uniform_wind: speed " << num(c.speed_mps) << " m/s, direction chi "
       << angle(c.direction_rad) << "\n";
  }
};

}  // namespace

std::string describe(const Scenario& s) {
  std::ostringstream os;
  os << "scenario " << s.id << " (" << to_string(s.kind) << ")\n";
  os << "  description: " << (s.description.empty() ? "(none)" : s.description) << "\n";
  os << "  source: " << s.source;
  if (s.source.rfind("builtin:", 0) == 0) {
    for (const auto& e : scenario_detail::embedded_scenarios()) {
      if (s.source == std::string("builtin:") + e.id) {
        os << " (embedded at build time from " << e.file << ")";
      }
    }
  }
  os << "\n";
  if (s.base.empty()) {
    os << "  base: none (the file states every key)\n";
  } else {
    os << "  base: " << s.base << " (builtin:" << s.base << "); " << s.inherited_keys.size()
       << " value(s) inherited from it, the rest stated in the file:";
    std::size_t width = 100;
    for (std::size_t i = 0; i < s.inherited_keys.size(); ++i) {
      const std::string item = s.inherited_keys[i] + (i + 1 < s.inherited_keys.size() ? "," : "");
      if (width + 1 + item.size() > 100) {
        os << "\n   ";
        width = 3;
      }
      os << " " << item;
      width += 1 + item.size();
    }
    os << "\n";
  }
  if (!s.guess_note.empty()) os << "  note: " << s.guess_note << "\n";
  const GliderParameters& g = s.glider;
  const double k = g.induced_drag_factor();
  os << "glider\n";
  os << "  mass " << num(g.mass_kg) << " kg, wing area S " << num(g.wing_area_m2) << " m^2, CD0 "
     << num(g.cd0) << ", (L/D)max " << num(g.lift_to_drag_max) << "\n";
  os << "  air density rho " << num(g.air_density_kgpm3) << " kg/m^3, gravity g "
     << num(g.gravity_mps2) << " m/s^2\n";
  os << "  derived: induced-drag factor k = 1/(4 CD0 (L/D)max^2) = " << num(k)
     << ", CL at (L/D)max = sqrt(CD0/k) = " << num(std::sqrt(g.cd0 / k))
     << ", wing loading m g / S = " << num(g.mass_kg * g.gravity_mps2 / g.wing_area_m2)
     << " N/m^2\n";
  os << "wind: " << s.wind.components().size() << " component(s), smoothing " << num(s.smoothing_m)
     << " m" << (s.smoothing_m == 0.0 ? " (exact model)" : "") << "\n";
  for (const WindComponent& c : s.wind.components()) std::visit(ComponentWriter{os}, c);
  os << "bounds\n";
  os << "  bank phi in [" << angle(s.control_bounds.lower(kPhi)) << ", "
     << angle(s.control_bounds.upper(kPhi)) << "]\n";
  os << "  bank rate in [" << num(s.control_rate_bounds.lower(kPhi)) << ", "
     << num(s.control_rate_bounds.upper(kPhi)) << "] rad/s ("
     << deg(s.control_rate_bounds.upper(kPhi)) << " deg/s)\n";
  os << "  CL in [" << num(s.control_bounds.lower(kCL)) << ", " << num(s.control_bounds.upper(kCL))
     << "], CL rate in [" << num(s.control_rate_bounds.lower(kCL)) << ", "
     << num(s.control_rate_bounds.upper(kCL)) << "] 1/s\n";
  os << "  airspeed V in [" << num(s.airspeed_min_mps) << ", " << num(s.airspeed_max_mps)
     << "] m/s\n";
  const std::vector<std::string>& xn = glider_state_names();
  if (s.kind == ScenarioKind::kClosedCycle) {
    const ClosedCycleSpec& cc = s.closed_cycle;
    const ScenarioProblem p = build_problem(s);
    os << "closed cycle\n";
    os << "  heading change dpsi " << angle(cc.heading_change_rad) << ", objective "
       << to_string(cc.objective) << ", RK4 steps " << cc.steps << "\n";
    os << "  tf in [" << num(cc.tf_min_s) << ", " << num(cc.tf_max_s) << "] s\n";
    os << "  initial state:";
    for (int i = 0; i < 6; ++i) {
      const double lo = cc.initial_state_bounds.lower(i), hi = cc.initial_state_bounds.upper(i);
      os << " " << xn[i] << (lo == hi ? " = " + num(lo) : " in [" + num(lo) + ", " + num(hi) + "]")
         << (i < 5 ? "," : "\n");
    }
    for (int c = 0; c < 2; ++c) {
      const ControlChannelSpec& ch = cc.channels[c];
      os << "  control " << glider_control_names()[c] << ": " << to_string(ch.kind);
      if (ch.kind != ControlKind::kConstant) os << ", " << ch.segments << " segments";
      if (ch.periodic) os << ", periodic";
      const int end = c + 1 < p.controls.num_controls() ? p.controls.offset(c + 1)
                                                        : p.controls.num_parameters();
      os << ", " << end - p.controls.offset(c) << " parameters\n";
    }
    os << "  unknowns: " << p.guess.size() << " (" << p.controls.num_parameters()
       << " control parameters + free initial states + tf)\n";
    os << "guess\n";
    os << "  x0 =";
    for (int i = 0; i < 6; ++i) os << " " << xn[i] << " " << num(cc.guess_x0(i));
    os << "\n  tf = " << num(cc.guess_tf_s) << " s\n";
    const std::vector<std::string> names = p.controls.parameter_names(glider_control_names());
    os << "  theta =";
    for (int i = 0; i < cc.guess_theta.size(); ++i) {
      os << (i % 4 == 0 ? "\n    " : "  ") << names[i] << " " << num(cc.guess_theta(i));
    }
    os << "\n";
  } else {
    const RecedingHorizonSpec& rh = s.receding_horizon;
    os << "receding horizon\n";
    os << "  horizon " << num(rh.horizon_s) << " s, update interval " << num(rh.update_interval_s)
       << " s, RK4 steps " << rh.steps << " (piecewise-constant controls), duration "
       << num(rh.duration_s) << " s ("
       << static_cast<long>(std::lround(rh.duration_s / rh.update_interval_s)) << " updates)\n";
    os << "  controller model wind smoothing "
       << (rh.model_wind_smoothing_m > 0.0 ? num(rh.model_wind_smoothing_m) + " m"
                                           : std::string("0 (the scenario's wind)"))
       << "\n";
    os << "  start state:";
    for (int i = 0; i < 6; ++i) os << " " << xn[i] << " " << num(rh.start_state(i));
    os << "\n  stage cost: potential weight " << num(rh.potential_weight) << ", kinetic weight "
       << num(rh.kinetic_weight) << ", core distance weight " << num(rh.core_distance_weight_per_m2)
       << " m/m^2, rate weight D = [" << num(rh.rate_weight(0)) << " m/rad^2, "
       << num(rh.rate_weight(1)) << " m], barrier weight " << num(rh.barrier_weight)
       << " m, rate barrier weight " << num(rh.rate_barrier_weight) << " m\n";
    os << "guess\n  constant controls phi " << angle(rh.guess_controls(0)) << ", CL "
       << num(rh.guess_controls(1)) << "\n";
  }
  return os.str();
}

}  // namespace updraft
