#include "updraft/studies/sensitivity.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

namespace updraft::studies {

std::vector<SensitivityCase> sensitivity_cases(const Scenario& s) {
  std::vector<SensitivityCase> c;
  c.push_back({"nominal", "none", 0.0, "", 0.0, 73.9952});
  const double loc[] = {0.3, 1.5, 7.5, 15.0, 30.0};
  const double loc_seed[] = {73.8573, 72.9379, 52.7159, 18.6594, -34.9270};
  const double mag[] = {0.9, 0.75, 0.5, 1.1, 1.25};
  const double mag_seed[] = {60.1629, 38.3686, 6.5348, 86.3094, 104.0877};
  const double rad_seed[] = {73.0033, 70.1632, 46.2809, 74.6947, 75.3775};
  for (int i = 0; i < 5; ++i) {
    c.push_back({"3-9", "thermal location error (m)", loc[i], "thermal.x_center_m", loc[i], loc_seed[i]});
  }
  for (int i = 0; i < 5; ++i) {
    c.push_back({"3-9", "thermal magnitude ratio", mag[i], "thermal.strength_mps", 2.0 * mag[i], mag_seed[i]});
  }
  for (int i = 0; i < 5; ++i) {
    c.push_back({"3-9", "thermal radius ratio", mag[i], "thermal.radius_m", 30.0 * mag[i], rad_seed[i]});
  }
  const double a[] = {0.0, 0.5, 1.5, 2.0};
  const double a_seed[] = {58.6699, 65.0532, 77.0420, 73.3062};
  const double dv[] = {-10.0, -5.0, 5.0, 10.0};
  const double vmin_seed[] = {42.0162, 69.1021, 58.6210, -8.4857};
  const double vmax_seed[] = {56.2243, 57.2663, 74.4580, 61.0661};
  for (int i = 0; i < 4; ++i) c.push_back({"3-10", "gradient shape a ratio", a[i], "gradient.shape", a[i], a_seed[i]});
  for (int i = 0; i < 4; ++i) c.push_back({"3-10", "gradient w_min delta (m/s)", dv[i], "gradient.w_min_mps", 0.0 + dv[i], vmin_seed[i]});
  for (int i = 0; i < 4; ++i) c.push_back({"3-10", "gradient w_max delta (m/s)", dv[i], "gradient.w_max_mps", 12.0 + dv[i], vmax_seed[i]});
  const double cd[] = {5.0, 2.0, 0.5, 0.1};
  const double cd_seed[] = {46.6307, 68.6396, 76.1627, 77.8955};
  const double kr[] = {2.0, 1.5, 0.5, 0.25};
  const double k_seed[] = {36.0991, 52.8589, 89.3808, 96.8201};
  for (int i = 0; i < 4; ++i) c.push_back({"3-11", "CD0 ratio", cd[i], "glider.cd0", s.glider.cd0 * cd[i], cd_seed[i]});
  for (int i = 0; i < 4; ++i) c.push_back({"3-11", "k ratio", kr[i], "glider.k", s.glider.induced_drag_factor() * kr[i], k_seed[i]});
  const double gr[] = {1.25, 1.125, 0.75, 0.5};
  const double g_seed[] = {58.3549, 67.2711, 81.1604, 78.4131};
  const double dp[] = {1.5, 1.25, 0.8125, 0.75};
  const double dp_seed[] = {81.0874, 79.1965, 60.2248, 57.9424};
  for (int i = 0; i < 4; ++i) c.push_back({"3-12", "normalized g ratio", gr[i], "glider.gravity_mps2", s.glider.gravity_mps2 * gr[i], g_seed[i]});
  for (int i = 0; i < 4; ++i) c.push_back({"3-12", "Dpc~ / Dpc ratio (plant / model)", dp[i], "glider.mass_kg", s.glider.mass_kg / dp[i], dp_seed[i]});
  return c;
}

SensitivityResult run_sensitivity(double duration_s, int jobs,
                                  const std::function<void(int, int)>& on_case) {
  SensitivityResult out;
  out.scenario = load_scenario("M3");
  out.scenario.airspeed_min_mps = 4.0;  // the seed's sensitivity study
  out.duration_s = duration_s;
  out.cases = sensitivity_cases(out.scenario);
  std::vector<control::PlantModel> plants;
  for (const SensitivityCase& c : out.cases) {
    control::PlantModel p = control::nominal_plant(out.scenario);
    if (!c.key.empty()) control::apply_plant_setting(p, c.key, c.value);
    plants.push_back(p);
  }
  out.flights.resize(out.cases.size());
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  int done = 0;
  std::exception_ptr error;
  const int total = static_cast<int>(out.cases.size());
  auto worker = [&] {
    for (std::size_t i; (i = next.fetch_add(1)) < out.cases.size();) {
      try {
        out.flights[i] =
            control::run_closed_loop(out.scenario, plants[i], duration_s, control::MpcOptions{});
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        next = out.cases.size();
        return;
      }
      std::lock_guard<std::mutex> lock(mutex);
      ++done;
      if (on_case) on_case(done, total);
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < std::clamp(jobs, 1, std::max(1, total)); ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return out;
}

namespace {

double median_iteration_time(const control::ClosedLoopResult& r) {
  std::vector<double> it = r.iteration_times_s;
  std::nth_element(it.begin(), it.begin() + it.size() / 2, it.end());
  return it.empty() ? 0.0 : it[it.size() / 2];
}

}  // namespace

std::string sensitivity_csv(const SensitivityResult& r) {
  std::string text =
      "table,parameter,key,seed_perturbation,plant_value,seed_gain_m,gain_m,min_airspeed_mps\n";
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    const SensitivityCase& c = r.cases[i];
    const control::ClosedLoopResult& f = r.flights[i];
    text += fmt::format("{},{},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n", c.table, c.parameter,
                        c.key, c.seed_perturbation, c.value, c.seed_gain_m, f.altitude_gain_m(),
                        f.min_airspeed_mps());
  }
  return text;
}

nlohmann::ordered_json sensitivity_summary(const SensitivityResult& r) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    const SensitivityCase& c = r.cases[i];
    const control::ClosedLoopResult& f = r.flights[i];
    rows.push_back({{"table", c.table},
                    {"parameter", c.parameter},
                    {"key", c.key},
                    {"seed_perturbation", c.seed_perturbation},
                    {"plant_value", c.value},
                    {"seed_gain_m", c.seed_gain_m},
                    {"gain_m", f.altitude_gain_m()},
                    {"min_airspeed_mps", f.min_airspeed_mps()},
                    {"median_iteration_time_s", median_iteration_time(f)},
                    {"bound_shifts", f.bound_shifts},
                    {"real_time_factor", f.real_time_factor()}});
  }
  nlohmann::ordered_json j;
  j["scenario"] = "M3";
  j["airspeed_bound_mps"] = r.scenario.airspeed_min_mps;
  j["duration_s"] = r.duration_s;
  j["cases"] = rows;
  j["files"] = {"sensitivity.csv", "summary.json"};
  return j;
}

}  // namespace updraft::studies
