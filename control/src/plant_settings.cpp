#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "updraft/control/mpc.hpp"

namespace updraft::control {

namespace {

// Whether `text` is a whole number literal (std::stod reads all of it), its value in `v`.
bool read_number(const std::string& text, double& v) {
  std::size_t used = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  return !text.empty() && used == text.size();
}

[[noreturn]] void unknown(const std::string& key, const std::string& why) {
  throw std::invalid_argument("--set " + key + ": " + why);
}

// The settable number `f` of the wind component `c` (nullptr if it has no such field).
double* component_field(WindComponent& c, const std::string& f) {
  if (auto* t = std::get_if<CosineThermal>(&c)) {
    if (f == "x_center_m") return &t->x_center_m;
    if (f == "y_center_m") return &t->y_center_m;
    if (f == "radius_m") return &t->radius_m;
    if (f == "strength_mps") return &t->strength_mps;
    if (f == "surrounding_sink_mps") return &t->surrounding_sink_mps;
    if (f == "ellipticity") return &t->ellipticity;
    if (f == "decay") return &t->decay;
    return nullptr;
  }
  if (auto* t = std::get_if<AllenThermal>(&c)) {
    if (f == "x_center_m") return &t->x_center_m;
    if (f == "y_center_m") return &t->y_center_m;
    if (f == "peak_mps") return &t->peak_mps;
    if (f == "outer_radius_m") return &t->outer_radius_m;
    if (f == "environmental_sink_mps") return &t->environmental_sink_mps;
    return nullptr;
  }
  if (auto* g = std::get_if<WindGradient>(&c)) {
    if (f == "h_min_m") return &g->h_min_m;
    if (f == "h_max_m") return &g->h_max_m;
    if (f == "w_min_mps") return &g->w_min_mps;
    if (f == "w_max_mps") return &g->w_max_mps;
    if (f == "shape") return &g->shape;
    if (f == "direction_rad") return &g->direction_rad;
    return nullptr;
  }
  if (auto* u = std::get_if<UniformWind>(&c)) {
    if (f == "speed_mps") return &u->speed_mps;
    if (f == "direction_rad") return &u->direction_rad;
    return nullptr;
  }
  return nullptr;
}

const double* component_field(const WindComponent& c, const std::string& f) {
  return component_field(const_cast<WindComponent&>(c), f);  // only takes an address
}

// The glider parameter `rest` of glider.<rest> that is stored as given (mass_kg, wing_area_m2,
// air_density_kgpm3, gravity_mps2, lift_to_drag_max); nullptr for the others (cd0, k and unknown
// names, which the callers handle).
double* plain_glider_field(GliderParameters& g, const std::string& rest) {
  if (rest == "mass_kg") return &g.mass_kg;
  if (rest == "wing_area_m2") return &g.wing_area_m2;
  if (rest == "air_density_kgpm3") return &g.air_density_kgpm3;
  if (rest == "gravity_mps2") return &g.gravity_mps2;
  if (rest == "lift_to_drag_max") return &g.lift_to_drag_max;
  return nullptr;
}

const double* plain_glider_field(const GliderParameters& g, const std::string& rest) {
  return plain_glider_field(const_cast<GliderParameters&>(g), rest);  // only takes an address
}

constexpr const char* kUnknownKey =
    "unknown key (expected glider.*, wind.<i>.*, thermal.* or gradient.*)";
constexpr const char* kUnknownGliderParameter =
    "unknown glider parameter (mass_kg, wing_area_m2, air_density_kgpm3, gravity_mps2, cd0, k, "
    "lift_to_drag_max)";

// `key` split at its first dot into head and rest ("glider", "mass_kg"); refuses a key without one.
std::pair<std::string, std::string> split_key(const std::string& key) {
  const auto dot = key.find('.');
  if (dot == std::string::npos) unknown(key, kUnknownKey);
  return {key.substr(0, dot), key.substr(dot + 1)};
}

// The wind component a key of head wind, thermal or gradient names (wind.<index>.<field>, or the
// first thermal / gradient component for thermal.<field> / gradient.<field>), and the field name in
// `field`; refuses an index out of range, a plant without such a component and any other head.
std::size_t wind_component_index(const std::vector<WindComponent>& comps, const std::string& key,
                                 const std::string& head, const std::string& rest,
                                 std::string& field) {
  int index = -1;
  if (head == "wind") {
    const auto d2 = rest.find('.');
    if (d2 == std::string::npos) unknown(key, "expected wind.<index>.<field>");
    const std::string is = rest.substr(0, d2);
    field = rest.substr(d2 + 1);
    std::size_t used = 0;
    try {
      index = std::stoi(is, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != is.size() || index < 0 || index >= static_cast<int>(comps.size()))
      unknown(key, "no wind component '" + is + "' (the plant has " +
                       std::to_string(comps.size()) + ")");
  } else if (head == "thermal" || head == "gradient") {
    field = rest;
    for (std::size_t i = 0; i < comps.size() && index < 0; ++i) {
      const bool th = std::holds_alternative<CosineThermal>(comps[i]) ||
                      std::holds_alternative<AllenThermal>(comps[i]);
      const bool gr = std::holds_alternative<WindGradient>(comps[i]);
      if ((head == "thermal" && th) || (head == "gradient" && gr)) index = static_cast<int>(i);
    }
    if (index < 0) unknown(key, "the plant's wind has no " + head);
  } else {
    unknown(key, kUnknownKey);
  }
  return static_cast<std::size_t>(index);
}

}  // namespace

void apply_plant_setting(PlantModel& plant, const std::string& key, double value) {
  if (!std::isfinite(value)) unknown(key, "value must be finite");
  PlantModel p = plant;
  GliderParameters& g = p.glider;
  const auto [head, rest] = split_key(key);
  if (key == "thermal.drift_x_mps" || key == "thermal.drift_y_mps") {
    p.thermal_drift_mps(key == "thermal.drift_x_mps" ? 0 : 1) = value;
  } else if (key == "thermal.lean_x" || key == "thermal.lean_y") {
    if (!(std::abs(value) <= PlantModel::kMaxThermalLean))
      unknown(key, "must be within +-" + std::to_string(static_cast<int>(PlantModel::kMaxThermalLean)) +
                       " (m of centre offset per m of altitude)");
    p.thermal_lean(key == "thermal.lean_x" ? 0 : 1) = value;
  } else if (head == "glider") {
    if (double* field = plain_glider_field(g, rest)) {
      *field = value;
    } else if (rest == "cd0") {
      if (!(value > 0.0)) unknown(key, "must be > 0");
      const double k = g.induced_drag_factor();
      g.cd0 = value;
      g.lift_to_drag_max = 1.0 / std::sqrt(4.0 * g.cd0 * k);
    } else if (rest == "k") {
      if (!(value > 0.0)) unknown(key, "must be > 0");
      g.lift_to_drag_max = 1.0 / std::sqrt(4.0 * g.cd0 * value);
    } else {
      unknown(key, kUnknownGliderParameter);
    }
  } else {
    std::vector<WindComponent> comps = p.wind.components();
    std::string field;
    const std::size_t index = wind_component_index(comps, key, head, rest, field);
    double* target = component_field(comps[index], field);
    if (target == nullptr) unknown(key, "unknown field '" + field + "'");
    *target = value;
    p.wind = WindField(comps);
  }
  try {
    p.glider.validate();
    p.wind.validate();
  } catch (const std::invalid_argument& e) {
    unknown(key, e.what());
  }
  plant = std::move(p);
}

void apply_plant_setting(PlantModel& plant, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::invalid_argument("--set '" + assignment + "': expected key=value");
  const std::string key = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  double v = 0.0;
  if (!read_number(text, v))
    throw std::invalid_argument("--set " + key + ": value '" + text + "' is not a number");
  apply_plant_setting(plant, key, v);
}

double plant_setting_value(const PlantModel& plant, const std::string& key) {
  const auto [head, rest] = split_key(key);
  if (key == "thermal.drift_x_mps" || key == "thermal.drift_y_mps") {
    return plant.thermal_drift_mps(key == "thermal.drift_x_mps" ? 0 : 1);
  }
  if (head == "glider") {
    const GliderParameters& g = plant.glider;
    if (const double* field = plain_glider_field(g, rest)) return *field;
    if (rest == "cd0") return g.cd0;
    if (rest == "k") return g.induced_drag_factor();
    unknown(key, kUnknownGliderParameter);
  }
  const std::vector<WindComponent>& comps = plant.wind.components();
  std::string field;
  const std::size_t index = wind_component_index(comps, key, head, rest, field);
  const double* source = component_field(comps[index], field);
  if (source == nullptr) unknown(key, "unknown field '" + field + "'");
  return *source;
}

void apply_estimator_setting(MpcOptions& options, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::invalid_argument("--estimator '" + assignment + "': expected key=value");
  const std::string key = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  const std::string where = "--estimator " + key + ": ";
  MpcOptions o = options;
  if (key == "measurement") {
    if (text != "exact" && text != "plain")
      throw std::invalid_argument(where + "value '" + text + "' is not exact or plain");
    o.exact_measurement_model = text == "exact";
    options = o;
    return;
  }
  double v = 0.0;
  if (!read_number(text, v) || !std::isfinite(v))
    throw std::invalid_argument(where + "value '" + text + "' is not a finite number");
  ThermalEstimatorOptions& e = o.estimator;
  const auto integer = [&](double lo, double hi) {
    if (!(v == std::floor(v) && v >= lo && v <= hi))
      throw std::invalid_argument(where + "value '" + text + "' is not a whole number in range");
    return v;
  };
  if (key == "particles") {
    e.particles = static_cast<int>(integer(0.0, 1e7));
  } else if (key == "seed") {
    e.seed = static_cast<std::uint64_t>(integer(0.0, 9007199254740992.0));
  } else if (key == "lead_s") {
    o.estimate_lead_s = v;
  } else {
    struct Field {
      const char* name;
      double* value;
    };
    const Field fields[] = {{"likelihood_sigma_mps", &e.likelihood_sigma_mps},
                            {"initial_likelihood_sigma_mps", &e.initial_likelihood_sigma_mps},
                            {"likelihood_anneal_s", &e.likelihood_anneal_s},
                            {"prior_centre_sigma_m", &e.prior_centre_sigma_m},
                            {"prior_velocity_sigma_mps", &e.prior_velocity_sigma_mps},
                            {"prior_strength_sigma", &e.prior_strength_sigma},
                            {"prior_radius_sigma", &e.prior_radius_sigma},
                            {"centre_walk_m_per_sqrt_s", &e.centre_walk_m_per_sqrt_s},
                            {"velocity_walk_mps_per_sqrt_s", &e.velocity_walk_mps_per_sqrt_s},
                            {"strength_walk_per_sqrt_s", &e.strength_walk_per_sqrt_s},
                            {"radius_walk_per_sqrt_s", &e.radius_walk_per_sqrt_s},
                            {"resample_fraction", &e.resample_fraction}};
    bool found = false;
    for (const Field& f : fields) {
      if (key == f.name) {
        *f.value = v;
        found = true;
      }
    }
    if (!found) throw std::invalid_argument(where + "unknown key");
  }
  try {
    o.validate();
  } catch (const std::invalid_argument& err) {
    throw std::invalid_argument(where + err.what());
  }
  options = o;
}

}  // namespace updraft::control
