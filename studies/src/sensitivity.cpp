#include "updraft/studies/sensitivity.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <variant>

namespace updraft::studies {

namespace {

// How a column's perturbation p sets its parameter from the scenario's value v.
enum class Perturb {
  kAdd,     // v + p (an error or a delta)
  kScale,   // v * p (a ratio)
  kDivide,  // v / p (a ratio of the model's value to the plant's)
};

// One column of a seed table: its cases in the seed's row order.
struct SeedColumn {
  const char* table;
  const char* parameter;  // ours
  const char* column;     // the seed's column heading
  const char* key;
  double nominal;  // the scenario's value of `key`
  Perturb perturb;
  std::vector<double> perturbation;  // as the seed lists it
  std::vector<double> gain_m;        // the seed's performance, same rows
};

double perturbed(const SeedColumn& col, double p) {
  switch (col.perturb) {
    case Perturb::kAdd:
      return col.nominal + p;
    case Perturb::kScale:
      return col.nominal * p;
    case Perturb::kDivide:
      return col.nominal / p;
  }
  return p;
}

}  // namespace

std::vector<SensitivityCase> sensitivity_cases(const Scenario& s) {
  const CosineThermal* thermal = nullptr;
  const WindGradient* gradient = nullptr;
  for (const WindComponent& c : s.wind.components()) {
    if (!thermal) thermal = std::get_if<CosineThermal>(&c);
    if (!gradient) gradient = std::get_if<WindGradient>(&c);
  }
  if (!thermal || !gradient)
    throw std::invalid_argument(
        "sensitivity_cases: the scenario needs a cosine thermal and a gradient");
  // Transcribed from the seed's Tables 3-9 to 3-12, row by row (performance / perturbation).
  const std::vector<SeedColumn> columns = {
      {"3-9",
       "thermal location error (m)",
       "Thermal Location",
       "thermal.x_center_m",
       thermal->x_center_m,
       Perturb::kAdd,
       {0.3, 1.5, 7.5, 15.0, 30.0},
       {73.8573, 72.9379, 52.7159, 18.6594, -34.9270}},
      {"3-9",
       "thermal magnitude ratio",
       "Thermal Magnitude",
       "thermal.strength_mps",
       thermal->strength_mps,
       Perturb::kScale,
       {0.9, 0.75, 0.5, 1.1, 1.25},
       {60.1629, 38.3686, 6.5348, 86.3094, 104.0877}},
      {"3-9",
       "thermal radius ratio",
       "Thermal Radius",
       "thermal.radius_m",
       thermal->radius_m,
       Perturb::kScale,
       {0.9, 0.75, 0.5, 1.1, 1.25},
       {73.0033, 70.1632, 46.2809, 74.6947, 75.3775}},
      {"3-10",
       "gradient shape a ratio",
       "Gradient Profile Parameter a",
       "gradient.shape",
       gradient->shape,
       Perturb::kScale,
       {0.0, 0.5, 1.5, 2.0},
       {58.6699, 65.0532, 77.0420, 73.3062}},
      {"3-10",
       "gradient w_min delta (m/s)",
       "Minimum Velocity",
       "gradient.w_min_mps",
       gradient->w_min_mps,
       Perturb::kAdd,
       {-10.0, -5.0, 5.0, 10.0},
       {42.0162, 69.1021, 58.6210, -8.4857}},
      {"3-10",
       "gradient w_max delta (m/s)",
       "Maximum Velocity",
       "gradient.w_max_mps",
       gradient->w_max_mps,
       Perturb::kAdd,
       {-10.0, -5.0, 5.0, 10.0},
       {56.2243, 57.2663, 74.4580, 61.0661}},
      {"3-11",
       "CD0 ratio",
       "Profile Drag Coefficient",
       "glider.cd0",
       s.glider.cd0,
       Perturb::kScale,
       {5.0, 2.0, 0.5, 0.1},
       {46.6307, 68.6396, 76.1627, 77.8955}},
      {"3-11",
       "k ratio",
       "Induced Drag Coefficient",
       "glider.k",
       s.glider.induced_drag_factor(),
       Perturb::kScale,
       {2.0, 1.5, 0.5, 0.25},
       {36.0991, 52.8589, 89.3808, 96.8201}},
      {"3-12",
       "normalized g ratio",
       "Normalized g",
       "glider.gravity_mps2",
       s.glider.gravity_mps2,
       Perturb::kScale,
       {1.25, 1.125, 0.75, 0.5},
       {58.3549, 67.2711, 81.1604, 78.4131}},
      {"3-12",
       "Dpc~ / Dpc ratio (plant / model)",
       "Normalized Dpc",
       "glider.mass_kg",
       s.glider.mass_kg,
       Perturb::kDivide,
       {1.5, 1.25, 0.8125, 0.75},
       {81.0874, 79.1965, 60.2248, 57.9424}},
  };
  std::vector<SensitivityCase> c;
  c.push_back({"nominal", "none", 0.0, "", 0.0, 73.9952,
               "Sensitivity Investigation text; every table's Nominal Performance line"});
  for (const SeedColumn& col : columns) {
    for (std::size_t i = 0; i < col.perturbation.size(); ++i) {
      const double p = col.perturbation[i];
      const double value = perturbed(col, p);
      c.push_back({col.table, col.parameter, p, col.key, value, col.gain_m[i],
                   fmt::format("Table {}: {} column; row {}", col.table, col.column, i + 1)});
    }
  }
  return c;
}

void SensitivityOptions::validate() const {
  auto fail = [](const char* field, double v, const char* what) {
    throw std::invalid_argument(
        fmt::format("SensitivityOptions.{} must be {}, got {}", field, what, v));
  };
  if (!(std::isfinite(duration_s) && duration_s > 0.0))
    fail("duration_s", duration_s, "finite and > 0");
  if (jobs < 1) fail("jobs", jobs, ">= 1");
  if (!(std::isfinite(airspeed_min_mps) && airspeed_min_mps > 0.0))
    fail("airspeed_min_mps", airspeed_min_mps, "finite and > 0");
  mpc.validate();
}

bool SensitivityResult::breached(std::size_t i, bool estimated) const {
  const control::ClosedLoopResult& f = estimated ? estimated_flights.at(i) : flights.at(i);
  for (const control::ClosedLoopSample& s : f.samples)
    if (!(s.x(kV) >= scenario.airspeed_min_mps)) return true;  // below, or not a number
  return false;
}

int SensitivityResult::breaches() const {
  int n = 0;
  for (std::size_t i = 0; i < cases.size(); ++i)
    n += breached(i) || (with_estimation && breached(i, true));
  return n;
}

SensitivityResult run_sensitivity(const SensitivityOptions& options,
                                  const std::function<void(int, int)>& on_flight) {
  options.validate();
  const auto wall0 = std::chrono::steady_clock::now();
  SensitivityResult out;
  out.scenario = load_scenario("M3");
  out.scenario.airspeed_min_mps = options.airspeed_min_mps;
  out.duration_s = options.duration_s;
  out.with_estimation = options.with_estimation;
  out.cases = sensitivity_cases(out.scenario);
  std::vector<control::PlantModel> plants;
  for (const SensitivityCase& c : out.cases) {
    control::PlantModel p = control::nominal_plant(out.scenario);
    if (!c.key.empty()) control::apply_plant_setting(p, c.key, c.value);
    plants.push_back(p);
  }
  const std::size_t n = out.cases.size();
  out.flights.resize(n);
  if (options.with_estimation) out.estimated_flights.resize(n);
  // Flight j: case j % n, with estimation for j >= n. The estimated flights, slower, go first.
  const std::size_t total = options.with_estimation ? 2 * n : n;
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  int done = 0;
  std::exception_ptr error;
  auto worker = [&] {
    for (std::size_t j; (j = next.fetch_add(1)) < total;) {
      const bool estimated = options.with_estimation && j < n;
      const std::size_t i = j % n;
      try {
        control::MpcOptions mo = options.mpc;
        mo.estimate_thermal = estimated;
        (estimated ? out.estimated_flights : out.flights)[i] =
            control::run_closed_loop(out.scenario, plants[i], options.duration_s, mo);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        next = total;
        return;
      }
      std::lock_guard<std::mutex> lock(mutex);
      ++done;
      if (on_flight) on_flight(done, static_cast<int>(total));
    }
  };
  std::vector<std::thread> pool;
  const int threads = static_cast<int>(std::min<std::size_t>(options.jobs, total));
  for (int j = 0; j < threads; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

namespace {

double median_iteration_time(const control::ClosedLoopResult& r) {
  std::vector<double> it = r.iteration_times_s;
  if (it.empty()) return 0.0;
  std::nth_element(it.begin(), it.begin() + it.size() / 2, it.end());
  return it[it.size() / 2];
}

double mean_centre_error(const control::ClosedLoopResult& r) {
  double sum = 0.0;
  for (const auto& e : r.estimates) sum += e.centre_error_m;
  return r.estimates.empty() ? 0.0 : sum / r.estimates.size();
}

// "V < 4 m/s" naming which flights breached.
std::string breach_flag(const SensitivityResult& r, std::size_t i) {
  const bool ours = r.breached(i), est = r.with_estimation && r.breached(i, true);
  if (!ours && !est) return "";
  const std::string which = ours && est ? "both" : ours ? "without estimation" : "with estimation";
  return fmt::format("V < {:g} m/s ({})", r.scenario.airspeed_min_mps, which);
}

nlohmann::ordered_json flight_json(const control::ClosedLoopResult& f, bool breached) {
  nlohmann::ordered_json j = {
      {"gain_m", f.altitude_gain_m()},       {"min_airspeed_mps", f.min_airspeed_mps()},
      {"airspeed_bound_breached", breached}, {"median_iteration_time_s", median_iteration_time(f)},
      {"bound_shifts", f.bound_shifts},      {"cpu_time_s", f.cpu_time_s}};
  if (!f.estimates.empty()) {
    j["final_centre_error_m"] = f.estimates.back().centre_error_m;
    j["mean_centre_error_m"] = mean_centre_error(f);
  }
  return j;
}

}  // namespace

std::string sensitivity_csv(const SensitivityResult& r) {
  std::string text =
      "table,parameter,key,seed_perturbation,plant_value,seed_source,seed_gain_m,gain_m,"
      "min_airspeed_mps,breach,estimated_gain_m,estimated_min_airspeed_mps,estimated_breach\n";
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    const SensitivityCase& c = r.cases[i];
    const control::ClosedLoopResult& f = r.flights[i];
    text +=
        fmt::format("{},{},{},{:.17g},{:.17g},{},{:.17g},{:.17g},{:.17g},{:d}", c.table,
                    c.parameter, c.key, c.seed_perturbation, c.value, c.seed_source, c.seed_gain_m,
                    f.altitude_gain_m(), f.min_airspeed_mps(), static_cast<int>(r.breached(i)));
    if (r.with_estimation) {
      const control::ClosedLoopResult& e = r.estimated_flights[i];
      text += fmt::format(",{:.17g},{:.17g},{:d}\n", e.altitude_gain_m(), e.min_airspeed_mps(),
                          static_cast<int>(r.breached(i, true)));
    } else {
      text += ",,,\n";
    }
  }
  return text;
}

nlohmann::ordered_json sensitivity_json(const SensitivityResult& r) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    const SensitivityCase& c = r.cases[i];
    nlohmann::ordered_json row = {{"table", c.table},
                                  {"parameter", c.parameter},
                                  {"key", c.key},
                                  {"seed_perturbation", c.seed_perturbation},
                                  {"plant_value", c.value},
                                  {"seed_source", c.seed_source},
                                  {"seed_gain_m", c.seed_gain_m},
                                  {"ours", flight_json(r.flights[i], r.breached(i))}};
    if (r.with_estimation)
      row["with_estimation"] = flight_json(r.estimated_flights[i], r.breached(i, true));
    rows.push_back(row);
  }
  nlohmann::ordered_json j;
  j["scenario"] = r.scenario.id;
  j["airspeed_bound_mps"] = r.scenario.airspeed_min_mps;
  j["duration_s"] = r.duration_s;
  j["with_estimation"] = r.with_estimation;
  j["cases_breaching_airspeed_bound"] = r.breaches();
  j["wall_time_s"] = r.wall_time_s;
  j["cases"] = rows;
  return j;
}

std::string sensitivity_markdown(const SensitivityResult& r) {
  std::string md = fmt::format(
      "# Sensitivity study (seed Tables 3-9 to 3-12) on {}\n\n"
      "{:g} s per case, airspeed bound {:g} m/s; the controller keeps the nominal model, the plant "
      "gets the case's parameter{}. Gains in m; min V is the plant's lowest airspeed (m/s).\n\n",
      r.scenario.id, r.duration_s, r.scenario.airspeed_min_mps,
      r.with_estimation ? "; with estimation, the thermal is estimated online (particle filter)"
                        : "");
  md += r.with_estimation
            ? "| table | parameter | seed setting | seed (m) | ours (m) | min V | with estimation "
              "(m) | min V | flag |\n|---|---|---:|---:|---:|---:|---:|---:|---|\n"
            : "| table | parameter | seed setting | seed (m) | ours (m) | min V | flag |\n"
              "|---|---|---:|---:|---:|---:|---|\n";
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    const SensitivityCase& c = r.cases[i];
    const control::ClosedLoopResult& f = r.flights[i];
    md += fmt::format("| {} | {} | {} | {:.4f} | {:.2f} | {:.2f} |", c.table, c.parameter,
                      c.key.empty() ? std::string() : fmt::format("{:g}", c.seed_perturbation),
                      c.seed_gain_m, f.altitude_gain_m(), f.min_airspeed_mps());
    if (r.with_estimation) {
      const control::ClosedLoopResult& e = r.estimated_flights[i];
      md += fmt::format(" {:.2f} | {:.2f} |", e.altitude_gain_m(), e.min_airspeed_mps());
    }
    md += fmt::format(" {} |\n", breach_flag(r, i));
  }
  md += fmt::format("\n{} of {} cases breach the airspeed bound.\n", r.breaches(), r.cases.size());
  return md;
}

}  // namespace updraft::studies
