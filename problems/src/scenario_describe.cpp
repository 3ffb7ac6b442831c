// The multi-line description of a resolved scenario that `updraft show` prints (describe).

#include <cmath>
#include <iomanip>
#include <numbers>
#include <sstream>

#include "scenario_toml.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft {

using scenario_detail::format_number;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

}  // namespace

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
