// updraft simulate ID|FILE [--set KEY=VALUE ...] [--out DIR] [--plot] [--quiet|--verbose]:
// integrate a scenario's initial guess and write DIR/trajectory.csv and DIR/summary.json (default
// DIR = out/<id>, then a hash of the --set values given); --plot renders the figures of
// `updraft plot` into DIR.

#include <fmt/core.h>

#include <cmath>

#include "command.hpp"
#include "common_flags.hpp"
#include "output.hpp"
#include "output_folder.hpp"
#include "plot_flight.hpp"
#include "progress.hpp"
#include "trajectory_output.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft::cli {

namespace {

struct SimulateOptions {
  std::string scenario;
  std::string out;
  std::vector<std::string> settings;  // --set
  bool plot = false;
};

int simulate(const SimulateOptions& opt) {
  Scenario scenario = load_scenario(opt.scenario);
  apply_scenario_settings(scenario, opt.settings);
  if (!scenario.guess_note.empty()) print_note(scenario.id + ": " + scenario.guess_note);
  const std::string out = opt.out.empty() ? default_output_dir(scenario.id, opt.settings) : opt.out;
  check_output_dir(out, "--out");
  const ScenarioProblem problem = build_problem(scenario);
  const SingleShooting ss(problem.ocp, problem.controls, problem.steps);
  const Trajectory tr = ss.simulate(problem.guess);
  check_trajectory_finite(tr);

  nlohmann::ordered_json summary = trajectory_summary(scenario, tr);
  summary["settings"] = opt.settings;  // --set, applied to the scenario of "source"
  summary["files"] = {"trajectory.csv", "summary.json"};
  OutputTransaction files(out);
  files.add("trajectory.csv", trajectory_csv(tr, scenario.wind));
  files.add("summary.json", json_text(summary));
  files.commit();

  const auto& res = summary["closure_residuals"];
  fmt::print("{}: simulated the initial guess, tf = {:.6g} s, {} RK4 steps\n", scenario.id, tr.tf,
             problem.steps);
  fmt::print("  altitude gain {:.6g} m, airspeed {:.4g} .. {:.4g} m/s, max |bank| {:.4g} rad\n",
             summary["altitude_gain_m"].get<double>(), summary["min_airspeed_mps"].get<double>(),
             summary["max_airspeed_mps"].get<double>(), summary["max_bank_rad"].get<double>());
  fmt::print(
      "  closure residuals: x {:.4g} m, y {:.4g} m, V {:.4g} m/s, gamma {:.4g} rad, "
      "psi {:.4g} rad\n",
      res["x_m"].get<double>(), res["y_m"].get<double>(), res["V_mps"].get<double>(),
      res["gamma_rad"].get<double>(), res["psi_rad"].get<double>());
  fmt::print("  wrote {}/trajectory.csv, {}/summary.json\n", out, out);
  if (opt.plot) plot_flight_after_run(out, scenario);
  return kExitOk;
}

}  // namespace

void add_simulate_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Integrate a scenario's initial guess and write its trajectory");
  auto opt = std::make_shared<SimulateOptions>();
  cmd->add_option("scenario", opt->scenario, "Builtin id (S1, S2, M1, M2, M3) or a scenario file")
      ->required();
  add_set_flag(*cmd, opt->settings);
  add_out_flag(*cmd, opt->out, "out/<id>");
  add_plot_flags(*cmd, opt->plot);
  add_verbosity_flags(*cmd);
  cmd->callback([&run, opt] { run = [opt] { return simulate(*opt); }; });
}

}  // namespace updraft::cli
