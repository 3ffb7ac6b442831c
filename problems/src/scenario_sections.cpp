// The validation of a scenario file's sections: [glider], [wind], [bounds], [closed_cycle] and
// [receding_horizon] (the format: the header of scenario.cpp). Every value is checked as it is
// read; errors name the file, the key path and the value.

#include "scenario_sections.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace updraft::scenario_detail {

std::string quote_text(const std::string& s) { return "\"" + s + "\""; }

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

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

}  // namespace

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

namespace {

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
    c.decay_form = t.required_choice<CosineDecay>(
        "decay_form",
        {{"distance_squared", CosineDecay::kDistanceSquared}, {"distance", CosineDecay::kDistance}});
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

}  // namespace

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

namespace {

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

}  // namespace

void parse_closed_cycle(TableReader t, Scenario& s) {
  ClosedCycleSpec& cc = s.closed_cycle;
  cc.heading_change_rad = t.required_angle("heading_change");
  cc.objective = t.required_choice<CycleObjective>(
      "objective",
      {{"altitude_gain", CycleObjective::kAltitudeGain}, {"climb_rate", CycleObjective::kClimbRate}});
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

}  // namespace updraft::scenario_detail
