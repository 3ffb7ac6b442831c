// updraft bench [--scenarios S1,S2] [--solvers pso,ds,hybrid,hybrid+sqp] [--seed N] [--seeds N]
//               [--set KEY=VALUE ...] [--out DIR] [--quiet|--verbose] [solve's options]
// Runs every solver x scenario x seed (seeds seed..seed+N-1) sequentially in this process and
// writes DIR/bench.json, DIR/bench.csv (one row per run) and DIR/bench.md (per scenario and method:
// time, gain, success rate, evaluations, the seed paper's figures beside ours, every method's gap
// to the best known optimum and, when ipopt is among the solvers, its median wall time relative to
// Ipopt's in the same run). DIR/bench.partial.json holds the runs completed so far while the bench
// runs. The default DIR names the scenarios, solvers, budget and seeds, then a hash of any other
// setting given (output_folder.hpp).

#include <fmt/core.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>

#include "command.hpp"
#include "common_flags.hpp"
#include "interrupt.hpp"
#include "output.hpp"
#include "output_folder.hpp"
#include "progress.hpp"
#include "solve_common.hpp"
#include "updraft/core/stop_request.hpp"
#include "updraft/cycles/composition.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/studies/bench.hpp"
#include "updraft/studies/closed_cycle_bench.hpp"

namespace updraft::cli {

namespace {

constexpr const char* kPartialFile = "bench.partial.json";

struct BenchFlags {
  std::string scenarios = "S1,S2";
  // The seed's three methods and the project's best composition (under --budget fast or screened
  // the composition gets its short global phase, the others their default budget).
  std::string solvers = "pso,ds,hybrid,hybrid+sqp";
  std::string seed = "1";
  int seeds = 10;
  std::string out;
  std::vector<std::string> settings;  // --set
  SharedSolveFlags shared;
  const CLI::App* command = nullptr;
};

// Options not spelled out in bench's default folder name; their values are hashed into it.
const std::vector<std::string> kHashedOptions = {
    "--guess",     "--starts",    "--max-time", "--hops",         "--hop-size",
    "--hop-batch", "--presmooth", "--screen",   "--screen-steps", "--set",
    "--option"};

// out/bench-<scenarios>-<solvers>-<budget>-seeds<first>-<last>[-<hash of the other settings>].
std::string default_out(const BenchFlags& f, const SolveSettings& s, std::uint64_t first) {
  std::string name = fmt::format("bench-{}-{}-{}-seeds{}-{}", f.scenarios, f.solvers,
                                 to_string(s.budget), first, first + f.seeds - 1);
  return default_output_dir(name, given_option_values(*f.command, kHashedOptions));
}

// The line an interrupted bench ends with.
std::string bench_interrupted_summary(const std::string& out, int completed, int total) {
  if (completed == 0)
    return fmt::format("the bench stopped before its first of {} runs completed; nothing written",
                       total);
  return fmt::format("the bench stopped after {} of {} runs; {}/{} holds them", completed, total,
                     out, kPartialFile);
}

int bench(const BenchFlags& f) {
  const std::vector<std::string> scenario_ids = split_list(f.scenarios, "--scenarios");
  const std::vector<std::string> solvers = split_list(f.solvers, "--solvers");
  for (const std::string& s : solvers) check_solver_name(s, "--solvers");
  if (f.seeds < 1) throw UsageError(fmt::format("--seeds must be >= 1, got {}", f.seeds));
  const std::uint64_t first_seed = parse_seed(f.seed, "--seed");
  if (first_seed >
      std::numeric_limits<std::uint64_t>::max() - static_cast<std::uint64_t>(f.seeds)) {
    throw UsageError(fmt::format("--seed {} with --seeds {} overflows", first_seed, f.seeds));
  }
  const SolveSettings base =
      f.shared.settings(std::any_of(solvers.begin(), solvers.end(), [](const std::string& s) {
        return parse_composed_solver(s).has_value();
      }));
  const std::string out = f.out.empty() ? default_out(f, base, first_seed) : f.out;
  const bool any_hopping_solver = std::any_of(solvers.begin(), solvers.end(),
                                              [](const std::string& s) { return takes_basin_hops(s); });
  const auto needs_hopping_solver = [&](bool given, const char* flag) {
    if (given && !any_hopping_solver) {
      throw UsageError(fmt::format(
          "{} applies to NLP solvers and compositions (e.g. hybrid+sqp), and --solvers has none",
          flag));
    }
  };
  needs_hopping_solver(base.hops.value_or(0) > 0, "--hops");
  needs_hopping_solver(!base.presmoothing_m.value_or(std::vector<double>{}).empty(), "--presmooth");
  needs_hopping_solver(base.hop_batch > 1, "--hop-batch");
  needs_hopping_solver(base.screening_starts.value_or(0) > 0, "--screen");
  const bool any_composition =
      std::any_of(solvers.begin(), solvers.end(),
                  [](const std::string& s) { return parse_composed_solver(s).has_value(); });
  if (is_composition_budget(base.budget) && !any_composition) {
    throw UsageError(
        fmt::format("--budget {} applies to compositions (e.g. hybrid+sqp), and --solvers has none",
                    to_string(base.budget)));
  }
  if (is_library_guess(base.guess_file)) {
    throw UsageError(fmt::format(
        "--guess {}: bench takes no trajectory library (its runs compare solvers from one "
        "guess); warm-start single solves with 'updraft solve --guess {}'",
        base.guess_file, base.guess_file));
  }
  const studies::ClosedCycleBenchConfig config = studies::closed_cycle_bench_config(
      scenario_ids, solvers, f.seeds, guess_label(base), base, first_seed);

  // Load every scenario first: a bad name or a guess file that does not fit fails before any
  // solve.
  studies::Bench harness;
  auto position = std::make_shared<std::string>();  // "[3/20]": the run in progress
  for (const std::string& id : scenario_ids) {
    Scenario scenario = load_scenario(id);
    apply_scenario_settings(scenario, f.settings);
    if (scenario.kind != ScenarioKind::kClosedCycle) {
      throw UsageError(fmt::format("--scenarios: '{}' is not a closed-cycle scenario", id));
    }
    if (!base.guess_file.empty()) read_guess_file(base.guess_file, build_problem(scenario));
    // Each run goes through run_solve: the flags' checks, the guess file and the progress line.
    auto solve = [base, id, position](const Scenario& sc, const CycleSolveSettings& s,
                            const studies::BenchCase& c) {
      SolveSettings run_settings = base;
      static_cast<CycleSolveSettings&>(run_settings) = s;
      return run_solve(sc, run_settings,
                       fmt::format("{} {} {} seed {}", *position, id, c.solver, c.seed));
    };
    harness.add_problem(std::make_shared<studies::ClosedCycleBenchProblem>(
        std::move(scenario), static_cast<const CycleSolveSettings&>(base), solve));
  }
  check_output_dir(out, "--out");
  OutputTransaction files(out);  // the directory is made on commit

  studies::BenchOptions options;
  options.solvers = solvers;
  options.seeds.clear();
  for (int k = 0; k < f.seeds; ++k) options.seeds.push_back(first_seed + k);
  options.guesses = {guess_label(base)};
  options.baseline_solver = "ipopt";
  const nlohmann::ordered_json config_json = studies::closed_cycle_bench_config_json(config);
  options.on_start = [position, &out](const studies::BenchCase&, const std::string&, int index,
                                      int total) {
    if (stop_requested()) throw Interrupted(bench_interrupted_summary(out, index, total));
    *position = fmt::format("[{}/{}]", index + 1, total);
  };
  options.on_record = [&](const std::vector<studies::BenchRecord>& records, int total) {
    // The run in hand was stopped by the interrupt: abandoned, the partial file keeps the others.
    if (stop_requested()) {
      throw Interrupted(
          bench_interrupted_summary(out, static_cast<int>(records.size()) - 1, total));
    }
    const studies::BenchRecord& r = records.back();
    if (verbosity() != Verbosity::kQuiet)
      std::fprintf(stderr, "[%d/%d] %s %s seed %llu: %s, %s, gain %.3f m, %.2f s\n",
                   static_cast<int>(records.size()), total, r.problem.c_str(), r.solver.c_str(),
                   static_cast<unsigned long long>(r.seed), r.status.c_str(),
                   r.feasible ? "feasible" : "infeasible", r.objective, r.wall_time_s);
    std::fflush(stderr);
    // The runs so far, replaced atomically after each one: an interrupted bench keeps them. The
    // folder is replaced whole, so an earlier bench's files never stay beside them.
    nlohmann::ordered_json partial =
        studies::bench_json(studies::summarize(harness.problems(), options, records), config_json);
    partial["runs_completed"] = static_cast<int>(records.size());
    partial["runs_total"] = total;
    OutputTransaction progress(out);
    progress.add(kPartialFile, json_text(partial));
    progress.commit();
  };
  const studies::BenchReport report = harness.run(options);
  const std::string md =
      studies::bench_markdown(report, studies::closed_cycle_bench_preamble(config));
  files.add("bench.json", json_text(studies::bench_json(report, config_json)));
  files.add("bench.csv", studies::bench_csv(report));
  files.add("bench.md", md);
  files.commit();
  fmt::print("{}", md);  // the commit replaced the folder whole: the partial file is gone
  fmt::print("\nwrote {}/bench.json, {}/bench.csv, {}/bench.md\n", out, out, out);
  return kExitOk;
}

}  // namespace

void add_bench_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "bench", "Run every solver x scenario x seed and compare with the published figures");
  cmd->footer(fmt::format(
      "Writes DIR/bench.json, DIR/bench.csv and DIR/bench.md. Runs are sequential in one process, "
      "so their times are comparable. While it runs, DIR/{} holds the runs so far. Details: "
      "docs/usage.md.",
      kPartialFile));
  auto f = std::make_shared<BenchFlags>();
  f->command = cmd;
  cmd->add_option("--scenarios", f->scenarios, "Comma-separated scenarios (default S1,S2)")
      ->type_name("LIST");
  cmd->add_option("--solvers", f->solvers,
                  "Comma-separated solvers, as solve's --solver (default "
                  "pso,ds,hybrid,hybrid+sqp)")
      ->type_name("LIST");
  add_seed_flag(*cmd, f->seed, "First random seed, an integer >= 0 (default 1)");
  add_seeds_flag(*cmd, f->seeds, "Runs per solver and scenario, seeds seed..seed+N-1 (default 10)");
  f->shared.add_to(*cmd, "Starts of each run, as solve's --starts (default 1)");
  add_set_flag(*cmd, f->settings);
  add_out_flag(*cmd, f->out, "out/bench-<scenarios>-<solvers>-<budget>-seeds<first>-<last>...");
  add_verbosity_flags(*cmd);
  cmd->callback([&run, f] { run = [f] { return bench(*f); }; });
}

}  // namespace updraft::cli
