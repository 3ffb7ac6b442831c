#include "common_flags.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>

#include "command.hpp"
#include "progress.hpp"
#include "updraft/control/mpc.hpp"

namespace updraft::cli {

CLI::Option* add_threads_flag(CLI::App& cmd, int& threads, const std::string& what) {
  return cmd
      .add_option("--threads", threads,
                  fmt::format("{}, 0 = all cores (default {})", what, threads))
      ->type_name("N");
}

int resolved_threads(int threads) {
  if (threads > 0) return threads;
  return std::max(1u, std::thread::hardware_concurrency());
}

CLI::Option* add_workers_flag(CLI::App& cmd, int& workers, const std::string& help) {
  return cmd.add_option("--workers", workers, help)->type_name("N");
}

void check_core_count(const std::string& flag, int count) {
  if (count < 0) {
    throw UsageError(fmt::format("{} must be >= 0 (0 = all cores), got {}", flag, count));
  }
}

CLI::Option* add_seed_flag(CLI::App& cmd, std::string& seed, const std::string& help) {
  return cmd.add_option("--seed", seed, help)->type_name("N");
}

CLI::Option* add_seeds_flag(CLI::App& cmd, int& seeds, const std::string& help) {
  return cmd.add_option("--seeds", seeds, help)->type_name("N");
}

CLI::Option* add_set_flag(CLI::App& cmd, std::vector<std::string>& settings) {
  return cmd
      .add_option("--set", settings,
                  "Change a scenario value, e.g. glider.mass_kg=2.5 (repeatable; the keys: "
                  "docs/usage.md)")
      ->type_name("KEY=VALUE")
      ->take_all();
}

void apply_plant_settings(control::PlantModel& plant, const std::vector<std::string>& settings,
                          const std::string& flag) {
  for (const std::string& s : settings) {
    try {
      control::apply_plant_setting(plant, s);
    } catch (const std::invalid_argument& e) {
      std::string what = e.what();
      if (what.rfind("--set", 0) == 0) what = flag + what.substr(5);
      throw UsageError(what);
    }
  }
}

void apply_scenario_settings(Scenario& scenario, const std::vector<std::string>& settings,
                             const std::string& flag) {
  if (settings.empty()) return;
  control::PlantModel model{scenario.glider, scenario.wind};
  apply_plant_settings(model, settings, flag);
  if (model.moving_thermal()) {
    throw UsageError(flag +
                     ": thermal.drift_x_mps, thermal.drift_y_mps, thermal.lean_x and "
                     "thermal.lean_y move the simulated plant's thermal only (mpc --plant)");
  }
  scenario.glider = model.glider;
  scenario.wind = model.wind;
  if (scenario.kind == ScenarioKind::kClosedCycle && scenario.guess_note.empty()) {
    scenario.guess_note = flag +
                          " changes the glider or wind; the initial guess is the scenario's, not "
                          "re-trimmed";
  }
}

CLI::Option* add_backend_option_flag(CLI::App& cmd, std::vector<std::string>& options) {
  return cmd
      .add_option("--option", options,
                  "A native option of an NLP backend, e.g. ipopt.tol=1e-9, ipopt.max_iter=200, "
                  "nlopt.xtol_rel=1e-8, sqp.max_iterations=50 (repeatable; docs/usage.md)")
      ->type_name("BACKEND.NAME=VALUE")
      ->take_all();
}

std::vector<backends::BackendOption> parse_backend_option_flags(
    const std::vector<std::string>& options) {
  for (const std::string& text : options) {
    try {
      backends::parse_backend_option(text);
    } catch (const std::invalid_argument& e) {
      throw UsageError("--option " + text + ": " + e.what());
    }
  }
  try {
    return backends::parse_backend_options(options);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--option: ") + e.what());
  }
}

void print_iteration(const IterationRecord& record) {
  if (verbosity() != Verbosity::kVerbose) return;
  std::fprintf(stderr, "%s\n", format_iteration(record).c_str());
  std::fflush(stderr);
}

nlohmann::ordered_json iterations_json(const std::vector<IterationRecord>& history) {
  auto value = [](double v) {
    return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
  };
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (const IterationRecord& r : thin_history(history)) {
    rows.push_back({{"phase", r.phase},
                    {"iteration", r.iteration},
                    {"objective", value(r.objective)},
                    {"inf_pr", value(r.constraint_violation)},
                    {"inf_du", value(r.dual_infeasibility)},
                    {"step", value(r.step_size)},
                    {"regularization", value(r.regularization)},
                    {"cost_evals", r.cost_evals},
                    {"grad_evals", r.grad_evals},
                    {"elapsed_s", r.elapsed_s}});
  }
  return rows;
}

CLI::Option* add_plot_flags(CLI::App& cmd, bool& plot) {
  return cmd
      .add_flag("--plot,!--no-plot", plot,
                "Render the figures into the output folder, or not (default: not)")
      ->default_str("");
}

CLI::Option* add_out_flag(CLI::App& cmd, std::string& out, const std::string& default_help) {
  return cmd.add_option("--out", out, "Output folder (default " + default_help + ")")
      ->check(output_directory_check())
      ->type_name("DIR");
}

}  // namespace updraft::cli
