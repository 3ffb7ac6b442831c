#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <variant>

#include "updraft/control/mpc.hpp"

namespace updraft::control {

namespace {

[[noreturn]] void unknown(const std::string& key, const std::string& why) {
  throw std::invalid_argument("--set " + key + ": " + why);
}

bool set_field(WindComponent& c, const std::string& f, double v) {
  if (auto* t = std::get_if<CosineThermal>(&c)) {
    if (f == "x_center_m") t->x_center_m = v;
    else if (f == "y_center_m") t->y_center_m = v;
    else if (f == "radius_m") t->radius_m = v;
    else if (f == "strength_mps") t->strength_mps = v;
    else if (f == "surrounding_sink_mps") t->surrounding_sink_mps = v;
    else if (f == "ellipticity") t->ellipticity = v;
    else if (f == "decay") t->decay = v;
    else return false;
    return true;
  }
  if (auto* t = std::get_if<AllenThermal>(&c)) {
    if (f == "x_center_m") t->x_center_m = v;
    else if (f == "y_center_m") t->y_center_m = v;
    else if (f == "peak_mps") t->peak_mps = v;
    else if (f == "outer_radius_m") t->outer_radius_m = v;
    else if (f == "environmental_sink_mps") t->environmental_sink_mps = v;
    else return false;
    return true;
  }
  if (auto* g = std::get_if<WindGradient>(&c)) {
    if (f == "h_min_m") g->h_min_m = v;
    else if (f == "h_max_m") g->h_max_m = v;
    else if (f == "w_min_mps") g->w_min_mps = v;
    else if (f == "w_max_mps") g->w_max_mps = v;
    else if (f == "shape") g->shape = v;
    else if (f == "direction_rad") g->direction_rad = v;
    else return false;
    return true;
  }
  if (auto* u = std::get_if<UniformWind>(&c)) {
    if (f == "speed_mps") u->speed_mps = v;
    else if (f == "direction_rad") u->direction_rad = v;
    else return false;
    return true;
  }
  return false;
}


bool get_field(const WindComponent& c, const std::string& f, double& v) {
  if (const auto* t = std::get_if<CosineThermal>(&c)) {
    if (f == "x_center_m") v = t->x_center_m;
    else if (f == "y_center_m") v = t->y_center_m;
    else if (f == "radius_m") v = t->radius_m;
    else if (f == "strength_mps") v = t->strength_mps;
    else if (f == "surrounding_sink_mps") v = t->surrounding_sink_mps;
    else if (f == "ellipticity") v = t->ellipticity;
    else if (f == "decay") v = t->decay;
    else return false;
    return true;
  }
  if (const auto* t = std::get_if<AllenThermal>(&c)) {
    if (f == "x_center_m") v = t->x_center_m;
    else if (f == "y_center_m") v = t->y_center_m;
    else if (f == "peak_mps") v = t->peak_mps;
    else if (f == "outer_radius_m") v = t->outer_radius_m;
    else if (f == "environmental_sink_mps") v = t->environmental_sink_mps;
    else return false;
    return true;
  }
  if (const auto* g = std::get_if<WindGradient>(&c)) {
    if (f == "h_min_m") v = g->h_min_m;
    else if (f == "h_max_m") v = g->h_max_m;
    else if (f == "w_min_mps") v = g->w_min_mps;
    else if (f == "w_max_mps") v = g->w_max_mps;
    else if (f == "shape") v = g->shape;
    else if (f == "direction_rad") v = g->direction_rad;
    else return false;
    return true;
  }
  if (const auto* u = std::get_if<UniformWind>(&c)) {
    if (f == "speed_mps") v = u->speed_mps;
    else if (f == "direction_rad") v = u->direction_rad;
    else return false;
    return true;
  }
  return false;
}

}  // namespace

void apply_plant_setting(PlantModel& plant, const std::string& key, double value) {
  if (!std::isfinite(value)) unknown(key, "value must be finite");
  PlantModel p = plant;
  GliderParameters& g = p.glider;
  const auto dot = key.find('.');
  if (dot == std::string::npos) unknown(key, "unknown key (expected glider.*, wind.<i>.*, thermal.* or gradient.*)");
  const std::string head = key.substr(0, dot), rest = key.substr(dot + 1);
  if (key == "thermal.drift_x_mps" || key == "thermal.drift_y_mps") {
    p.thermal_drift_mps(key == "thermal.drift_x_mps" ? 0 : 1) = value;
  } else if (key == "thermal.lean_x" || key == "thermal.lean_y") {
    if (!(std::abs(value) <= PlantModel::kMaxThermalLean))
      unknown(key, "must be within +-" + std::to_string(static_cast<int>(PlantModel::kMaxThermalLean)) +
                       " (m of centre offset per m of altitude)");
    p.thermal_lean(key == "thermal.lean_x" ? 0 : 1) = value;
  } else if (head == "glider") {
    if (rest == "mass_kg") g.mass_kg = value;
    else if (rest == "wing_area_m2") g.wing_area_m2 = value;
    else if (rest == "air_density_kgpm3") g.air_density_kgpm3 = value;
    else if (rest == "gravity_mps2") g.gravity_mps2 = value;
    else if (rest == "lift_to_drag_max") g.lift_to_drag_max = value;
    else if (rest == "cd0") {
      if (!(value > 0.0)) unknown(key, "must be > 0");
      const double k = g.induced_drag_factor();
      g.cd0 = value;
      g.lift_to_drag_max = 1.0 / std::sqrt(4.0 * g.cd0 * k);
    } else if (rest == "k") {
      if (!(value > 0.0)) unknown(key, "must be > 0");
      g.lift_to_drag_max = 1.0 / std::sqrt(4.0 * g.cd0 * value);
    } else {
      unknown(key, "unknown glider parameter (mass_kg, wing_area_m2, air_density_kgpm3, "
                   "gravity_mps2, cd0, k, lift_to_drag_max)");
    }
  } else {
    std::vector<WindComponent> comps = p.wind.components();
    int index = -1;
    std::string field;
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
      unknown(key, "unknown key (expected glider.*, wind.<i>.*, thermal.* or gradient.*)");
    }
    if (!set_field(comps[index], field, value)) unknown(key, "unknown field '" + field + "'");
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
  std::size_t used = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size())
    throw std::invalid_argument("--set " + key + ": value '" + text + "' is not a number");
  apply_plant_setting(plant, key, v);
}

double plant_setting_value(const PlantModel& plant, const std::string& key) {
  const GliderParameters& g = plant.glider;
  const auto dot = key.find('.');
  if (dot == std::string::npos) unknown(key, "unknown key (expected glider.*, wind.<i>.*, thermal.* or gradient.*)");
  const std::string head = key.substr(0, dot), rest = key.substr(dot + 1);
  if (key == "thermal.drift_x_mps" || key == "thermal.drift_y_mps") {
    return plant.thermal_drift_mps(key == "thermal.drift_x_mps" ? 0 : 1);
  }
  if (head == "glider") {
    if (rest == "mass_kg") return g.mass_kg;
    if (rest == "wing_area_m2") return g.wing_area_m2;
    if (rest == "air_density_kgpm3") return g.air_density_kgpm3;
    if (rest == "gravity_mps2") return g.gravity_mps2;
    if (rest == "lift_to_drag_max") return g.lift_to_drag_max;
    if (rest == "cd0") return g.cd0;
    if (rest == "k") return g.induced_drag_factor();
    unknown(key, "unknown glider parameter (mass_kg, wing_area_m2, air_density_kgpm3, "
                 "gravity_mps2, cd0, k, lift_to_drag_max)");
  }
  const std::vector<WindComponent>& comps = plant.wind.components();
  int index = -1;
  std::string field;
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
    unknown(key, "unknown key (expected glider.*, wind.<i>.*, thermal.* or gradient.*)");
  }
  double v = 0.0;
  if (!get_field(comps[index], field, v)) unknown(key, "unknown field '" + field + "'");
  return v;
}

}  // namespace updraft::control
