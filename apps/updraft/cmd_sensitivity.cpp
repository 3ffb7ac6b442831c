// updraft sensitivity [--out DIR] [--duration S] [--threads N] [--no-estimate] [--quiet|--verbose]:
// the published Tables 3-9 .. 3-12 on M3 (studies/sensitivity.hpp), each case flown without and
// (unless --no-estimate) with online thermal estimation. Prints the table and writes
// DIR/sensitivity.{md,csv,json} and the figure DIR/sensitivity.{png,pdf,svg} (default DIR =
// out/sensitivity-<duration>s); a progress line on stderr.

#include <fmt/core.h>

#include <cstdio>

#include "command.hpp"
#include "common_flags.hpp"
#include "mpc_output.hpp"
#include "output.hpp"
#include "output_folder.hpp"
#include "plot_studies.hpp"
#include "progress.hpp"
#include "updraft/studies/sensitivity.hpp"

namespace updraft::cli {

namespace {

struct SensitivityOptions {
  std::string out;
  double duration = 60.0;
  int threads = 0;
  bool no_estimate = false;
};

int sensitivity(const SensitivityOptions& opt) {
  check_core_count("--threads", opt.threads);
  const std::string out =
      opt.out.empty() ? default_output_dir(fmt::format("sensitivity-{:g}s{}", opt.duration,
                                                       opt.no_estimate ? "-no-estimate" : ""))
                      : opt.out;
  check_output_dir(out, "--out");
  OutputTransaction files(out);
  studies::SensitivityOptions so;
  so.duration_s = opt.duration;
  so.jobs = resolved_threads(opt.threads);
  so.with_estimation = !opt.no_estimate;
  studies::SensitivityResult r;
  {
    ProgressLine progress(fmt::format("sensitivity ({:g} s per case)", opt.duration));
    progress.set_detail("0 flights");
    r = studies::run_sensitivity(so, [&progress](int done, int total) {
      progress.set_detail(fmt::format("{}/{} flights", done, total));
    });
  }
  fmt::print("{:<7} {:<32} {:>8} {:>10} {:>9} {:>6}", "table", "parameter", "setting", "seed (m)",
             "ours (m)", "min V");
  if (r.with_estimation) fmt::print(" {:>9} {:>6}", "est. (m)", "min V");
  fmt::print("  flag\n");
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    const studies::SensitivityCase& c = r.cases[i];
    const control::ClosedLoopResult& f = r.flights[i];
    fmt::print("{:<7} {:<32} {:>8.4g} {:>10.4f} {:>9.2f} {:>6.2f}", c.table, c.parameter,
               c.seed_perturbation, c.seed_gain_m, f.altitude_gain_m(), f.min_airspeed_mps());
    if (r.with_estimation) {
      const control::ClosedLoopResult& e = r.estimated_flights[i];
      fmt::print(" {:>9.2f} {:>6.2f}", e.altitude_gain_m(), e.min_airspeed_mps());
    }
    const bool ours = r.breached(i), est = r.with_estimation && r.breached(i, true);
    fmt::print("  {}\n", ours || est ? fmt::format("V < {:g} m/s{}{}", r.scenario.airspeed_min_mps,
                                                   ours ? " ours" : "", est ? " est." : "")
                                     : std::string());
  }
  fmt::print("{} of {} cases breach the {:g} m/s airspeed bound; {:.1f} s\n", r.breaches(),
             r.cases.size(), r.scenario.airspeed_min_mps, r.wall_time_s);
  files.add("sensitivity.md", studies::sensitivity_markdown(r));
  files.add("sensitivity.csv", studies::sensitivity_csv(r));
  files.add("sensitivity.json", json_text(studies::sensitivity_json(r)));
  add_figures(files, sensitivity_figures(r));
  files.commit();
  fmt::print("wrote {0}/sensitivity.md, {0}/sensitivity.csv, {0}/sensitivity.json\n", out);
  return kExitOk;
}

}  // namespace

void add_sensitivity_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "sensitivity", "Fly M3 with a perturbed plant, case by case, beside the published tables");
  auto opt = std::make_shared<SensitivityOptions>();
  add_out_flag(*cmd, opt->out, "out/sensitivity-<duration>s");
  cmd->add_option("--duration", opt->duration, "Simulated seconds per case (default 60)")
      ->type_name("S")
      ->check(CLI::PositiveNumber);
  add_threads_flag(*cmd, opt->threads, "Flights side by side (same result)");
  cmd->add_flag("--no-estimate", opt->no_estimate,
                "Fly each case only as the seed did (no online thermal estimation column)");
  add_verbosity_flags(*cmd);
  cmd->callback([&run, opt] { run = [opt] { return sensitivity(*opt); }; });
}

}  // namespace updraft::cli
