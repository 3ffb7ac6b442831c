#include "updraft/control/mpc.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include "updraft/core/stop_request.hpp"

namespace updraft::control {

namespace {

[[noreturn]] void bad(const char* field, const char* req, double v) {
  std::ostringstream s;
  s << "MpcOptions." << field << " must be " << req << ", got " << v;
  throw std::invalid_argument(s.str());
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// CPU time of the process (every thread), in s.
double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

const CosineThermal* first_cosine_thermal(const WindField& wind) {
  for (const WindComponent& c : wind.components())
    if (const auto* ct = std::get_if<CosineThermal>(&c)) return ct;
  return nullptr;
}

// `wind` with its first cosine thermal's centre moved by d (m).
WindField moved_thermal(const WindField& wind, const Eigen::Vector2d& d) {
  std::vector<WindComponent> components = wind.components();
  for (WindComponent& c : components) {
    if (auto* ct = std::get_if<CosineThermal>(&c)) {
      ct->x_center_m += d(0);
      ct->y_center_m += d(1);
      break;
    }
  }
  return WindField(std::move(components));
}

}  // namespace

void MpcOptions::validate() const {
  sqp.validate();
  if (sqp.max_iterations > 8)
    bad("sqp.max_iterations", "<= 8 for the controller", sqp.max_iterations);
  if (!(barrier_raise_factor > 1.0) || !std::isfinite(barrier_raise_factor))
    bad("barrier_raise_factor", "finite and > 1", barrier_raise_factor);
  if (!(barrier_max_weight > 0.0) || !std::isfinite(barrier_max_weight))
    bad("barrier_max_weight", "finite and > 0", barrier_max_weight);
  if (!(barrier_decay > 0.0 && barrier_decay <= 1.0))
    bad("barrier_decay", "in (0, 1]", barrier_decay);
  if (!(approach_margin_mps >= 0.0) || !std::isfinite(approach_margin_mps))
    bad("approach_margin_mps", "finite and >= 0", approach_margin_mps);
  if (!(shift_margin_mps > 0.0) || !std::isfinite(shift_margin_mps))
    bad("shift_margin_mps", "finite and > 0", shift_margin_mps);
  if (rti_shifted_iterations < 1 || rti_shifted_iterations > 8)
    bad("rti_shifted_iterations", "in [1, 8]", rti_shifted_iterations);
  if (plant_substeps < 1) bad("plant_substeps", ">= 1", plant_substeps);
  if (!std::isfinite(initial_bank_offset_rad))
    bad("initial_bank_offset_rad", "finite", initial_bank_offset_rad);
  if (!(sensor_noise_mps >= 0.0) || !std::isfinite(sensor_noise_mps))
    bad("sensor_noise_mps", "finite and >= 0", sensor_noise_mps);
  if (!(estimate_lead_s >= 0.0 && estimate_lead_s <= 60.0))
    bad("estimate_lead_s", "in [0, 60]", estimate_lead_s);
  estimator.validate();
}

RecedingHorizonController::RecedingHorizonController(std::unique_ptr<SoaringStageProblem> problem,
                                                     const GliderControl2& initial_controls,
                                                     MpcOptions options)
    : problem_(std::move(problem)),
      options_(options),
      sqp_((options.validate(), *problem_), options.sqp) {
  nominal_weight_ = problem_->cost_options().barrier_weight;
  if (!(options_.barrier_max_weight >= nominal_weight_))
    bad("barrier_max_weight", ">= the nominal barrier weight", options_.barrier_max_weight);
  weight_ = nominal_weight_;
  nominal_lower_ = problem_->cost_options().airspeed_min_mps;
  nominal_upper_ = problem_->cost_options().airspeed_max_mps;
  nominal_gamma_ = problem_->cost_options().flight_path_max_rad;
  for (auto& u : sqp_.controls()) u = initial_controls;
  limit_plan_rates(problem_->initial_state().tail<2>());
  scratch_states_.assign(problem_->horizon() + 1, StageProblem<8, 2>::VectorX::Zero());
}

GliderControl2 RecedingHorizonController::update(const GliderState6& x_measured,
                                                 const GliderControl2& u_applied,
                                                 MpcUpdateInfo& info) {
  info = MpcUpdateInfo{};
  sqp_.settle();  // the worker stops following the last trial before the problem changes
  SoaringStageProblem& pr = *problem_;
  // Predict x(t_{k+1}) with the controller's model and the control being applied.
  GliderState6 x_pred;
  pr.model().step(x_measured, u_applied, x_pred);
  pr.set_initial_state(x_pred, u_applied);
  sqp_.shift_controls();
  limit_plan_rates(u_applied);

  pr.set_airspeed_bounds(nominal_lower_, nominal_upper_);
  pr.set_barrier_weight(weight_);
  const double gamma_nominal = nominal_gamma_;
  pr.set_flight_path_bound(gamma_nominal);
  double cost = sqp_.rollout();
  const int n = pr.horizon();
  double vmin = std::numeric_limits<double>::infinity(), vmax = -vmin, gabs = 0.0;
  if (std::isfinite(cost)) {
    const auto& xs = sqp_.states();
    for (int i = 1; i <= n; ++i) {
      vmin = std::min(vmin, xs[i](kV));
      vmax = std::max(vmax, xs[i](kV));
    }
  } else {
    // The shifted plan leaves the barrier's domain: simulate it regardless, shift the bounds to
    // enclose it and raise the barrier weight.
    auto& xs = scratch_states_;
    xs[0] = pr.initial_state();
    for (int i = 0; i < n; ++i) {
      pr.dynamics(i, xs[i], sqp_.controls()[i], xs[i + 1]);
      vmin = std::min(vmin, xs[i + 1](kV));
      vmax = std::max(vmax, xs[i + 1](kV));
      gabs = std::max(gabs, std::abs(xs[i + 1](kGamma)));
    }
    // Shift the flight-path bound too (beyond 90 deg if the plan loops: the boundary function
    // then only keeps the iterate's excursion from growing).
    if (gabs >= gamma_nominal) pr.set_flight_path_bound(gabs + 0.05);
    const double lower = std::min(nominal_lower_, vmin - options_.shift_margin_mps);
    const double upper = std::max(nominal_upper_, vmax + options_.shift_margin_mps);
    pr.set_airspeed_bounds(lower, upper);
    weight_ = std::min(weight_ * options_.barrier_raise_factor, options_.barrier_max_weight);
    pr.set_barrier_weight(weight_);
    info.bounds_shifted = true;
    info.barrier_raised = true;
    cost = sqp_.rollout();
  }
  if (!info.bounds_shifted) {
    const double margin = std::min(vmin - nominal_lower_, nominal_upper_ - vmax);
    const double rollout_weight = weight_;
    if (margin < options_.approach_margin_mps) {
      weight_ = std::min(weight_ * options_.barrier_raise_factor, options_.barrier_max_weight);
      info.barrier_raised = true;
    } else {
      weight_ = std::max(nominal_weight_, weight_ * options_.barrier_decay);
    }
    // Same states, new barrier weight (with the weight unchanged, at its nominal value or its
    // maximum, the rollout's cost is already that cost, to the last bit).
    if (weight_ != rollout_weight) {
      pr.set_barrier_weight(weight_);
      cost = sqp_.evaluate_cost();
    }
  }
  info.barrier_weight = weight_;
  info.airspeed_lower_mps = pr.cost_options().airspeed_min_mps;
  info.plan_min_airspeed_mps = vmin;

  sqp::SqpResult& res = info.sqp;
  res.initial_cost = cost;
  res.cost = cost;
  if (!std::isfinite(cost)) {
    res.status = sqp::SqpStatus::kInfeasibleStart;
    return sqp_.controls()[0];
  }
  res.status = sqp::SqpStatus::kMaxIterations;
  const int iters = options_.iterations_per_update(info.bounds_shifted);
  for (int k = 0; k < iters; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const sqp::SqpStatus s = sqp_.iterate(res);
    info.iteration_time_s[k] = seconds_since(t0);
    ++res.iterations;
    res.cost = sqp_.cost();
    if (s != sqp::SqpStatus::kMaxIterations) {
      res.status = s;
      break;
    }
  }
  return sqp_.controls()[0];
}

void RecedingHorizonController::set_model_thermal(const CosineThermal& thermal) {
  sqp_.settle();  // the worker stops reading the dynamics first
  std::vector<WindComponent> components = problem_->model().wind().components();
  for (WindComponent& c : components) {
    if (auto* ct = std::get_if<CosineThermal>(&c)) {
      CosineThermal t = thermal;
      t.smoothing_m = ct->smoothing_m;
      *ct = t;
      problem_->set_wind(WindField(std::move(components)), t.x_center_m, t.y_center_m);
      return;
    }
  }
  throw std::invalid_argument("RecedingHorizonController: the model wind has no cosine thermal");
}

void RecedingHorizonController::limit_plan_rates(const GliderControl2& u_prev) {
  const SoaringStageProblem& pr = *problem_;
  std::vector<StageProblem<8, 2>::VectorU>& plan = sqp_.controls();
  GliderControl2 prev = u_prev;
  for (auto& u : plan) {
    u = pr.rate_limited(u, prev);
    prev = u;
  }
}

double ClosedLoopResult::altitude_gain_m() const {
  if (samples.empty()) return 0.0;
  return samples.back().x(kH) - samples.front().x(kH);
}
double ClosedLoopResult::min_airspeed_mps() const {
  double v = std::numeric_limits<double>::infinity();
  for (const auto& s : samples) v = std::min(v, s.x(kV));
  return v;
}
double ClosedLoopResult::max_airspeed_mps() const {
  double v = -std::numeric_limits<double>::infinity();
  for (const auto& s : samples) v = std::max(v, s.x(kV));
  return v;
}
Eigen::Vector2d ClosedLoopResult::max_control_rate() const {
  Eigen::Vector2d r = Eigen::Vector2d::Zero();
  GliderControl2 prev = initial_previous_control;
  for (const auto& s : samples) {
    for (int j = 0; j < 2; ++j) r(j) = std::max(r(j), std::abs(s.u(j) - prev(j)) / dt);
    prev = s.u;
  }
  return r;
}
double ClosedLoopResult::max_bank_rate_dps() const {
  return max_control_rate()(kPhi) * 180.0 / std::numbers::pi;
}
bool ClosedLoopResult::rate_bound_held(int j) const {
  return max_control_rate()(j) <= rate_bound(j);
}
double ClosedLoopResult::real_time_factor() const {
  const double sim = updates * dt;
  return wall_time_s > 0.0 ? sim / wall_time_s : 0.0;
}
double ClosedLoopResult::cpu_real_time_factor() const {
  const double sim = updates * dt;
  return cpu_time_s > 0.0 ? sim / cpu_time_s : 0.0;
}
double ClosedLoopResult::entry_time_s(double xc, double yc, double radius_m) const {
  for (const auto& s : samples) {
    if (std::hypot(s.x(kX) - xc, s.x(kY) - yc) <= radius_m) return s.t;
  }
  return -1.0;
}
double ClosedLoopResult::mean_climb_rate(double t0) const {
  for (const auto& s : samples) {
    if (s.t >= t0 - 1e-9) {
      const double span = samples.back().t - s.t;
      return span > 0.0 ? (samples.back().x(kH) - s.x(kH)) / span : 0.0;
    }
  }
  return 0.0;
}
double ClosedLoopResult::center_offset_m(double t0, double xc, double yc) const {
  double sx = 0.0, sy = 0.0;
  int n = 0;
  for (const auto& s : samples) {
    if (s.t >= t0 - 1e-9) {
      sx += s.x(kX);
      sy += s.x(kY);
      ++n;
    }
  }
  if (n == 0) return 0.0;
  return std::hypot(sx / n - xc, sy / n - yc);
}

PlantModel nominal_plant(const Scenario& scenario) { return {scenario.glider, scenario.wind}; }

StateBounds8 barrier_domain_bounds(const SoaringCostOptions& cost) {
  const double inf = std::numeric_limits<double>::infinity();
  StateBounds8 b{Eigen::Matrix<double, 8, 1>::Constant(-inf),
                 Eigen::Matrix<double, 8, 1>::Constant(inf)};
  b.lower(kV) = cost.airspeed_min_mps;
  b.upper(kV) = cost.airspeed_max_mps;
  b.lower(kGamma) = -cost.flight_path_max_rad;
  b.upper(kGamma) = cost.flight_path_max_rad;
  return b;
}

WarmHorizon warm_horizon(const Scenario& scenario, int updates, const MpcOptions& options) {
  options.validate();
  WarmHorizon out;
  out.problem = make_soaring_problem(scenario);
  GliderControl2 first = scenario.receding_horizon.guess_controls;
  first(kPhi) += options.initial_bank_offset_rad;
  RecedingHorizonController ctrl(make_soaring_problem(scenario), first, options);
  GliderState6 x = scenario.receding_horizon.start_state.head<6>();
  GliderControl2 u = ctrl.first_control();
  MpcUpdateInfo info;
  for (int k = 0; k < updates; ++k) {
    const GliderControl2 next = ctrl.update(x, u, info);
    GliderState6 xn;
    ctrl.problem().model().step(x, u, xn);
    x = xn;
    u = next;
  }
  out.problem->set_initial_state(ctrl.problem().initial_state().head<6>(),
                                 ctrl.problem().initial_state().tail<2>());
  out.problem->set_barrier_weight(ctrl.problem().cost_options().barrier_weight);
  out.plan.assign(ctrl.sqp().controls().begin(), ctrl.sqp().controls().end());
  return out;
}

ClosedLoopResult run_closed_loop(const Scenario& sc, const PlantModel& plant, double duration_s,
                                 const MpcOptions& options) {
  options.validate();
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = process_cpu_seconds();
  std::unique_ptr<SoaringStageProblem> problem = make_soaring_problem(sc);
  const RecedingHorizonSpec& rh = sc.receding_horizon;
  const double dt = rh.update_interval_s;
  GliderStepModel plant_step(plant.glider, plant.wind, dt, options.plant_substeps);
  const CosineThermal* plant_thermal = first_cosine_thermal(plant.wind);
  const bool drifting = plant.moving_thermal();
  if (drifting && !plant_thermal)
    throw std::invalid_argument(
        "run_closed_loop: a thermal drift or lean needs a cosine thermal in the plant");
  WindField plant_wind = plant.wind;  // the moving plant thermal's wind over the current update
  GliderControl2 first = rh.guess_controls;
  first(kPhi) += options.initial_bank_offset_rad;
  RecedingHorizonController ctrl(std::move(problem), first, options);

  ClosedLoopResult out;
  out.dt = dt;
  out.plant_substeps = options.plant_substeps;
  out.initial_previous_control = ctrl.problem().initial_state().tail<2>();
  out.rate_bound = ctrl.problem().cost_options().rate_max;
  const int updates = std::max(0, static_cast<int>(std::llround(duration_s / dt)));
  out.updates = updates;
  out.samples.reserve(updates + 1);
  out.iteration_times_s.reserve(static_cast<std::size_t>(updates) *
                                options.max_iterations_per_update());

  std::unique_ptr<ThermalEstimator> estimator;
  WindField known_wind;  // the wind stated as known (exact_measurement_model)
  std::mt19937_64 sensor_rng(options.sensor_seed);
  std::normal_distribution<double> sensor_noise(0.0, 1.0);
  if (options.estimate_thermal) {
    const CosineThermal* model_thermal = first_cosine_thermal(ctrl.problem().model().wind());
    if (!model_thermal || !plant_thermal)
      throw std::invalid_argument(
          "run_closed_loop: thermal estimation needs a cosine thermal in the model and the plant");
    estimator = std::make_unique<ThermalEstimator>(*model_thermal, options.estimator);
    if (options.exact_measurement_model) known_wind = without_first_cosine_thermal(plant.wind);
    out.estimates.reserve(updates);
  }

  GliderState6 x = rh.start_state.head<6>();
  GliderControl2 u = ctrl.first_control();
  MpcUpdateInfo info;
  for (int k = 0; k <= updates; ++k) {
    if (drifting) {  // the plant's thermal over [t_k, t_{k+1}]
      plant_wind = moved_thermal(plant.wind, plant.thermal_offset(k * dt, dt, x(kH)));
      plant_step = GliderStepModel(plant.glider, plant_wind, dt, options.plant_substeps);
    }
    ClosedLoopSample s;
    s.t = k * dt;
    s.x = x;
    s.u = u;
    s.wind = plant_wind.evaluate<double>(x.head<3>(), 0.0).velocity;
    out.samples.push_back(s);
    if (k == updates) break;
    if (!x.allFinite()) break;
    if (stop_requested()) {
      std::ostringstream where;
      where << "closed loop stopped at t = " << s.t << " s of " << updates * dt << " s";
      throw StopRequested(where.str());
    }
    const auto t0 = std::chrono::steady_clock::now();
    if (estimator) {
      // The glider measures its total-energy vertical wind at x(t_k) under u_k.
      GliderState6 xdot;
      glider_dynamics<double>(plant.glider, plant_wind, 0.0, x, u, xdot);
      const double w = total_energy_vertical_wind(ctrl.problem().model().glider(), x, u, xdot) +
                       options.sensor_noise_mps * sensor_noise(sensor_rng);
      if (options.exact_measurement_model) {
        estimator->update(
            thermal_measurement(ctrl.problem().model().glider(), known_wind, x, xdot, w),
            k == 0 ? 0.0 : dt);
      } else {
        estimator->update(x(kX), x(kY), w, k == 0 ? 0.0 : dt);
      }
      ctrl.set_model_thermal(estimator->thermal_at(options.estimate_lead_s));
      const CosineThermal& truth = *first_cosine_thermal(plant_wind);
      EstimateSample e;
      e.t = s.t;
      e.estimate = estimator->estimate();
      e.truth = {truth.x_center_m, truth.y_center_m, truth.strength_mps, truth.radius_m,
                 plant.thermal_drift_mps(0), plant.thermal_drift_mps(1)};
      e.centre_error_m = std::hypot(e.estimate.x_center_m - e.truth.x_center_m,
                                    e.estimate.y_center_m - e.truth.y_center_m);
      out.estimates.push_back(e);
    }
    const GliderControl2 u_next = ctrl.update(x, u, info);
    out.controller_time_s += seconds_since(t0);
    if (k % ctrl.problem().horizon() == 0) {
      ClosedLoopPlan& plan = out.plans.emplace_back();
      plan.t = (k + 1) * dt;
      for (const auto& xs : ctrl.sqp().states()) plan.states.push_back(xs.head<6>());
    }
    for (int i = 0; i < info.sqp.iterations; ++i)
      out.iteration_times_s.push_back(info.iteration_time_s[i]);
    out.iterations += info.sqp.iterations;
    out.bound_shifts += info.bounds_shifted;
    out.barrier_raises += info.barrier_raised;
    out.unusable_updates += !info.sqp.usable();
    out.no_descent_iterations += info.sqp.status == sqp::SqpStatus::kNoDescent;
    out.max_barrier_weight = std::max(out.max_barrier_weight, info.barrier_weight);
    if (info.sqp.last_alpha == 1.0) ++out.full_steps;
    out.line_search_rollouts += info.sqp.cost_evaluations;
    // The plant flies [t_k, t_{k+1}] with u.
    GliderState6 xn;
    plant_step.step(x, u, xn);
    x = xn;
    u = u_next;
  }
  out.wall_time_s = seconds_since(wall0);
  out.cpu_time_s = process_cpu_seconds() - cpu0;
  return out;
}

}  // namespace updraft::control
