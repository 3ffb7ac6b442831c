// updraft static-soar [FILE] [--set KEY=VALUE ...] [--out DIR] [--plot] [--quiet|--verbose]: the two-thermal
// static-soaring mission of the 6DOF glider under the Taylor-series NMPC (paper 1). Writes
// DIR/trajectory.csv, DIR/summary.json and, with --plot, the figures of plot_studies.hpp (PNG, PDF
// and SVG, rendered by gnuplot; a missing gnuplot is one note on stderr), all or nothing. Default
// DIR = out/<scenario id>.

#include <fmt/core.h>

#include <cmath>

#include "command.hpp"
#include "common_flags.hpp"
#include "output.hpp"
#include "output_folder.hpp"
#include "plot_studies.hpp"
#include "progress.hpp"
#include "updraft/control/static_soar.hpp"

namespace updraft::cli {

namespace {

using namespace updraft::control;

struct StaticSoarOptions {
  std::string scenario;
  std::string out;
  bool plot = false;
  std::vector<std::string> settings;  // --set
};

const std::vector<std::string>& csv_columns() {
  static const std::vector<std::string> c = {
      "t",  "x",        "y",     "h",    "psi",         "theta",       "phi",      "u",  "v",
      "w",  "p",        "q",     "r",    "aileron",     "flap",        "elevator", "Wx", "Wy",
      "Wz", "airspeed", "alpha", "beta", "psi_desired", "phi_desired", "phase"};
  return c;
}

std::string trajectory_csv(const StaticSoarResult& r) {
  CsvWriter csv(csv_columns());
  std::vector<double> row(csv_columns().size());
  for (const StaticSoarSample& s : r.samples) {
    std::size_t i = 0;
    row[i++] = s.t;
    for (int k = 0; k < 12; ++k) row[i++] = s.x(k);
    for (int k = 0; k < 3; ++k) row[i++] = s.delta(k);
    for (int k = 0; k < 3; ++k) row[i++] = s.wind(k);
    row[i++] = s.airspeed_mps;
    row[i++] = s.alpha_rad;
    row[i++] = s.beta_rad;
    row[i++] = s.psi_desired_rad;
    row[i++] = s.phi_desired_rad;
    row[i++] = s.phase;
    csv.row(row);
  }
  return csv.text();
}

nlohmann::ordered_json summary_json(const StaticSoarScenario& sc, const StaticSoarResult& r,
                                    const std::vector<std::string>& settings) {
  nlohmann::ordered_json j;
  j["scenario"] = sc.id;
  j["source"] = sc.source;
  j["settings"] = settings;
  const SixDofAerodynamics& aero = sc.glider.aero;
  j["force_model"] = sixdof_force_model_name(aero.force_model);
  if (aero.force_model == SixDofForceModel::kBodyAxisLinear) {
    nlohmann::ordered_json& b = j["body_axis_forces"];
    for (const SixDofBodyAxisCoefficient& c : sixdof_body_axis_coefficients()) {
      b[c.name] = aero.body_axis.*c.member;
    }
  }
  j["climb_rate_thermal1_mps"] = r.climb_rate_thermal1_mps;
  j["climb_rate_thermal2_mps"] = r.climb_rate_thermal2_mps;
  j["circles_to_target"] = r.circles_to_target;
  j["altitude_lost_in_transit_m"] = r.altitude_lost_in_transit_m;
  j["duration_s"] = r.duration_s;
  j["final_altitude_m"] = r.final_altitude_m;
  j["initial_altitude_m"] = sc.initial_state(sixdof::kH);
  j["target_altitude_m"] = sc.target_altitude_m;
  j["time_to_target_s"] = r.time_to_target_s;
  j["time_enter_thermal1_s"] = r.time_enter_thermal1_s;
  j["time_enter_thermal2_s"] = r.time_enter_thermal2_s;
  j["min_altitude_m"] = r.min_altitude_m;
  j["min_airspeed_mps"] = r.min_airspeed_mps;
  j["max_airspeed_mps"] = r.max_airspeed_mps;
  j["max_abs_bank_rad"] = r.max_abs_bank_rad;
  j["control_updates"] = r.control_updates;
  j["pseudo_inverse_updates"] = r.pseudo_inverse_updates;
  j["climb_rate_fit"] = fmt::format(
      "least-squares slope of h(t) from {} s after entering each circle (1.5 r_dc) "
      "to leaving it (or the end)",
      sc.settle_s);
  j["seed"] = {{"climb_rate_thermal1_mps", 0.5},
               {"climb_rate_thermal2_mps", 0.25},
               {"circles_to_target", 31},
               {"altitude_lost_in_transit_m", 40}};
  j["files"] = {"trajectory.csv", "summary.json"};
  return j;
}

int static_soar(const StaticSoarOptions& opt) {
  const StaticSoarScenario sc = load_static_soar_scenario(opt.scenario, opt.settings);
  const std::string out = opt.out.empty() ? default_output_dir(sc.id, opt.settings) : opt.out;
  check_output_dir(out, "--out");
  StaticSoarResult r;
  try {
    ProgressLine progress(fmt::format("static-soar {} ({:g} s of flight)", sc.id, sc.duration_s));
    r = run_static_soar(sc);
  } catch (const std::invalid_argument& e) {
    throw UsageError(sc.source + ": " + e.what());
  } catch (const std::runtime_error& e) {
    throw NumericalError(e.what());
  }
  nlohmann::ordered_json summary = summary_json(sc, r, opt.settings);
  const std::string csv = trajectory_csv(r);
  OutputTransaction files(out);
  files.add("trajectory.csv", csv);
  if (opt.plot) {
    for (const std::string& name : add_figures(files, static_soar_figures(sc, r))) {
      summary["files"].push_back(name);
    }
  }
  files.add("summary.json", json_text(summary));
  files.commit();

  fmt::print(
      "{}: 6DOF static soaring, {:.6g} s, climb {:.3f} m/s in thermal 1, {:.3f} m/s in "
      "thermal 2\n",
      sc.id, r.duration_s, r.climb_rate_thermal1_mps, r.climb_rate_thermal2_mps);
  fmt::print(
      "  {:.2f} circles to {:.6g} m (t = {:.6g} s), {:.3f} m lost in transit, final "
      "altitude {:.2f} m\n",
      r.circles_to_target, sc.target_altitude_m, r.time_to_target_s, r.altitude_lost_in_transit_m,
      r.final_altitude_m);
  fmt::print("  wrote {}/trajectory.csv, {}/summary.json{}\n", out, out,
             opt.plot ? " and the figures (.png, .pdf, .svg; docs/figures.md)" : "");
  return kExitOk;
}

}  // namespace

void add_static_soar_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "static-soar",
      "6DOF glider, Taylor-series NMPC: climb in thermal 1, transit, climb in thermal 2");
  auto opt = std::make_shared<StaticSoarOptions>();
  cmd->add_option(
      "scenario", opt->scenario,
      "Scenario file (default: builtin static_soar, problems/scenarios/static_soar.toml)");
  add_set_flag(*cmd, opt->settings);
  add_out_flag(*cmd, opt->out, "out/<id>[-<hash of the --set values>]");
  add_plot_flags(*cmd, opt->plot);
  add_verbosity_flags(*cmd);
  cmd->callback([&run, opt] { run = [opt] { return static_soar(*opt); }; });
}

}  // namespace updraft::cli
