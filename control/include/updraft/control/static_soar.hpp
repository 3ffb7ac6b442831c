#pragma once
// Static soaring of the 6DOF glider in two thermals (seed paper 1, "Example results"): circle
// guidance (eqs 65-66) feeding the Taylor-series attitude controller, the two-thermal mission
// (climb in the first thermal to a target altitude, then transit to the second and climb there),
// the scenario file and the trade studies of Tables 1-5 and 1-6.
//
// Units SI, angles in radians (scenario keys ending _deg are degrees). Frames as in
// updraft/problems/sixdof.hpp (x, y horizontal, h up; psi from +x toward +y).

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "updraft/control/taylor_nmpc.hpp"
#include "updraft/problems/sixdof.hpp"
#include "updraft/problems/wind.hpp"

namespace updraft::control {

// Circle guidance. With D = (centre - position), d = |D| and s = +1 (psi increasing, right-hand
// turns) or -1, the desired heading is
//     psi_D = atan2(Dy, Dx) - s a(d),   a(d) = pi/2 - atan(k_c (d - r_dc) / r_dc),
// eq 65's bearing to the centre offset by a(d): a -> asin(r/d) ~ 0 far away (heading for the
// tangent of the circle), pi/2 on the circle (tangent flight), > pi/2 inside (spiralling out). Its
// rate along the motion is psidot_D = d/dt atan2(Dy, Dx) - s a'(d) ddot, which on the circle is
// eq 66, s V_xy / r_dc. The bank that turns at the commanded rate
//     psidot_c = psidot_D + k_psi wrap(psi_D - psi)
// is phi_D = atan(V_xy psidot_c / g), clipped to +-bank_max ("prescribed bank angle" of Table
// 1-5); the pitch is held at the prescribed pitch angle. The heading reference given to the
// attitude law is psi + clamp(wrap(psi_D - psi), +-heading_error_max_rad).
struct GuidanceOptions {
  double circle_radius_m = 28.6;    // r_dc > 0
  double bank_max_rad = 0.349066;   // 20 deg, in (0, 80 deg)
  double pitch_rad = -0.122173;     // -7 deg, prescribed pitch angle, |.| < 45 deg
  double convergence_gain = 1.5;    // k_c > 0 (dimensionless)
  double heading_gain_per_s = 0.4;  // k_psi > 0 (1/s)
  // The heading handed to the attitude law is kept within +-heading_error_max_rad of the current
  // heading (reference shaping): large heading errors (bank reversal at the change of thermal)
  // otherwise make the law pull up through the pitch channel. In (0, pi].
  double heading_error_max_rad = 0.523599;  // 30 deg
  int turn_direction = 1;                   // s: +1 or -1
  // Throws std::invalid_argument "guidance: <field> must be ..., got <value>".
  void validate() const;
};

struct GuidanceOutput {
  AttitudeReference reference;       // (psi_D, theta_D, phi_D), rates (psidot_D, 0, 0), accel 0
  double distance_m = 0.0;           // d to the centre
  double heading_desired_rad = 0.0;  // psi_D before the reference shaping
};

GuidanceOutput circle_guidance(const GuidanceOptions& g, double gravity_mps2,
                               const Eigen::Vector2d& centre, const SixDofState& x,
                               const Eigen::Vector3d& inertial_velocity);

// The two-thermal static-soaring scenario (problems/scenarios/static_soar.toml).
struct StaticSoarScenario {
  std::string id = "static_soar";
  std::string description;
  std::string source;  // "builtin:static_soar" or the file path
  SixDofParameters glider;
  std::array<CosineThermal, 2> thermals;  // visited in this order (also in `wind`)
  UniformWind uniform_wind;
  WindField wind;  // uniform wind + the two thermals
  SixDofState initial_state = SixDofState::Zero();
  GuidanceOptions guidance;
  TaylorNmpcOptions controller;
  double target_altitude_m = 200.0;  // leave the first thermal at this altitude
  double duration_s = 900.0;         // > 0
  double time_step_s = 0.01;         // RK4 step, > 0
  double control_interval_s = 0.02;  // zero-order hold of the deflections, multiple of the step
  double output_interval_s = 0.1;    // trajectory sampling, multiple of the step
  double settle_s = 60.0;            // excluded from the start of each climb-rate fit, >= 0
};

// The builtin scenario: "static_soar" or empty loads it; anything else is a TOML file path.
// Throws ScenarioError (one line naming the file, key and value) for unreadable files, syntax
// errors, unknown keys, wrong types, non-finite or out-of-range values.
StaticSoarScenario load_static_soar_scenario(const std::string& id_or_path);
StaticSoarScenario parse_static_soar_scenario(const std::string& toml_text,
                                              const std::string& source_name);
const std::string& builtin_static_soar_text();

// One trajectory sample.
struct StaticSoarSample {
  double t = 0.0;
  SixDofState x = SixDofState::Zero();
  SixDofControl delta = SixDofControl::Zero();
  Eigen::Vector3d wind = Eigen::Vector3d::Zero();  // W at the glider (x, y, h up)
  double airspeed_mps = 0.0;
  double alpha_rad = 0.0;
  double beta_rad = 0.0;
  double psi_desired_rad = 0.0;  // psi_D of the guidance (before reference shaping)
  double phi_desired_rad = 0.0;
  int phase = 0;  // 0: first thermal, 1: transit / second thermal
};

struct StaticSoarResult {
  std::vector<StaticSoarSample> samples;
  double climb_rate_thermal1_mps = 0.0;     // linear fit of h(t) while circling thermal 1
  double climb_rate_thermal2_mps = 0.0;     // linear fit of h(t) while circling thermal 2
  double circles_to_target = 0.0;           // heading turns from entering circle 1 to the target
  double altitude_lost_in_transit_m = 0.0;  // h at leaving thermal 1 minus the minimum after it
  double time_to_target_s = -1.0;           // -1: the target altitude was not reached
  double time_enter_thermal1_s = -1.0;      // first time within 1.5 r_dc of thermal 1 (-1: never)
  double time_enter_thermal2_s = -1.0;
  double duration_s = 0.0;
  double final_altitude_m = 0.0;
  double min_altitude_m = 0.0;
  double max_abs_bank_rad = 0.0;
  double min_airspeed_mps = 0.0;
  double max_airspeed_mps = 0.0;
  int pseudo_inverse_updates = 0;  // control updates that used the pseudo-inverse fallback
  int control_updates = 0;
};

// Runs the mission. With single_thermal = true the glider stays in the first thermal for the whole
// duration (trade studies). Throws std::invalid_argument for invalid options and
// std::runtime_error if the state becomes non-finite.
StaticSoarResult run_static_soar(const StaticSoarScenario& scenario, bool single_thermal = false);

// Least-squares slope of h(t) over samples with t0 <= t <= t1 (m/s); 0 with fewer than 2 samples.
double fitted_climb_rate(const std::vector<StaticSoarSample>& samples, double t0, double t1);

// Trade studies (Tables 1-5 and 1-6), each row with the seed's value beside ours.
struct BankTradeRow {
  double bank_deg, pitch_deg, radius_m, seed_climb_mps;
  double climb_mps = 0.0;  // ours: fitted over the last 120 s of a 360 s single-thermal run
};
struct MassTradeRow {
  double mass_kg, wing_area_m2, seed_final_pe;
  double final_pe_j = 0.0;  // ours: m g h after 120 s (J, h from the ground datum)
  // ours: m g (h(120 s) - h(0)) (J), the potential energy gained; the seed's conclusions read its
  // Final PE so ("decreased potential energy gain")
  double pe_gain_j = 0.0;
  double final_altitude_m = 0.0;
  double final_specific_energy_m = 0.0;  // h + V^2 / (2 g) after 120 s (m)
};
// Drag trade study (not in the seed): the whole two-thermal mission with the zero-lift drag CD0
// and the Oswald efficiency e (drag_induced = 1 / (pi e AR), AR = b^2 / S) varied about the
// scenario's polar, every other coefficient kept (lift_0 and pitch_0 too, so the trim moves
// slightly with the drag). With the body-axis force model, eqs 6-7's coefficients are
// re-linearized from each polar about its trim at the start's airspeed. Shows how the climb rates
// follow the drag polar (docs/static_soar.md).
struct DragTradeRow {
  double drag_0 = 0.0;             // CD0
  double oswald_efficiency = 0.0;  // e
  double drag_induced = 0.0;       // k = 1 / (pi e AR)
  bool is_base = false;            // the scenario's own (CD0, e)
  double max_lift_to_drag = 0.0;   // of the polar, 1 / (2 sqrt(CD0 k))
  // Steady wings-level glide in still air at the start's airspeed |(u, v, w)|.
  double trim_lift_to_drag = 0.0;
  double trim_sink_mps = 0.0;
  double climb_rate_thermal1_mps = 0.0;  // as StaticSoarResult
  double climb_rate_thermal2_mps = 0.0;
  double time_to_target_s = -1.0;
  double circles_to_target = 0.0;
};
// The grid: CD0 in {0.015, 0.022, 0.026, 0.030, 0.034, 0.040} and e in {0.95, 0.80, 0.70}, each
// with the scenario's own value added; rows ordered by e (falling), then CD0 (rising).
std::vector<DragTradeRow> run_drag_trade(const StaticSoarScenario& base);

const std::vector<BankTradeRow>& seed_bank_trade();  // Table 1-5 (26 rows)
const std::vector<MassTradeRow>& seed_mass_trade();  // Table 1-6 (7 rows)
std::vector<BankTradeRow> run_bank_trade(const StaticSoarScenario& base);
// Mass and wing area scaled from the base airframe: inertias scale with mass, the chord with the
// area at fixed span; the non-dimensional coefficients are kept (eqs 6-7's body-axis ones too:
// they are the airframe's, not re-linearized at each mass's trim).
std::vector<MassTradeRow> run_mass_trade(const StaticSoarScenario& base);

}  // namespace updraft::control
