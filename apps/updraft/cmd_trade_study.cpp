// updraft trade-study bank|mass|drag [--scenario FILE] [--set KEY=VALUE ...] [--out DIR]: the trade studies of the
// seed's paper 1 on the 6DOF glider, in the layout of Table 1-5 (prescribed bank, pitch and
// tracked radius against the steady climb rate in the first thermal) and Table 1-6 (mass and wing
// area against the final potential energy after 2 minutes), the seed's numbers beside ours, and
// the climb rates of the whole mission against the drag polar (CD0, Oswald e). Writes
// DIR/trade_<kind>.md and DIR/trade_<kind>.csv (default DIR = out/trade-<kind>-<scenario id>),
// all or nothing; a progress line on stderr.

#include <fmt/core.h>

#include "command.hpp"
#include "common_flags.hpp"
#include "output.hpp"
#include "output_folder.hpp"
#include "plot_studies.hpp"
#include "progress.hpp"
#include "updraft/studies/trade_study.hpp"

namespace updraft::cli {

namespace {

using namespace updraft::control;
using namespace updraft::studies;

struct TradeOptions {
  std::string kind;
  std::string scenario;
  std::string out;
  std::vector<std::string> settings;  // --set
};

int trade_study(const TradeOptions& opt) {
  const StaticSoarScenario base = load_static_soar_scenario(opt.scenario, opt.settings);
  const std::string out =
      opt.out.empty() ? default_output_dir("trade-" + opt.kind + "-" + base.id, opt.settings)
                      : opt.out;
  check_output_dir(out, "--out");
  std::string md, name = "trade_" + opt.kind;
  std::string csv_text;
  ProgressLine progress(fmt::format("trade-study {}", opt.kind));
  const TradeProgress on_row = [&progress](int done, int total) {
    progress.set_detail(fmt::format("{}/{} rows", done, total));
  };
  try {
    if (opt.kind == "bank") {
      const std::vector<BankTradeRow> rows = run_bank_trade(base, on_row);
      CsvWriter csv({"bank_deg", "pitch_deg", "radius_m", "seed_climb_mps", "climb_mps"});
      md = fmt::format(
          "# Trade study: bank angle, pitch angle and tracked radius (layout of Table 1-5)\n\n"
          "Scenario `{}`: first thermal only, 360 s from the mission start; climb rate = "
          "least-squares slope of h(t) over 240..360 s. Bank = the bank limit of the circle "
          "guidance, pitch = the prescribed pitch, radius = r_dc (eqs 65-66).\n\n"
          "| Bank angle (deg) | Pitch angle (deg) | Tracked radius (m) | Rate of climb, seed "
          "(m/s) | Rate of climb, ours (m/s) |\n|---:|---:|---:|---:|---:|\n",
          base.source);
      for (const BankTradeRow& r : rows) {
        csv.row({r.bank_deg, r.pitch_deg, r.radius_m, r.seed_climb_mps, r.climb_mps});
        md += fmt::format("| {:g} | {:g} | {:g} | {:.5f} | {:.5f} |\n", r.bank_deg, r.pitch_deg,
                          r.radius_m, r.seed_climb_mps, r.climb_mps);
      }
      csv_text = csv.text();
    } else if (opt.kind == "drag") {
      const std::vector<DragTradeRow> rows = run_drag_trade(base, on_row);
      CsvWriter csv({"drag_0", "oswald_efficiency", "drag_induced", "scenario_polar",
                     "max_lift_to_drag", "trim_lift_to_drag", "trim_sink_mps",
                     "climb_rate_thermal1_mps", "climb_rate_thermal2_mps", "time_to_target_s",
                     "circles_to_target"});
      md = fmt::format(
          "# Trade study: drag polar (zero-lift drag and Oswald efficiency)\n\n"
          "Scenario `{}`: the whole two-thermal mission ({:g} s) with the polar CD = CD0 + k "
          "CL^2 + CD_f2 flap^2, k = 1 / (pi e AR), AR = {:.3f}{}; every other coefficient as in "
          "the scenario. Trim: steady wings-level glide in still air at {:.4g} m/s. Climb rates "
          "as in `static-soar`'s summary.json. Seed (paper 1): 0.5 and 0.25 m/s, 200 m after "
          "about 3.5 min.\n\n"
          "| CD0 | e | k | (L/D)max | L/D at trim | sink at trim (m/s) | climb, thermal 1 (m/s) "
          "| climb, thermal 2 (m/s) | time to {:g} m (s) | circles |\n"
          "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
          base.source, base.duration_s,
          base.glider.span_m * base.glider.span_m / base.glider.wing_area_m2,
          base.glider.aero.force_model == SixDofForceModel::kBodyAxisLinear
              ? " (force model body_axis_linear: eqs 6-7's body-axis coefficients are "
                "linearized from each polar about its trim)"
              : " (force model drag_polar)",
          base.initial_state.segment<3>(sixdof::kU).norm(), base.target_altitude_m);
      for (const DragTradeRow& r : rows) {
        csv.row({r.drag_0, r.oswald_efficiency, r.drag_induced, r.is_base ? 1.0 : 0.0,
                 r.max_lift_to_drag, r.trim_lift_to_drag, r.trim_sink_mps,
                 r.climb_rate_thermal1_mps, r.climb_rate_thermal2_mps, r.time_to_target_s,
                 r.circles_to_target});
        const std::string mark = r.is_base ? "**" : "";
        md += fmt::format(
            "| {0}{1:.4g}{0} | {0}{2:.3g}{0} | {3:.4f} | {4:.2f} | {5:.2f} | {6:.3f} | {7:.3f} | "
            "{8:.3f} | {9} | {10:.1f} |\n",
            mark, r.drag_0, r.oswald_efficiency, r.drag_induced, r.max_lift_to_drag,
            r.trim_lift_to_drag, r.trim_sink_mps, r.climb_rate_thermal1_mps,
            r.climb_rate_thermal2_mps,
            r.time_to_target_s >= 0.0 ? fmt::format("{:.1f}", r.time_to_target_s)
                                      : std::string("not reached"),
            r.circles_to_target);
      }
      md += "\nBold: the scenario's own polar.\n";
      csv_text = csv.text();
    } else {
      const std::vector<MassTradeRow> rows = run_mass_trade(base, on_row);
      CsvWriter csv({"mass_kg", "wing_area_m2", "seed_final_pe", "seed_implied_altitude_m",
                     "final_pe_j", "pe_gain_j", "final_altitude_m", "final_specific_energy_m"});
      const double g = base.glider.gravity_mps2;
      md = fmt::format(
          "# Trade study: glider mass and wing area (layout of Table 1-6)\n\n"
          "Scenario `{}`: first thermal only, 120 s from the mission start (h = {:g} m); final PE "
          "= m g h(120 s) in J with h from the ground datum; PE gain = m g (h(120 s) - h(0)) in J, "
          "as the seed's conclusions read its Final PE (\"decreased potential energy gain\"). The "
          "seed's implied altitude is its final PE / (m g). Specific energy = h + V^2 / (2 g) (m). "
          "Inertias scale with the mass, the chord with the wing area at fixed span; the "
          "aerodynamic coefficients are kept.\n\n"
          "| Glider mass (kg) | Wing area (m^2) | Final PE, seed | Implied altitude, seed (m) | "
          "Final PE, ours (J) | PE gain, ours (J) | Final altitude, ours (m) | Final specific "
          "energy, ours (m) |\n|---:|---:|---:|---:|---:|---:|---:|---:|\n",
          base.source, base.initial_state(sixdof::kH));
      for (const MassTradeRow& r : rows) {
        const double implied = r.seed_final_pe / (r.mass_kg * g);
        csv.row({r.mass_kg, r.wing_area_m2, r.seed_final_pe, implied, r.final_pe_j, r.pe_gain_j,
                 r.final_altitude_m, r.final_specific_energy_m});
        md += fmt::format(
            "| {:.7g} | {:.4g} | {:g} | {:.1f} | {:.1f} | {:.1f} | {:.2f} | {:.2f} |\n", r.mass_kg,
            r.wing_area_m2, r.seed_final_pe, implied, r.final_pe_j, r.pe_gain_j,
            r.final_altitude_m, r.final_specific_energy_m);
      }
      csv_text = csv.text();
    }
  } catch (const std::invalid_argument& e) {
    throw UsageError(base.source + ": " + e.what());
  } catch (const std::runtime_error& e) {
    throw NumericalError(e.what());
  }
  progress.stop();
  OutputTransaction files(out);
  files.add(name + ".md", md);
  files.add(name + ".csv", csv_text);
  add_figures(files, trade_figures(opt.kind, csv_text));
  files.commit();
  fmt::print("{}", md);
  fmt::print("\nwrote {}/{}.md, {}/{}.csv\n", out, name, out, name);
  return kExitOk;
}

}  // namespace

void add_trade_study_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "trade-study",
      "6DOF glider trade studies: bank angle, mass or drag polar against the climb rate");
  auto opt = std::make_shared<TradeOptions>();
  cmd->add_option("kind", opt->kind, "bank, mass or drag")
      ->required()
      ->check(CLI::IsMember({"bank", "mass", "drag"}));
  cmd->add_option("--scenario", opt->scenario,
                  "Static-soaring scenario file (default: the builtin static_soar)")
      ->type_name("FILE");
  add_set_flag(*cmd, opt->settings);
  add_out_flag(*cmd, opt->out, "out/trade-<kind>-<scenario id>[-<hash of the --set values>]");
  add_verbosity_flags(*cmd);
  cmd->callback([&run, opt] { run = [opt] { return trade_study(*opt); }; });
}

}  // namespace updraft::cli
