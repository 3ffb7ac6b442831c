#pragma once
// Receding-horizon soaring controller (seed paper 3, "Receding Horizon Implementation") and a
// closed-loop simulator with a separate plant.
//
// Timeline of update k (t_k = k dt, dt = update_interval_s = the stage length):
//   * the plant state x(t_k) is measured; the control u_k applied over [t_k, t_{k+1}] was fixed by
//     the previous update (it is the first control of the previous plan);
//   * the controller predicts x(t_{k+1}) = F(x(t_k), u_k) with ITS model (the initial state
//     "projected forward in time using the current control input"), shifts its plan by one step
//     (Figure 3-2: u_i <- u_{i+1}, the last control repeated), sets z_0 = [x(t_{k+1}); u_k] and
//     runs `sqp.max_iterations` SQP iterations (2) during the interval (real-time iteration:
//     one, or MpcOptions::rti_shifted_iterations when the bounds were shifted, below);
//   * at t_{k+1} the first control of the new plan is applied.
// Rate bounds (MODELS.md sections 4-5: |phidot| <= 45 deg/s, |CLdot| <= 0.5 1/s): the stage cost's
// rate boundary function (receding_horizon.hpp) is finite only for plans whose every step, the
// first one from u_k included, is strictly inside the bounds, and the SQP's line search accepts
// only finite costs. The shifted plan is such a plan when the previous one was (its steps are the
// previous plan's, then a zero step); the initial plan and every shifted plan are also passed
// through SoaringStageProblem::rate_limited from the previous control (a no-op for a feasible
// plan), so a caller's initial controls or u_applied cannot start it outside. So every control
// the controller returns is within r_max dt of u_applied.
// Barrier management (eq 142 and the text after it): the airspeed bounds are the nominal ones
// unless the shifted plan violates them (plant/model mismatch); then they are shifted to
// [min V - shift_margin, max V + shift_margin] of the plan, so the iterate is strictly feasible,
// and the barrier weight c is multiplied by barrier_raise_factor. c is also raised when the plan
// comes within approach_margin_mps of a bound, and decays back toward its nominal value
// (factor barrier_decay per update) otherwise; it never exceeds barrier_max_weight.
//
// The plant has its own glider parameters and wind (the sensitivity study perturbs them only) and
// is integrated with RK4 at dt / plant_substeps.

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "updraft/control/thermal_estimator.hpp"
#include "updraft/problems/receding_horizon.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/sqp/riccati_sqp.hpp"

namespace updraft::control {

struct MpcOptions {
  sqp::SqpOptions sqp;                     // max_iterations = SQP iterations per update
  // Real-time iteration (in the style of acados' RTI): one SQP iteration per update whatever
  // sqp.max_iterations says. The plan is then refined by one Newton step (with its line search)
  // per 0.05 s, and successive updates carry the convergence on, shifted.
  bool real_time_iteration = false;
  // With real_time_iteration: the SQP iterations of an update whose shifted plan left the
  // barrier's nominal domain (the bounds were shifted to enclose it and the barrier weight
  // raised; see the barrier management above), in [1, 8]; every other update runs one. One
  // Newton step per update leaves such a plan just inside its shifted bounds, so the next update
  // shifts them again (by shift_margin_mps beyond the plan) and the raised weight stays: on M3
  // the plan's tail ratchets above the 30 m/s bound and 1 shifts the bounds in 834 updates of
  // 1200 (the weight held at its maximum) and loses the core; 2 returns the plan to the nominal
  // domain within a few updates (docs/receding_horizon.md). 1 is the plain one-iteration mode.
  int rti_shifted_iterations = 2;
  double barrier_raise_factor = 2.0;  // > 1
  double barrier_max_weight = 1.0;    // cap on c (>= the nominal weight)
  double barrier_decay = 0.9;         // in (0, 1]: c <- max(c_nominal, decay c) when clear
  double approach_margin_mps = 0.5;   // raise c when the plan is this close to a bound
  double shift_margin_mps = 0.2;      // shifted bound = extreme of the plan -/+ this
  int plant_substeps = 4;             // RK4 sub-steps of the plant per update interval
  // Added to the scenario's bank guess in the first plan. M1 and M3 are mirror-symmetric about
  // y = 0 and start on the axis with bank 0, where dJ/dphi = 0 exactly: without a seed the
  // Newton iterates never turn. The seed does not say how its symmetric start turned.
  double initial_bank_offset_rad = 0.01;
  // Thermal estimation in the closed loop (run_closed_loop): at every update the glider's
  // total-energy vertical wind (thermal_estimator.hpp) with N(0, sensor_noise_mps^2) noise
  // (seeded by sensor_seed) updates a ThermalEstimator whose prior is the controller's model
  // thermal (its first cosine thermal), and the estimate, its centre predicted
  // estimate_lead_s ahead at the estimated centre velocity (the controller's model wind is
  // steady over its horizon), replaces that thermal (and the cost's core) in the controller's
  // model before the update. With exact_measurement_model the plant's wind other than its
  // first cosine thermal (M1-M3: the gradient) is stated as known and its part removed from the
  // measurement (thermal_measurement); without, the filter's model is w = Wz(x, y).
  bool estimate_thermal = false;
  ThermalEstimatorOptions estimator;
  double sensor_noise_mps = 0.1;  // finite, >= 0
  std::uint64_t sensor_seed = 2;
  bool exact_measurement_model = true;
  double estimate_lead_s = 2.0;  // finite, in [0, 60]
  // SQP iterations run per update: 1 with real_time_iteration (rti_shifted_iterations in an
  // update whose bounds were shifted), else sqp.max_iterations. Fewer if an iteration converges
  // or finds no descent.
  int iterations_per_update(bool bounds_shifted = false) const {
    if (!real_time_iteration) return sqp.max_iterations;
    return bounds_shifted ? rti_shifted_iterations : 1;
  }
  int max_iterations_per_update() const {
    return std::max(iterations_per_update(false), iterations_per_update(true));
  }
  // Throws std::invalid_argument "MpcOptions.<field> must be ..., got <value>".
  void validate() const;
};

// What one update did.
struct MpcUpdateInfo {
  sqp::SqpResult sqp;
  double iteration_time_s[8] = {};  // wall time of each SQP iteration (first sqp.iterations)
  bool bounds_shifted = false;
  bool barrier_raised = false;
  double barrier_weight = 0.0;
  double airspeed_lower_mps = 0.0;  // bounds in force for this update
  double plan_min_airspeed_mps = 0.0;
};

class RecedingHorizonController {
 public:
  // The problem's initial state and (h0, V0) are reset by every update. initial_controls fills
  // the first plan (the seed: bank 0, CL = CL max).
  RecedingHorizonController(std::unique_ptr<SoaringStageProblem> problem,
                            const GliderControl2& initial_controls, MpcOptions options);

  // The control to apply at t_0 (the first control of the initial plan).
  GliderControl2 first_control() const { return sqp_.controls()[0]; }
  // One update: x_measured = x(t_k), u_applied = control over [t_k, t_{k+1}]. Returns the control
  // for [t_{k+1}, t_{k+2}]. Does not allocate.
  GliderControl2 update(const GliderState6& x_measured, const GliderControl2& u_applied,
                        MpcUpdateInfo& info);

  const SoaringStageProblem& problem() const { return *problem_; }
  const sqp::RiccatiSqp<8, 2>& sqp() const { return sqp_; }
  // Replaces the model wind's first cosine thermal by `thermal` (its smoothing_m set to the
  // model's) and the cost's core by its centre, between updates. Throws std::invalid_argument
  // if the model has no cosine thermal or the thermal is invalid. Allocates.
  void set_model_thermal(const CosineThermal& thermal);

 private:
  // The plan made feasible for the rate bounds, step by step from u_prev (rate_limited).
  void limit_plan_rates(const GliderControl2& u_prev);

  std::unique_ptr<SoaringStageProblem> problem_;
  MpcOptions options_;
  sqp::RiccatiSqp<8, 2> sqp_;
  double nominal_weight_, weight_;
  double nominal_lower_, nominal_upper_, nominal_gamma_;
  std::vector<StageProblem<8, 2>::VectorX> scratch_states_;
};

// The plant: the "real world" of the sensitivity study.
struct PlantModel {
  GliderParameters glider;
  WindField wind;
  // The first cosine thermal's centre moves at this velocity (m/s, x and y): over update k it is
  // held at its position at the interval's midpoint, (t_k + dt / 2) v from the wind's centre
  // (the moving air's dW/dt is not in the plant's Wdot).
  Eigen::Vector2d thermal_drift_mps = Eigen::Vector2d::Zero();
  // A leaning thermal (the seed's eq 165, x_T(z) and y_T(z); MODELS.md states no form, this is
  // the linear one): the first cosine thermal's centre is offset by h * thermal_lean (m per m of
  // altitude, x and y; |lean| <= kMaxThermalLean) at the glider's altitude h. Over update k the
  // centre is held at the offset for h(t_k) (as the drift, the lean's dWz/dh is not in the
  // plant's Wdot). The offset adds to the drift's.
  static constexpr double kMaxThermalLean = 5.0;
  Eigen::Vector2d thermal_lean = Eigen::Vector2d::Zero();
  // The centre's offset over update k from t_k = k dt at altitude h (m): drift plus lean.
  Eigen::Vector2d thermal_offset(double t_k, double dt, double h) const {
    return (t_k + 0.5 * dt) * thermal_drift_mps + h * thermal_lean;
  }
  bool moving_thermal() const {
    return thermal_drift_mps.squaredNorm() > 0.0 || thermal_lean.squaredNorm() > 0.0;
  }
};

// The estimate at one update and its error against the plant's thermal.
struct EstimateSample {
  double t = 0.0;
  ThermalEstimate estimate;
  ThermalEstimate truth;
  double centre_error_m = 0.0;
};

struct ClosedLoopSample {
  double t = 0.0;
  GliderState6 x = GliderState6::Zero();
  GliderControl2 u = GliderControl2::Zero();  // applied over [t, t + dt]
  Eigen::Vector3d wind = Eigen::Vector3d::Zero();
};

// The controller's plan made at one update: the states it predicts over its horizon.
struct ClosedLoopPlan {
  double t = 0.0;                    // time of the plan's first state (s)
  std::vector<GliderState6> states;  // horizon + 1 states, dt apart
};

struct ClosedLoopResult {
  std::vector<ClosedLoopSample> samples;  // updates + 1 rows: t = 0, dt, ..., duration
  // The plans of the updates at t = 0, T, 2 T, ... (T = the horizon), for figures.
  std::vector<ClosedLoopPlan> plans;
  std::vector<EstimateSample> estimates;  // one per update with MpcOptions::estimate_thermal
  double dt = 0.0;
  int plant_substeps = 1;
  int updates = 0;
  // The controller's previous control at t = 0 (the scenario's guess, z_0 of the first plan):
  // the first flown step is samples[0].u - initial_previous_control.
  GliderControl2 initial_previous_control = GliderControl2::Zero();
  // The rate bounds the controller holds [phidot (rad/s), CLdot (1/s)] (+inf: none).
  Eigen::Vector2d rate_bound = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  std::vector<double> iteration_times_s;  // every SQP iteration
  double wall_time_s = 0.0;               // whole closed loop (controller + plant)
  double cpu_time_s = 0.0;                // the process's CPU time over the closed loop
  double controller_time_s = 0.0;         // controller updates only
  int bound_shifts = 0;
  int barrier_raises = 0;
  int unusable_updates = 0;  // SQP status not usable (the shifted plan was applied instead)
  int no_descent_iterations = 0;
  int full_steps = 0;            // updates whose last SQP iteration accepted alpha = 1
  int line_search_rollouts = 0;  // trial simulations of the SQP line searches (eq 141)
  int iterations = 0;            // SQP iterations over every update
  double max_barrier_weight = 0.0;
  // iterations / updates (0 without updates): with real_time_iteration, 1 plus
  // (rti_shifted_iterations - 1) times the share of updates whose bounds were shifted (less any
  // iteration that converged or found no descent).
  double mean_iterations_per_update() const {
    return updates > 0 ? static_cast<double>(iterations) / updates : 0.0;
  }

  double altitude_gain_m() const;
  double min_airspeed_mps() const;
  double max_airspeed_mps() const;
  // Largest |u_k - u_{k-1}| / dt of [phi (rad/s), CL (1/s)] over every row of samples (the
  // controls of trajectory.csv), u_{-1} = initial_previous_control.
  Eigen::Vector2d max_control_rate() const;
  double max_bank_rate_dps() const;  // max_control_rate()(kPhi) in deg/s
  // max_control_rate()(j) <= rate_bound(j) (j = kPhi, kCL), compared exactly.
  bool rate_bound_held(int j) const;
  double real_time_factor() const;  // simulated time / wall time
  // Simulated time / cpu_time_s: the real-time factor on a machine shared with other jobs (wall
  // time then counts their share of the cores too). With threads = 2 it counts both threads.
  double cpu_real_time_factor() const;
  // First time the plant is within `radius_m` of (xc, yc); -1 if never.
  double entry_time_s(double xc, double yc, double radius_m) const;
  // Mean climb rate (m/s) over [t0, end].
  double mean_climb_rate(double t0) const;
  // Distance of the mean horizontal position over [t0, end] from (xc, yc).
  double center_offset_m(double t0, double xc, double yc) const;
};

// Runs the controller of `controller_scenario` against `plant` for duration_s (rounded to whole
// updates). Throws ScenarioError if the scenario is not a receding-horizon one, and StopRequested
// (updraft/core/stop_request.hpp) before the next update once a stop is requested.
ClosedLoopResult run_closed_loop(const Scenario& controller_scenario, const PlantModel& plant,
                                 double duration_s, const MpcOptions& options);

// The nominal plant of a scenario (its glider and wind).
PlantModel nominal_plant(const Scenario& scenario);

// A realistic warm-started horizon problem, for benchmarks and tests: the controller of
// `scenario` (a receding-horizon one) run for `updates` updates with its own model as the plant;
// `problem` is a copy of its horizon problem at that point (initial state, barrier weight) and
// `plan` its plan (N controls). Throws ScenarioError as run_closed_loop.
// The domain of the soaring cost's boundary function (eq 142) as bounds on the augmented state:
// the airspeed and flight-path limits, every other component unbounded. For a general NLP solver
// on HorizonNlp (the bounds keep it from evaluating the cost outside the barrier's domain).
struct StateBounds8 {
  Eigen::Matrix<double, 8, 1> lower, upper;
};
StateBounds8 barrier_domain_bounds(const SoaringCostOptions& cost);

struct WarmHorizon {
  std::unique_ptr<SoaringStageProblem> problem;
  std::vector<GliderControl2> plan;
};
WarmHorizon warm_horizon(const Scenario& scenario, int updates, const MpcOptions& options = {});

}  // namespace updraft::control

namespace updraft::control {

// Perturbs the plant (the "real world" only; the controller keeps the scenario's model).
// Keys (SI units):
//   glider.mass_kg | glider.wing_area_m2 | glider.air_density_kgpm3 | glider.gravity_mps2
//   glider.cd0                (profile drag; the induced-drag factor k is held fixed)
//   glider.k                  (induced-drag factor; CD0 held fixed: (L/D)max follows)
//   glider.lift_to_drag_max   (CD0 held fixed: k follows)
//   wind.<i>.<field>          (component i of the wind, a field of its type, e.g.
//                              wind.0.x_center_m, wind.1.w_min_mps)
//   thermal.<field>           (the first cosine or Allen thermal)
//   thermal.drift_x_mps, thermal.drift_y_mps   (PlantModel::thermal_drift_mps)
//   thermal.lean_x, thermal.lean_y             (PlantModel::thermal_lean, |value| <= 5)
//   gradient.<field>          (the first wind gradient)
// Fields: cosine_thermal x_center_m y_center_m radius_m strength_mps surrounding_sink_mps
// ellipticity decay; allen_thermal x_center_m y_center_m peak_mps outer_radius_m
// environmental_sink_mps; wind_gradient h_min_m h_max_m w_min_mps w_max_mps shape direction_rad;
// uniform_wind speed_mps direction_rad. The result is validated. Throws std::invalid_argument with
// a one-line message naming the key or the value.
void apply_plant_setting(PlantModel& plant, const std::string& key, double value);
// "key=value".
void apply_plant_setting(PlantModel& plant, const std::string& assignment);
// The value apply_plant_setting(plant, key, value) sets (same keys and units; glider.k is the
// induced-drag factor CD0 and (L/D)max give). Throws std::invalid_argument with apply_plant_setting's
// one-line message for a key it does not take.
double plant_setting_value(const PlantModel& plant, const std::string& key);

}  // namespace updraft::control

namespace updraft::control {

// Sets one setting of the closed loop's thermal estimation from "key=value" (the CLI's
// --estimator). Keys: the ThermalEstimatorOptions fields (particles, likelihood_sigma_mps,
// prior_centre_sigma_m, prior_velocity_sigma_mps, prior_strength_sigma, prior_radius_sigma,
// centre_walk_m_per_sqrt_s, velocity_walk_mps_per_sqrt_s, strength_walk_per_sqrt_s,
// radius_walk_per_sqrt_s, resample_fraction, seed), lead_s (MpcOptions::estimate_lead_s) and
// measurement=exact|plain (MpcOptions::exact_measurement_model). The value is validated with the
// options. Throws std::invalid_argument "--estimator KEY: ..." naming the key and the value.
void apply_estimator_setting(MpcOptions& options, const std::string& assignment);

}  // namespace updraft::control
