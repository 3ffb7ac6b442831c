// updraft sensitivity [--out DIR] [--duration S] [--jobs N]: the seed's Tables 3-9 .. 3-12 on M3
// (studies/sensitivity.hpp). Writes DIR/sensitivity.csv and DIR/summary.json (default DIR =
// out/sensitivity); a line on stderr after each case.

#include <fmt/core.h>

#include <cstdio>

#include "command.hpp"
#include "mpc_output.hpp"
#include "output.hpp"
#include "plot_studies.hpp"
#include "updraft/studies/sensitivity.hpp"

namespace updraft::cli {

namespace {

struct SensitivityOptions {
  std::string out;
  double duration = 60.0;
  int jobs = 2;
};

int sensitivity(const SensitivityOptions& opt) {
  const std::string out = opt.out.empty() ? "out/sensitivity" : opt.out;
  OutputTransaction files(out);
  const studies::SensitivityResult r =
      studies::run_sensitivity(opt.duration, opt.jobs, [](int done, int total) {
        std::fprintf(stderr, "sensitivity: %d/%d cases flown\n", done, total);
        std::fflush(stderr);
      });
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
