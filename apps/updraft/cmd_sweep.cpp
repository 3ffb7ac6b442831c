// updraft sweep SWEEP.toml [--out DIR] [--workers N] [--case-timeout S] [--plot]
//                         [--quiet|--verbose]
// A parameter sweep over a closed-cycle scenario (docs/sweeps.md): the sweep file
// (studies/sweep.hpp) names the base scenario, the swept keys, the solver and its options; every
// case is a child `updraft solve <base> --set KEY=VALUE ... --out DIR/cases/<case> --quiet` of
// this same binary, run by the task farm (parallel/task_farm.hpp: local worker processes with
// dynamic balancing, or MPI ranks under mpirun, where rank 0 alone writes). Each case's row
// (from its result.json, or the farm's status and reason when it failed, crashed, timed out or
// was cancelled) goes to the journal at once and sweep.csv / sweep.json / sweep.md are rewritten
// (sweep_output.hpp); rerunning the command resumes. Default DIR: out/<sweep file stem>.

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "command.hpp"
#include "common_flags.hpp"
#include "interrupt.hpp"
#include "output_folder.hpp"
#include "plot.hpp"
#include "plot_sweep.hpp"
#include "progress.hpp"
#include "solve_common.hpp"
#include "sweep_output.hpp"
#include "updraft/core/stop_request.hpp"
#include "updraft/parallel/task_farm.hpp"
#include "updraft/studies/sweep.hpp"
#include "updraft/studies/trajectory_library.hpp"

namespace updraft::cli {

namespace {

namespace fs = std::filesystem;
using studies::SweepCase;
using studies::SweepRow;
using studies::SweepSpec;

struct SweepArgs {
  std::string file;
  std::string out;
  int workers = 0;
  double case_timeout_s = 0.0;  // 0 = the sweep file's (or none)
  bool plot = false;
  bool warm_start = false;  // --warm-start
  const CLI::Option* case_timeout_option = nullptr;
  const CLI::Option* workers_option = nullptr;
};

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The long names of `updraft solve`'s flags, from the command itself.
std::vector<std::string> solve_flag_names() {
  CLI::App app;
  Runner ignored;
  add_solve_command(app, ignored);
  std::vector<std::string> names;
  for (const CLI::Option* o : app.get_subcommand("solve")->get_options()) {
    for (const std::string& n : o->get_lnames()) names.push_back(n);
  }
  return names;
}

// The child's arguments after the program: solve <base> --solver ... --out DIR/cases/<id> --quiet.
std::vector<std::string> case_arguments(const SweepSpec& spec, const SweepCase& c,
                                        const fs::path& out) {
  std::vector<std::string> a = {"solve", spec.base_resolved, "--solver", spec.solver};
  if (!spec.budget.empty()) a.insert(a.end(), {"--budget", spec.budget});
  a.insert(a.end(), {"--starts", std::to_string(spec.starts)});
  if (spec.seed) a.insert(a.end(), {"--seed", std::to_string(*spec.seed)});
  for (const std::string& s : studies::sweep_settings(spec, c)) a.insert(a.end(), {"--set", s});
  for (const auto& [name, value] : spec.options) {
    a.push_back("--" + name);
    if (!value.empty()) a.push_back(value);
  }
  a.insert(a.end(), {"--out", (out / "cases" / c.id).string(), "--quiet"});
  return a;
}

// The checks that need the scenario and the program's names: exit 2 before anything is written.
void check_against_program(const SweepSpec& spec, const std::vector<SweepCase>& cases,
                           const fs::path& out) {
  const std::string& file = spec.file;
  try {
    check_solver_name(spec.solver, "solver");
    if (!spec.budget.empty()) parse_budget(spec.budget, "budget");
  } catch (const UsageError& e) {
    throw UsageError(fmt::format("{}: {}", file, e.what()));
  }
  Scenario base;
  try {
    base = load_scenario(spec.base_resolved);
  } catch (const ScenarioError& e) {
    throw UsageError(fmt::format("{}: base: {}", file, e.what()));
  }
  if (base.kind != ScenarioKind::kClosedCycle) {
    throw UsageError(fmt::format("{}: base: '{}' is not a closed-cycle scenario (sweep solves "
                                 "closed cycles, as `updraft solve` does)",
                                 file, spec.base));
  }
  // Every value of every key applied alone to the base scenario.
  auto try_value = [&](const std::string& key, double value) {
    Scenario s = base;
    try {
      apply_scenario_settings(s, {key + "=" + studies::sweep_number(value)}, "--set");
    } catch (const UsageError& e) {
      std::string why = e.what();
      const std::string prefix = "--set " + key + ": ";
      if (why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
      throw UsageError(fmt::format("{}: vary.{}: {} = {}: {}", file, key, key,
                                   studies::sweep_number(value), why));
    }
  };
  for (const studies::SweepAxis& a : spec.axes)
    for (const double v : a.values) try_value(a.key, v);
  for (const studies::SweepLhsKey& l : spec.lhs) try_value(l.key, l.from), try_value(l.key, l.to);
  // The first case's command line as `solve` parses it: the [options] values.
  CLI::App app;
  Runner ignored;
  add_solve_command(app, ignored);
  std::vector<std::string> args = case_arguments(spec, cases.front(), out);
  args.pop_back();  // --quiet: a parse must not change this process's verbosity
  std::reverse(args.begin(), args.end());
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    throw UsageError(fmt::format("{}: options: {}", file, e.what()));
  }
}

std::string self_executable() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw UsageError("sweep: cannot find this program's path (/proc/self/exe): " + ec.message());
  return self.string();
}

// The row of a case from the farm's result: its result.json if the child wrote one.
SweepRow case_row(const SweepCase& c, const parallel::TaskResult& t, const fs::path& out) {
  SweepRow row;
  const fs::path result = out / "cases" / c.id / "result.json";
  std::error_code ec;
  const bool ran = t.status == parallel::TaskStatus::kSucceeded ||
                   t.status == parallel::TaskStatus::kFailed;
  nlohmann::json j;
  if (ran && fs::exists(result, ec)) j = nlohmann::json::parse(read_text_file(result.string()), nullptr, false);
  if (ran && j.is_object() && j.contains("status")) {
    row = studies::sweep_row_from_result(c, j);
    if (t.status == parallel::TaskStatus::kFailed && row.reason.empty())
      row.reason = t.reason;
  } else {
    row.id = c.id;
    row.index = c.index;
    row.values = c.values;
    row.dir = "cases/" + c.id;
    row.status = t.status == parallel::TaskStatus::kSucceeded ? "failed" : parallel::to_string(t.status);
    row.reason = t.status == parallel::TaskStatus::kSucceeded
                     ? "exited 0 without a readable result.json"
                     : t.reason;
    if (t.status == parallel::TaskStatus::kFailed) row.status = "failed";
    // The child's own last error line says why (e.g. "updraft: error: ...").
    if (t.status == parallel::TaskStatus::kFailed) {
      std::istringstream log(read_text_file((out / "logs" / (c.id + ".log")).string()));
      std::string line, last;
      while (std::getline(log, line))
        if (line.rfind("updraft: ", 0) == 0) last = line;
      if (!last.empty()) row.reason += ": " + last;
    }
  }
  row.wall_s = t.wall_s;
  row.worker = t.worker;
  row.host = t.host;
  return row;
}

// The scale of each swept parameter for distances between cases: its range over the cases
// (|value|, or 1 for 0, when it takes one value), as the library's index uses.
std::vector<double> case_scales(const std::vector<SweepCase>& cases, std::size_t parameters) {
  std::vector<double> scales(parameters, 1.0);
  for (std::size_t i = 0; i < parameters; ++i) {
    double lo = cases.front().values[i], hi = lo;
    for (const SweepCase& c : cases) lo = std::min(lo, c.values[i]), hi = std::max(hi, c.values[i]);
    scales[i] = hi > lo ? hi - lo : (lo != 0.0 ? std::abs(lo) : 1.0);
  }
  return scales;
}

// The cases to run, in phases: one phase of every case (cold), or with --warm-start the
// library's schedule (studies::warm_start_schedule: a spread of cold cases, then waves each
// warm-started from the cases solved before it), without the cases already completed.
std::vector<std::vector<std::size_t>> run_phases(const std::vector<SweepCase>& cases,
                                                 const std::vector<bool>& completed,
                                                 std::size_t parameters, bool warm_start,
                                                 int wave_size) {
  std::vector<std::vector<std::size_t>> phases;
  auto add = [&](const std::vector<std::size_t>& indices) {
    std::vector<std::size_t> phase;
    for (const std::size_t i : indices)
      if (!completed[i]) phase.push_back(i);
    if (!phase.empty()) phases.push_back(std::move(phase));
  };
  if (!warm_start || parameters == 0) {
    std::vector<std::size_t> all(cases.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
    add(all);
    return phases;
  }
  std::vector<std::vector<double>> points;
  for (const SweepCase& c : cases) points.push_back(c.values);
  studies::WarmStartScheduleOptions options;
  options.wave_size = wave_size;
  const studies::WarmStartSchedule schedule =
      studies::warm_start_schedule(points, case_scales(cases, parameters), options);
  add(std::vector<std::size_t>(schedule.cold.begin(), schedule.cold.end()));
  for (const std::vector<int>& wave : schedule.waves)
    add(std::vector<std::size_t>(wave.begin(), wave.end()));
  return phases;
}

// Builds DIR/library from the feasible rows so far; false (with a note) when none is feasible.
bool refresh_library(const fs::path& out, bool quiet_if_empty) {
  try {
    const studies::TrajectoryLibrary library = studies::build_library(out.string());
    return !library.cases.empty();
  } catch (const studies::LibraryError& e) {
    if (!quiet_if_empty) print_note(std::string("no trajectory library: ") + e.what());
    return false;
  }
}

int sweep(const SweepArgs& args) {
  SweepSpec spec;
  try {
    spec = studies::load_sweep(args.file, solve_flag_names());
  } catch (const studies::SweepError& e) {
    throw UsageError(e.what());
  }
  check_core_count("--workers", args.workers);
  if (args.case_timeout_option != nullptr && args.case_timeout_option->count() > 0) {
    if (!(args.case_timeout_s > 0.0) || !std::isfinite(args.case_timeout_s))
      throw UsageError(fmt::format("--case-timeout must be a finite number of seconds > 0, got {}",
                                   args.case_timeout_s));
    spec.case_timeout_s = args.case_timeout_s;
  }
  const std::vector<SweepCase> cases = studies::sweep_cases(spec);
  const fs::path out =
      args.out.empty() ? fs::path(default_output_dir(fs::path(args.file).stem().string()))
                       : fs::path(args.out).lexically_normal();
  check_against_program(spec, cases, out);
  // Under MPI every rank builds the same task list from the journal as it is before rank 0
  // appends to it: rank 0 appends rows only inside run_tasks, after MPI_Init, which every rank
  // enters after reading here.
  const SweepFolderState state = read_sweep_folder(out, spec, parallel::is_coordinator());

  // The completed rows kept (same case, same parameters); every other case runs.
  std::vector<std::optional<SweepRow>> rows(cases.size());
  for (const SweepRow& r : state.rows) {
    if (r.index < cases.size() && r.completed() && r.values == cases[r.index].values)
      rows[r.index] = r;
  }
  const std::string program = self_executable();
  std::vector<bool> completed(cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i) completed[i] = rows[i].has_value();
  const std::size_t kept = static_cast<std::size_t>(std::count(completed.begin(), completed.end(), true));
  const std::size_t to_run = cases.size() - kept;
  // The tasks of one phase; `warm`: each case starts from the library of the cases solved so far.
  std::vector<std::size_t> task_case;
  auto phase_tasks = [&](const std::vector<std::size_t>& phase, bool warm) {
    std::vector<parallel::Task> tasks;
    task_case.clear();
    for (const std::size_t index : phase) {
      const SweepCase& c = cases[index];
      parallel::Task t;
      t.id = c.id;
      t.argv = {program};
      for (std::string& a : case_arguments(spec, c, out)) t.argv.push_back(std::move(a));
      if (warm) t.argv.insert(t.argv.end(), {"--guess", "library:" + out.string()});
      t.log_file = out / "logs" / (c.id + ".log");
      tasks.push_back(std::move(t));
      task_case.push_back(index);
    }
    return tasks;
  };


  parallel::FarmOptions farm;
  // Under mpirun, one case per rank unless --workers says otherwise.
  const bool mpi = parallel::launched_by_mpi() && parallel::built_with_mpi();
  farm.workers = mpi && args.workers_option->count() == 0 ? 1 : args.workers;
  farm.task_timeout_s = spec.case_timeout_s;
  farm.stop_requested = [] { return stop_requested(); };
  try {
    parallel::validate(farm);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("sweep: ") + e.what());
  }
  const bool coordinator = parallel::is_coordinator();
  std::unique_ptr<SweepJournalWriter> journal;
  const auto started = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  };
  auto current_rows = [&] {
    std::vector<SweepRow> list;
    for (const auto& r : rows)
      if (r) list.push_back(*r);
    return list;
  };
  std::vector<std::string> figures;
  auto write_tables = [&](const std::vector<SweepRow>& list) {
    write_file_atomically(out / "sweep.csv", studies::sweep_csv(spec, list));
    write_file_atomically(out / "sweep.json", json_text(studies::sweep_json(spec, list, cases.size())));
    write_file_atomically(out / "sweep.md",
                          sweep_markdown(spec, list, cases.size(), elapsed(), figures));
  };
  std::unique_ptr<ProgressLine> progress;
  std::size_t done = 0, failed = 0;
  if (coordinator) {
    journal = std::make_unique<SweepJournalWriter>(out, spec, read_text_file(args.file), state.resume);
    for (std::size_t i = 0; i < cases.size(); ++i) {
      if (completed[i]) continue;
      std::error_code ec;
      fs::remove_all(out / "cases" / cases[i].id, ec);  // a failed attempt's files
    }
    write_tables(current_rows());
    if (state.resume)
      print_note(fmt::format("{}: resuming: {} of {} cases completed, {} to run", out.string(),
                             kept, cases.size(), to_run));
    progress = std::make_unique<ProgressLine>(fmt::format("sweep {}", spec.file));
    progress->set_detail(fmt::format("{}/{} cases", kept, cases.size()));
  }
  auto on_result = [&](const parallel::TaskResult& t) {
    const SweepCase& c = cases[task_case[t.index]];
    SweepRow row = case_row(c, t, out);
    ++done;
    failed += row.completed() ? 0 : 1;
    journal->append(row);
    rows[c.index] = std::move(row);
    write_tables(current_rows());
    progress->set_detail(fmt::format("{}/{} cases{}", kept + done, cases.size(),
                                     failed ? fmt::format(", {} failed", failed) : ""));
  };
  // on_result must not throw: a write that fails is reported after the farm stops.
  std::string write_error;
  auto guarded = [&](const parallel::TaskResult& t) {
    if (!write_error.empty()) return;
    try {
      on_result(t);
    } catch (const std::exception& e) {
      write_error = e.what();
      request_stop(SIGTERM);
    }
  };
  const std::vector<std::vector<std::size_t>> phases = run_phases(
      cases, completed, spec.parameters().size(), args.warm_start,
      mpi ? 0 : (farm.workers == 0 ? static_cast<int>(std::thread::hardware_concurrency()) : farm.workers));
  for (std::size_t p = 0; p < phases.size() && stop_requested() == false; ++p) {
    // Every phase after the first (or after completed cases) starts from the library. Under MPI
    // every rank must build the same task list, so the phase is warm whatever rank 0 finds (a
    // library without a feasible case fails those cases, and a rerun resumes them); in one
    // process, a phase with no feasible case before it runs cold.
    bool warm = args.warm_start && (p > 0 || kept > 0);
    if (warm && coordinator && !refresh_library(out, true) && !mpi) warm = false;
    parallel::run_tasks(phase_tasks(phases[p], warm), farm, guarded);
    if (!write_error.empty()) break;
  }
  if (!coordinator) return kExitOk;
  progress->stop();
  if (!write_error.empty()) throw UsageError(write_error);

  const std::vector<SweepRow> list = current_rows();
  if (args.plot && !list.empty()) {
    const FigureSet set = sweep_figures(spec, list);
    try {
      for (const FigureFile& f : render_figure_set(set)) {
        write_file_atomically(out / f.name, f.bytes);
        if (f.name.ends_with(".png") || f.name.ends_with(".pdf") || f.name.ends_with(".svg"))
          figures.push_back(f.name);
      }
    } catch (const std::exception& e) {
      if (interrupt_signal() == 0) print_note(std::string("no figures: ") + e.what());
    }
  }
  write_tables(list);

  std::size_t feasible = 0, incomplete = 0;
  const SweepRow* best = nullptr;
  for (const SweepRow& r : list) {
    incomplete += r.completed() ? 0 : 1;
    if (r.feasible && std::isfinite(r.gain_m)) {
      ++feasible;
      if (best == nullptr || r.gain_m > best->gain_m) best = &r;
    }
  }
  fmt::print("sweep {}: {} cases ({} run now, {} kept), {} feasible, {} failed, crashed, timed out "
             "or cancelled; {:.1f} s\n",
             spec.file, cases.size(), done, kept, feasible, incomplete, elapsed());
  if (best != nullptr) {
    std::string where;
    const std::vector<std::string> keys = spec.parameters();
    for (std::size_t i = 0; i < keys.size(); ++i)
      where += fmt::format("{}{}={}", i ? " " : "", keys[i], studies::sweep_number(best->values[i]));
    fmt::print("  best: {} {:.4f} m ({})\n", best->id, best->gain_m, where);
  }
  const bool library = feasible > 0 && interrupt_signal() == 0 && refresh_library(out, false);
  fmt::print("  wrote {0}/sweep.csv, {0}/sweep.json, {0}/sweep.md{1}{2}\n", out.string(),
             figures.empty() ? "" : " and the figures",
             library ? fmt::format(", and the trajectory library {}/library", out.string()) : "");
  if (interrupt_signal() != 0) {
    throw Interrupted(fmt::format(
        "the sweep stopped with {} of {} cases completed; {}/sweep.csv holds them, the same "
        "command resumes",
        list.size() - incomplete, cases.size(), out.string()));
  }
  return kExitOk;
}

}  // namespace

void add_sweep_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Solve a scenario over a grid or Latin hypercube of parameters, in parallel");
  auto args = std::make_shared<SweepArgs>();
  cmd->add_option("sweep", args->file, "The sweep file (TOML; docs/sweeps.md)")->required();
  add_out_flag(*cmd, args->out, "out/<sweep file name without .toml>");
  args->workers_option = add_workers_flag(*cmd, args->workers,
                                          "Cases run at once on this machine, 0 = all cores "
                                          "(default 0); under mpirun: per rank (default 1)");
  args->case_timeout_option =
      cmd->add_option("--case-timeout", args->case_timeout_s,
                      "Wall-time limit of one case in seconds (default: the sweep file's "
                      "case_timeout_s, else none)")
          ->type_name("S");
  cmd->add_flag("--warm-start", args->warm_start,
                "Solve a spread of cases cold, then the others in waves, each from the library of "
                "the cases solved before it (docs/trajectory_library.md)");
  add_plot_flags(*cmd, args->plot);
  add_verbosity_flags(*cmd);
  cmd->footer(
      "Writes DIR/sweep.csv, sweep.json, sweep.md (rows as cases complete), cases/<case>/ (each "
      "case's solve), logs/<case>.log and library/ (the trajectory library of the feasible "
      "cases). Rerunning the same command resumes: completed cases "
      "are kept, failed, crashed, timed-out and cancelled ones run again. Under `mpirun -np N` "
      "the cases run on the MPI ranks. Exit 0 when every case has a row (failed cases included), "
      "2 on bad input. docs/sweeps.md.");
  cmd->callback([&run, args] { run = [args] { return sweep(*args); }; });
}

}  // namespace updraft::cli
