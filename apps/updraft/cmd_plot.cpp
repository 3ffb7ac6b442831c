// updraft plot DIR [--scenario ID|FILE]: figures of a simulate / solve / mpc output directory (see
// plot_flight.hpp), PNG (300 dpi), PDF and SVG, written into DIR.

#include <fmt/core.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "command.hpp"
#include "plot_flight.hpp"

namespace updraft::cli {

namespace {

namespace fs = std::filesystem;

struct PlotFlags {
  std::string dir;
  std::string scenario;
};

// The scenario recorded in DIR/result.json or DIR/summary.json ("source": "builtin:S1" or a
// file path), if any and loadable.
std::optional<Scenario> recorded_scenario(const fs::path& dir) {
  for (const char* name : {"result.json", "summary.json"}) {
    std::error_code ec;
    if (!fs::is_regular_file(dir / name, ec) || fs::file_size(dir / name, ec) > kMaxInputFileBytes)
      continue;
    std::ifstream in(dir / name);
    if (!in) continue;
    std::ostringstream ss;
    ss << in.rdbuf();
    const auto j = nlohmann::json::parse(ss.str(), nullptr, /*allow_exceptions=*/false);
    if (!j.is_object()) continue;
    // "source" (simulate, solve, mpc); an older mpc summary names only its builtin "scenario".
    const char* key = j.contains("source") ? "source" : "scenario";
    if (!j.contains(key) || !j[key].is_string()) continue;
    std::string source = j[key].get<std::string>();
    if (source.rfind("builtin:", 0) == 0) source = source.substr(8);
    try {
      return load_scenario(source);
    } catch (const std::exception& e) {
      std::cerr << "updraft: warning: no wind map: the recorded scenario '" << source
                << "' cannot be loaded (use --scenario)\n";
      return std::nullopt;
    }
  }
  return std::nullopt;
}

int plot(const PlotFlags& f) {
  const fs::path dir = f.dir;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw UsageError(
        fmt::format("{}: not a directory (expected the output directory of "
                    "'updraft simulate', 'updraft solve' or 'updraft mpc')",
                    f.dir));
  }
  std::optional<Scenario> scenario;
  if (!f.scenario.empty()) {
    scenario = load_scenario(f.scenario);
  } else {
    scenario = recorded_scenario(dir);
  }
  const auto figures = render_figures(dir, scenario ? &*scenario : nullptr);
  for (const auto& p : figures) fmt::print("{}\n", p.string());
  return kExitOk;
}

}  // namespace

void add_plot_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "plot", "Render the figures of a simulate, solve or mpc output directory (gnuplot)");
  cmd->footer(
      "Reads DIR/trajectory.csv (result.json / summary.json for titles and the scenario, "
      "plans.csv of an mpc flight) and writes DIR/{top_view,side_view,controls,energy}"
      ".{png,pdf,svg}, plus the data and the script plot.gp (docs/figures.md). Needs gnuplot on "
      "PATH, or UPDRAFT_GNUPLOT.");
  auto f = std::make_shared<PlotFlags>();
  cmd->add_option("dir", f->dir, "Output directory of 'updraft simulate', 'solve' or 'mpc'")
      ->required();
  cmd->add_option("--scenario", f->scenario,
                  "Scenario for the wind map (default: the one recorded in DIR)")
      ->type_name("ID|FILE");
  cmd->callback([&run, f] { run = [f] { return plot(*f); }; });
}

}  // namespace updraft::cli
