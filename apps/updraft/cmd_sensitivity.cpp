// updraft sensitivity [--out DIR] [--duration S] [--jobs N]: every case of the seed's Tables
// 3-9 .. 3-12 on M3 (controller airspeed bound 4.0 m/s, 60 s): the controller keeps the nominal
// model, the plant gets the perturbed parameter. Writes DIR/sensitivity.csv (table, parameter,
// seed's perturbation, the plant setting, seed's altitude gain, ours, our min airspeed) and
// DIR/summary.json (default DIR = out/sensitivity).
//
// Perturbations as the plant settings of `mpc --set`: thermal location error = thermal.x_center_m
// (the seed gives no direction; +x, across the glider's approach), magnitude / radius ratios scale
// strength_mps / radius_m, the gradient's shape A is set, its w_min / w_max shifted by the
// seed's delta; CD0 and k are scaled with the other held fixed; normalized g scales gravity_mps2;
// the D_pc column is realized by mass_kg / r (D_pc = rho S V* t_ph / (2 m)), reading r as plant
// over model, D~_pc / D_pc. The seed's header prints D_pc / D~_pc, the only column of Tables 3-9 ..
// 3-12 with the real-world (~) value in the denominator, while its numbers mirror the normalized-g
// column (r = 1.5 gains 81 m, as g ratio 0.75 does: more aerodynamic force per unit weight); read
// literally (mass_kg * r) every one of our four cases moves the other way.

#include <fmt/core.h>

#include <atomic>
#include <cmath>
#include <thread>

#include "command.hpp"
#include "mpc_output.hpp"
#include "output.hpp"

namespace updraft::cli {

namespace {

struct Case {
  std::string table, parameter;
  double seed_perturbation;  // as the seed lists it
  std::string key;
  double value;
  double seed_gain_m;
};

std::vector<Case> sensitivity_cases(const Scenario& s) {
  std::vector<Case> c;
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

struct SensitivityOptions {
  std::string out;
  double duration = 60.0;
  int jobs = 2;
};

int sensitivity(const SensitivityOptions& opt) {
  Scenario sc = load_scenario("M3");
  sc.airspeed_min_mps = 4.0;  // the seed's sensitivity study
  const std::vector<Case> cases = sensitivity_cases(sc);
  std::vector<control::PlantModel> plants;
  for (const Case& c : cases) {
    control::PlantModel p = control::nominal_plant(sc);
    if (!c.key.empty()) control::apply_plant_setting(p, c.key, c.value);
    plants.push_back(p);
  }
  const std::string out = opt.out.empty() ? "out/sensitivity" : opt.out;
  OutputTransaction files(out);
  std::vector<control::ClosedLoopResult> results(cases.size());
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i; (i = next.fetch_add(1)) < cases.size();) {
      results[i] = control::run_closed_loop(sc, plants[i], opt.duration, control::MpcOptions{});
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < std::max(1, opt.jobs); ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();

  CsvWriter csv({"case", "seed_perturbation", "plant_value", "seed_gain_m", "gain_m",
                 "min_airspeed_mps", "median_iteration_time_s"});
  std::string table_text = "table,parameter,key,seed_perturbation,plant_value,seed_gain_m,gain_m,min_airspeed_mps\n";
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  fmt::print("{:<6} {:<28} {:>9} {:>10} {:>10} {:>8}\n", "table", "parameter", "seed pert", "seed (m)",
             "ours (m)", "min V");
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const auto& r = results[i];
    std::vector<double> it = r.iteration_times_s;
    std::nth_element(it.begin(), it.begin() + it.size() / 2, it.end());
    const double med = it.empty() ? 0.0 : it[it.size() / 2];
    fmt::print("{:<6} {:<28} {:>9.4g} {:>10.4f} {:>10.4f} {:>8.3f}\n", c.table, c.parameter,
               c.seed_perturbation, c.seed_gain_m, r.altitude_gain_m(), r.min_airspeed_mps());
    table_text += fmt::format("{},{},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n", c.table,
                              c.parameter, c.key, c.seed_perturbation, c.value, c.seed_gain_m,
                              r.altitude_gain_m(), r.min_airspeed_mps());
    rows.push_back({{"table", c.table}, {"parameter", c.parameter}, {"key", c.key},
                    {"seed_perturbation", c.seed_perturbation}, {"plant_value", c.value},
                    {"seed_gain_m", c.seed_gain_m}, {"gain_m", r.altitude_gain_m()},
                    {"min_airspeed_mps", r.min_airspeed_mps()},
                    {"median_iteration_time_s", med}, {"bound_shifts", r.bound_shifts},
                    {"real_time_factor", r.real_time_factor()}});
    (void)csv;
  }
  nlohmann::ordered_json j;
  j["scenario"] = "M3";
  j["airspeed_bound_mps"] = sc.airspeed_min_mps;
  j["duration_s"] = opt.duration;
  j["cases"] = rows;
  j["files"] = {"sensitivity.csv", "summary.json"};
  files.add("sensitivity.csv", table_text);
  files.add("summary.json", json_text(j));
  files.commit();
  fmt::print("wrote {}/sensitivity.csv, {}/summary.json\n", out, out);
  return kExitOk;
}

}  // namespace

void add_sensitivity_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "sensitivity", "Seed Tables 3-9..3-12: M3 closed loop with a perturbed plant, ours vs the seed");
  auto opt = std::make_shared<SensitivityOptions>();
  cmd->add_option("--out", opt->out, "Output directory (default out/sensitivity)")
      ->check(output_directory_check());
  cmd->add_option("--duration", opt->duration, "Simulated seconds per case (default 60)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--jobs", opt->jobs, "Cases run in parallel (default 2)")->check(CLI::Range(1, 64));
  cmd->callback([&run, opt] { run = [opt] { return sensitivity(*opt); }; });
}

}  // namespace updraft::cli
