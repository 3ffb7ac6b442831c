#pragma once
// Static soaring of the 6DOF glider in two thermals (seed paper 1, "Example results"): circle
// guidance (eqs 65-66) feeding the Taylor-series attitude controller, the two-thermal mission
// (climb in the first thermal to a target altitude, then transit to the second and climb there),
// the scenario file. The trade studies of Tables 1-5 and 1-6 on this mission are in
// updraft/studies/trade_study.hpp.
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
// Throws ScenarioError (one line naming the file, key and value) for unreadable files, files that
// are not regular or larger than kMaxInputFileBytes (read_input_file, problems/scenario.hpp: a
// device or FIFO is refused without reading), syntax errors, unknown keys, wrong types, non-finite
// or out-of-range values.
// `settings`: "key=value" overrides applied to the file before it is read (the command line's
// --set): a dotted path of tables and array indexes, e.g. "glider.mass_kg=2.5" or
// "thermals.1.strength_mps=3"; the overridden scenario is checked like the file itself, and its
// errors name the overrides ("builtin:static_soar with --set glider.mass_kg=-1: glider.mass_kg:
// must be > 0, got -1"). A key whose table is not in the file: "--set KEY=VALUE: ...".
StaticSoarScenario load_static_soar_scenario(const std::string& id_or_path,
                                             const std::vector<std::string>& settings = {});
StaticSoarScenario parse_static_soar_scenario(const std::string& toml_text,
                                              const std::string& source_name,
                                              const std::vector<std::string>& settings = {});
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
// duration (trade studies). Throws std::invalid_argument for invalid options,
// std::runtime_error if the state becomes non-finite, and StopRequested
// (updraft/core/stop_request.hpp) before the next step once a stop is requested.
StaticSoarResult run_static_soar(const StaticSoarScenario& scenario, bool single_thermal = false);

// Least-squares slope of h(t) over samples with t0 <= t <= t1 (m/s); 0 with fewer than 2 samples.
double fitted_climb_rate(const std::vector<StaticSoarSample>& samples, double t0, double t1);

}  // namespace updraft::control
