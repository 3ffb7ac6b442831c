// updraft sensitivity [--out DIR] [--duration S] [--threads N] [--quiet|--verbose]: the
// published Tables 3-9 .. 3-12 on M3 (studies/sensitivity.hpp). Writes DIR/sensitivity.csv and
// DIR/summary.json (default DIR = out/sensitivity-<duration>s); a progress line on stderr.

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
};

int sensitivity(const SensitivityOptions& opt) {
  if (opt.threads < 0)
    throw UsageError(fmt::format("--threads must be >= 0 (0 = all cores), got {}", opt.threads));
  const std::string out = opt.out.empty()
                              ? default_output_dir(fmt::format("sensitivity-{:g}s", opt.duration))
                              : opt.out;
  check_output_dir(out, "--out");
  OutputTransaction files(out);
  studies::SensitivityResult r;
  {
    ProgressLine progress(fmt::format("sensitivity ({:g} s per case)", opt.duration));
    progress.set_detail("0 cases flown");
    r = studies::run_sensitivity(
        opt.duration, resolved_threads(opt.threads), [&progress](int done, int total) {
          progress.set_detail(fmt::format("{}/{} cases flown", done, total));
        });
  }
  fmt::print("{:<6} {:<28} {:>9} {:>10} {:>10} {:>8}\n", "table", "parameter", "seed pert", "seed (m)",
             "ours (m)", "min V");
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    const studies::SensitivityCase& c = r.cases[i];
    fmt::print("{:<6} {:<28} {:>9.4g} {:>10.4f} {:>10.4f} {:>8.3f}\n", c.table, c.parameter,
               c.seed_perturbation, c.seed_gain_m, r.flights[i].altitude_gain_m(),
               r.flights[i].min_airspeed_mps());
  }
  files.add("sensitivity.csv", studies::sensitivity_csv(r));
  files.add("summary.json", json_text(studies::sensitivity_summary(r)));
  add_figures(files, sensitivity_figures(r));
  files.commit();
  fmt::print("wrote {}/sensitivity.csv, {}/summary.json\n", out, out);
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
  add_threads_flag(*cmd, opt->threads, "Cases flown side by side (same result)");
  add_verbosity_flags(*cmd);
  cmd->callback([&run, opt] { run = [opt] { return sensitivity(*opt); }; });
}

}  // namespace updraft::cli
