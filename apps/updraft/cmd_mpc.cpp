// updraft mpc ID|FILE [--duration S] [--set KEY=VALUE ...] [--plant KEY=VALUE ...]
//                     [--threads N [--worker adaptive|always]] [--rti [--rti-shifted-iterations N]]
//                     [--estimate [--sensor-noise M] [--particles N] [--estimator KEY=VALUE ...]]
//                     [--out DIR]
//                     [--plot] [--quiet|--verbose]: the receding-horizon Riccati-SQP controller
// (paper 3) flying a scenario in closed loop. --set changes the scenario (the controller's model
// and the plant), --plant the plant only (the controller keeps the scenario's model). Writes
// DIR/trajectory.csv, DIR/plans.csv (the controller's plan every horizon, for the figures) and
// DIR/summary.json (default DIR = out/<id>-mpc-<duration>s, then a hash of the --set, --plant,
// --plant-substeps, --rti, --rti-shifted-iterations, --estimate, --sensor-noise, --particles and
// --estimator values given); --plot
// renders the figures of `updraft plot` into DIR afterwards.
//
// summary.json: scenario, duration_s, updates, update_interval_s, plant_substeps, altitude_gain_m,
// wall_time_s, controller_time_s, real_time_factor (simulated s per wall s), cpu_time_s,
// cpu_real_time_factor (simulated s per CPU s of the process), sqp_iterations,
// mean_sqp_iterations_per_update,
// mean/median/max_iteration_time_s, min/max_airspeed_mps, airspeed_bound_mps, the largest flown
// control rates (max_bank_rate_rad_s, max_bank_rate_dps, max_cl_rate_per_s: max |u_k - u_{k-1}| /
// dt over the rows of trajectory.csv, the first from the scenario's guess) with the bounds the
// controller holds (bank_rate_bound_rad_s, bank_rate_bound_dps, cl_rate_bound_per_s) and whether
// each held (bank_rate_bound_held, cl_rate_bound_held: max <= bound, exactly), thermal entry time
// and mean climb after it, cycle centre offset over the last 20 s, barrier statistics, final
// state, plant settings.

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "command.hpp"
#include "common_flags.hpp"
#include "mpc_output.hpp"
#include "output.hpp"
#include "output_folder.hpp"
#include "plot_flight.hpp"
#include "progress.hpp"
#include "updraft/problems/receding_horizon.hpp"

namespace updraft::cli {

std::string closed_loop_csv(const control::ClosedLoopResult& r) {
  CsvWriter csv({"t", "x", "y", "h", "V", "gamma", "psi", "phi", "CL", "Wx", "Wy", "Wz"});
  std::vector<double> row(12);
  for (const auto& s : r.samples) {
    row[0] = s.t;
    for (int i = 0; i < 6; ++i) row[1 + i] = s.x(i);
    row[7] = s.u(kPhi);
    row[8] = s.u(kCL);
    for (int i = 0; i < 3; ++i) row[9 + i] = s.wind(i);
    csv.row(row);
  }
  return csv.text();
}

nlohmann::ordered_json closed_loop_summary(const Scenario& s, const control::ClosedLoopResult& r) {
  std::vector<double> it = r.iteration_times_s;
  double mean = 0.0, median = 0.0, mx = 0.0;
  if (!it.empty()) {
    for (double v : it) mean += v;
    mean /= it.size();
    mx = *std::max_element(it.begin(), it.end());
    std::nth_element(it.begin(), it.begin() + it.size() / 2, it.end());
    median = it[it.size() / 2];
  }
  const SoaringCostOptions c = soaring_cost_options(s);
  double radius = 30.0;
  for (const auto& w : s.wind.components())
    if (const auto* ct = std::get_if<CosineThermal>(&w)) {
      radius = ct->radius_m;
      break;
    }
  const double entry = r.entry_time_s(c.core_x_m, c.core_y_m, radius);
  const double tend = r.samples.empty() ? 0.0 : r.samples.back().t;
  nlohmann::ordered_json j;
  j["scenario"] = s.id;
  j["source"] = s.source;
  j["duration_s"] = tend;
  j["updates"] = r.updates;
  j["update_interval_s"] = r.dt;
  j["plant_substeps"] = r.plant_substeps;
  j["altitude_gain_m"] = r.altitude_gain_m();
  j["wall_time_s"] = r.wall_time_s;
  j["controller_time_s"] = r.controller_time_s;
  j["real_time_factor"] = r.real_time_factor();
  j["cpu_time_s"] = r.cpu_time_s;
  j["cpu_real_time_factor"] = r.cpu_real_time_factor();
  j["sqp_iterations"] = r.iterations;
  j["mean_sqp_iterations_per_update"] = r.mean_iterations_per_update();
  j["mean_iteration_time_s"] = mean;
  j["median_iteration_time_s"] = median;
  j["max_iteration_time_s"] = mx;
  j["min_airspeed_mps"] = r.min_airspeed_mps();
  j["max_airspeed_mps"] = r.max_airspeed_mps();
  j["airspeed_bound_mps"] = s.airspeed_min_mps;
  const Eigen::Vector2d rate = r.max_control_rate();
  constexpr double kDegPerRad = 180.0 / std::numbers::pi;
  j["max_bank_rate_rad_s"] = rate(kPhi);
  j["max_bank_rate_dps"] = rate(kPhi) * kDegPerRad;
  j["max_cl_rate_per_s"] = rate(kCL);
  j["bank_rate_bound_rad_s"] = r.rate_bound(kPhi);
  j["bank_rate_bound_dps"] = r.rate_bound(kPhi) * kDegPerRad;
  j["cl_rate_bound_per_s"] = r.rate_bound(kCL);
  j["bank_rate_bound_held"] = r.rate_bound_held(kPhi);
  j["cl_rate_bound_held"] = r.rate_bound_held(kCL);
  j["thermal_entry_time_s"] = entry;
  j["mean_climb_after_entry_mps"] = entry >= 0.0 ? r.mean_climb_rate(entry) : 0.0;
  j["mean_climb_last_20s_mps"] = r.mean_climb_rate(std::max(0.0, tend - 20.0));
  j["cycle_center_offset_last_20s_m"] =
      r.center_offset_m(std::max(0.0, tend - 20.0), c.core_x_m, c.core_y_m);
  j["bound_shifts"] = r.bound_shifts;
  j["barrier_raises"] = r.barrier_raises;
  j["max_barrier_weight"] = r.max_barrier_weight;
  j["unusable_updates"] = r.unusable_updates;
  j["no_descent_updates"] = r.no_descent_iterations;
  j["line_search_rollouts"] = r.line_search_rollouts;
  j["model_wind_smoothing_m"] = s.receding_horizon.model_wind_smoothing_m;
  if (!r.samples.empty()) {
    const auto& x = r.samples.back().x;
    j["final_state"] = {{"x_m", x(kX)},   {"y_m", x(kY)},           {"h_m", x(kH)},
                        {"V_mps", x(kV)}, {"gamma_rad", x(kGamma)}, {"psi_rad", x(kPsi)}};
  }
  return j;
}

namespace {

// The longest closed-loop flight --duration accepts: one day of simulated time.
constexpr double kMaxMpcDurationS = 86400.0;

struct MpcCliOptions {
  std::string scenario;
  std::optional<double> duration;     // --duration; unset: the scenario's
  std::vector<std::string> settings;  // --set
  std::vector<std::string> plant;     // --plant
  std::string out;
  int substeps = 4;
  int threads = 1;
  std::optional<std::string> worker;  // --worker adaptive|always, with two threads
  const CLI::App* command = nullptr;
  bool plot = false;
  bool rti = false;                           // --rti: one SQP iteration per update
  std::optional<int> rti_shifted_iterations;  // --rti-shifted-iterations, with --rti
  bool estimate = false;
  std::optional<double> sensor_noise;  // --sensor-noise (m/s), with --estimate
  std::optional<int> particles;        // --particles, with --estimate
  std::vector<std::string> estimator;  // --estimator KEY=VALUE, with --estimate
};

// The SQP uses at most two threads (a worker computes the stage derivatives' forward sweeps
// ahead of the backward sweep).
constexpr int kMaxSqpThreads = 2;

// estimate.csv: the thermal estimate and the plant's thermal at every update.
std::string estimate_csv(const control::ClosedLoopResult& r) {
  CsvWriter csv({"t", "x_center_est", "y_center_est", "strength_est", "radius_est", "x_center",
                 "y_center", "strength", "radius", "centre_error"});
  std::vector<double> row(10);
  for (const auto& e : r.estimates) {
    row = {e.t,
           e.estimate.x_center_m,
           e.estimate.y_center_m,
           e.estimate.strength_mps,
           e.estimate.radius_m,
           e.truth.x_center_m,
           e.truth.y_center_m,
           e.truth.strength_mps,
           e.truth.radius_m,
           e.centre_error_m};
    csv.row(row);
  }
  return csv.text();
}

// summary.json's "estimation": the centre error at whole seconds and its final and mean values.
nlohmann::ordered_json estimation_summary(const control::ClosedLoopResult& r,
                                          const control::MpcOptions& mo) {
  nlohmann::ordered_json j;
  j["sensor_noise_mps"] = mo.sensor_noise_mps;
  j["particles"] = mo.estimator.particles;
  j["likelihood_sigma_mps"] = mo.estimator.likelihood_sigma_mps;
  j["prior_velocity_sigma_mps"] = mo.estimator.prior_velocity_sigma_mps;
  j["velocity_walk_mps_per_sqrt_s"] = mo.estimator.velocity_walk_mps_per_sqrt_s;
  j["lead_s"] = mo.estimate_lead_s;
  j["measurement"] = mo.exact_measurement_model ? "exact" : "plain";
  nlohmann::ordered_json t = nlohmann::ordered_json::array(), err = t;
  double sum = 0.0;
  const int per_second = std::max(1, static_cast<int>(std::llround(1.0 / r.dt)));
  for (std::size_t k = 0; k < r.estimates.size(); ++k) {
    sum += r.estimates[k].centre_error_m;
    if (k % per_second == 0) {
      t.push_back(r.estimates[k].t);
      err.push_back(r.estimates[k].centre_error_m);
    }
  }
  j["t_s"] = t;
  j["centre_error_m"] = err;
  if (!r.estimates.empty()) {
    const auto& last = r.estimates.back();
    j["final_centre_error_m"] = last.centre_error_m;
    j["mean_centre_error_m"] = sum / r.estimates.size();
    j["final_estimate"] = {{"x_center_m", last.estimate.x_center_m},
                           {"y_center_m", last.estimate.y_center_m},
                           {"strength_mps", last.estimate.strength_mps},
                           {"radius_m", last.estimate.radius_m},
                           {"vx_center_mps", last.estimate.vx_center_mps},
                           {"vy_center_mps", last.estimate.vy_center_mps}};
  }
  return j;
}

int mpc(const MpcCliOptions& opt) {
  if (opt.duration &&
      !(std::isfinite(*opt.duration) && *opt.duration > 0.0 && *opt.duration <= kMaxMpcDurationS)) {
    throw UsageError(fmt::format("--duration must be a finite number of seconds in (0, {}], got {}",
                                 kMaxMpcDurationS, *opt.duration));
  }
  check_core_count("--threads", opt.threads);
  Scenario scenario = load_scenario(opt.scenario);
  if (scenario.kind != ScenarioKind::kRecedingHorizon) {
    throw UsageError("mpc: scenario " + scenario.id + " is a " + to_string(scenario.kind) +
                     " problem (expected receding_horizon: M1, M2, M3)");
  }
  const double duration = opt.duration.value_or(scenario.receding_horizon.duration_s);
  if (!std::isfinite(duration) || duration <= 0.0)
    throw UsageError(fmt::format("--duration must be > 0, got {}", duration));
  apply_scenario_settings(scenario, opt.settings);
  control::PlantModel plant = control::nominal_plant(scenario);
  apply_plant_settings(plant, opt.plant, "--plant");
  if (!opt.estimate && (opt.sensor_noise || opt.particles))
    throw UsageError("mpc: --sensor-noise and --particles need --estimate");
  if (!opt.estimate && !opt.estimator.empty())
    throw UsageError("mpc: --estimator needs --estimate");
  control::MpcOptions mo;
  mo.estimate_thermal = opt.estimate;
  if (opt.sensor_noise) {
    if (!(std::isfinite(*opt.sensor_noise) && *opt.sensor_noise >= 0.0))
      throw UsageError(fmt::format("--sensor-noise must be a finite number of m/s >= 0, got {}",
                                   *opt.sensor_noise));
    mo.sensor_noise_mps = *opt.sensor_noise;
  }
  if (opt.particles) {
    if (*opt.particles < 10 || *opt.particles > 1000000)
      throw UsageError(fmt::format("--particles must be in [10, 1000000], got {}", *opt.particles));
    mo.estimator.particles = *opt.particles;
  }
  for (const std::string& setting : opt.estimator) {
    try {
      control::apply_estimator_setting(mo, setting);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  mo.plant_substeps = opt.substeps;
  mo.sqp.threads = std::min(resolved_threads(opt.threads), kMaxSqpThreads);
  if (opt.worker) {
    if (*opt.worker != "adaptive" && *opt.worker != "always")
      throw UsageError(fmt::format("--worker must be adaptive or always, got {}", *opt.worker));
    if (mo.sqp.threads < 2)
      throw UsageError(fmt::format("mpc: --worker needs two SQP threads (--threads {} gives {})",
                                   opt.threads, mo.sqp.threads));
    mo.sqp.adaptive_threads = *opt.worker == "adaptive";
  }
  mo.real_time_iteration = opt.rti;
  if (opt.rti_shifted_iterations) {
    if (!opt.rti) throw UsageError("mpc: --rti-shifted-iterations needs --rti");
    if (*opt.rti_shifted_iterations < 1 || *opt.rti_shifted_iterations > 8)
      throw UsageError(fmt::format("--rti-shifted-iterations must be in [1, 8], got {}",
                                   *opt.rti_shifted_iterations));
    mo.rti_shifted_iterations = *opt.rti_shifted_iterations;
  }
  std::string out = opt.out;
  if (out.empty()) {
    out = default_output_dir(
        fmt::format("{}-mpc-{:g}s", scenario.id, duration),
        given_option_values(*opt.command, {"--set", "--plant", "--plant-substeps", "--rti",
                                           "--rti-shifted-iterations", "--estimate",
                                           "--sensor-noise", "--particles", "--estimator"}));
  }
  check_output_dir(out, "--out");
  OutputTransaction files(out);
  control::ClosedLoopResult r;
  {
    ProgressLine progress(fmt::format("mpc {} ({:g} s of flight)", scenario.id, duration));
    r = control::run_closed_loop(scenario, plant, duration, mo);
  }
  for (const auto& s : r.samples)
    if (!s.x.allFinite()) throw NumericalError("mpc: the closed loop produced a non-finite state");
  nlohmann::ordered_json summary = closed_loop_summary(scenario, r);
  summary["threads"] = mo.sqp.threads;
  if (mo.sqp.threads == 2) summary["worker"] = mo.sqp.adaptive_threads ? "adaptive" : "always";
  summary["real_time_iteration"] = opt.rti;
  summary["sqp_iterations_per_update"] = mo.iterations_per_update();
  if (opt.rti) summary["rti_shifted_iterations"] = mo.rti_shifted_iterations;
  summary["scenario_settings"] = opt.settings;
  summary["plant_settings"] = opt.plant;
  summary["files"] = {"trajectory.csv", "plans.csv", "summary.json"};
  if (opt.estimate) {
    summary["estimation"] = estimation_summary(r, mo);
    summary["files"].push_back("estimate.csv");
    files.add("estimate.csv", estimate_csv(r));
  }
  files.add("trajectory.csv", closed_loop_csv(r));
  files.add("plans.csv", closed_loop_plans_csv(r));
  files.add("summary.json", json_text(summary));
  files.commit();
  fmt::print("{}: {} updates of {:.3g} s, altitude gain {:.4g} m, airspeed {:.3g} .. {:.3g} m/s\n",
             scenario.id, r.updates, r.dt, r.altitude_gain_m(), r.min_airspeed_mps(),
             r.max_airspeed_mps());
  fmt::print(
      "  SQP iteration median {:.3g} ms, max {:.3g} ms, {:.4g} per update; real-time factor "
      "{:.3g} (wall), {:.3g} (CPU)\n",
      summary["median_iteration_time_s"].get<double>() * 1e3,
      summary["max_iteration_time_s"].get<double>() * 1e3, r.mean_iterations_per_update(),
      r.real_time_factor(), r.cpu_real_time_factor());
  const auto held = [](bool h) { return h ? "held" : "VIOLATED"; };
  fmt::print(
      "  max bank rate {:.4g} deg/s ({:.4g} rad/s; bound {:.4g} deg/s {}), max CL rate {:.4g} 1/s "
      "(bound {:.4g} 1/s {})\n",
      summary["max_bank_rate_dps"].get<double>(), summary["max_bank_rate_rad_s"].get<double>(),
      summary["bank_rate_bound_dps"].get<double>(), held(r.rate_bound_held(kPhi)),
      summary["max_cl_rate_per_s"].get<double>(), summary["cl_rate_bound_per_s"].get<double>(),
      held(r.rate_bound_held(kCL)));
  if (opt.estimate && !r.estimates.empty()) {
    fmt::print("  thermal estimate: centre error {:.3g} m at the end, {:.3g} m on average\n",
               r.estimates.back().centre_error_m,
               summary["estimation"]["mean_centre_error_m"].get<double>());
  }
  fmt::print("  wrote {}/trajectory.csv, {}/plans.csv, {}/summary.json\n", out, out, out);
  if (opt.plot) plot_flight_after_run(out, scenario);
  return kExitOk;
}

}  // namespace

void add_mpc_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "mpc", "Fly a receding-horizon scenario with the Riccati-SQP controller in closed loop");
  auto opt = std::make_shared<MpcCliOptions>();
  opt->command = cmd;
  cmd->add_option("scenario", opt->scenario, "Builtin id (M1, M2, M3) or a scenario file")
      ->required();
  cmd->add_option("--duration", opt->duration,
                  "Simulated time in s, in (0, 86400] (default: the scenario's)")
      ->type_name("S");
  add_set_flag(*cmd, opt->settings);
  cmd->add_option("--plant", opt->plant,
                  "Change a value of the simulated plant only: the keys of --set and "
                  "thermal.drift_x_mps, thermal.drift_y_mps, thermal.lean_x, thermal.lean_y "
                  "(repeatable)")
      ->type_name("KEY=VALUE")
      ->take_all();
  cmd->add_option("--plant-substeps", opt->substeps, "RK4 sub-steps of the plant per update")
      ->type_name("N")
      ->check(CLI::Range(1, 1000));
  add_threads_flag(*cmd, opt->threads, "SQP threads, at most 2 used (same result)");
  cmd->add_option("--worker", opt->worker,
                  "With two threads: adaptive (default: the second thread works only while it "
                  "is measured to make the iterations faster) or always")
      ->type_name("adaptive|always");
  cmd->add_flag("--rti", opt->rti,
                "Real-time iteration: one SQP iteration per update instead of two (a second "
                "where the plan left the airspeed or flight-path bounds)");
  cmd->add_option("--rti-shifted-iterations", opt->rti_shifted_iterations,
                  "With --rti: SQP iterations of an update whose plan left the bounds, in [1, 8] "
                  "(default 2; 1: one iteration in every update)")
      ->type_name("N");
  cmd->add_flag("--estimate", opt->estimate,
                "Estimate the thermal online (particle filter on total-energy vertical-wind "
                "measurements) and feed it to the controller's model; writes estimate.csv");
  cmd->add_option("--sensor-noise", opt->sensor_noise,
                  "With --estimate: standard deviation of the vertical-wind measurement noise, "
                  "m/s (default 0.1)")
      ->type_name("M");
  cmd->add_option("--particles", opt->particles,
                  "With --estimate: particles of the filter, in [10, 1000000] (default 4000)")
      ->type_name("N");
  cmd->add_option("--estimator", opt->estimator,
                  "With --estimate: a filter setting, repeatable: a ThermalEstimatorOptions "
                  "field, lead_s (s the centre is predicted ahead, default 2) or "
                  "measurement=exact|plain (docs/receding_horizon.md)")
      ->type_name("KEY=VALUE")
      ->take_all();
  add_out_flag(*cmd, opt->out, "out/<id>-mpc-<duration>s...");
  add_plot_flags(*cmd, opt->plot);
  add_verbosity_flags(*cmd);
  cmd->callback([&run, opt] { run = [opt] { return mpc(*opt); }; });
}

}  // namespace updraft::cli
