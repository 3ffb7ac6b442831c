// updraft bench [--scenarios S1,S2] [--solvers pso,ds,hybrid,hybrid+sqp] [--seeds N]
//               [--guess default|random|manoeuvre|FILE] [--out DIR] [--threads N]
//               [--budget default|thorough|small|fast|screened] [--max-time S] [--hops N]
//               [--hop-size F] [--hop-batch N] [--presmooth W1,...|none]
//               [--screen N] [--screen-steps M]
// Runs every solver x scenario x seed (seeds 1..N) sequentially in this process and writes
// DIR/bench.json, DIR/bench.csv (one row per run) and DIR/bench.md (per scenario and method:
// time, gain, success rate, evaluations, the seed paper's figures and the gap to the best
// feasible gain of the run; then "seed paper vs this run": the seed's methods as it describes
// them (pso, ds, hybrid) and the project's (ds-lbfgs, hybrid-lbfgs, compositions) each beside the
// seed's Table 2-9 / 2-12 figure of the method it reproduces or builds on). With --starts N each
// run is a multi-start of N starts. Per scenario the report gives the best known optimum (the
// better of this run's best and the recorded docs/best_cycles.md value), every method's gap to it
// and, when ipopt is among the solvers, each method's median wall time relative to Ipopt's in the
// same run. Default DIR = out/bench. DIR/bench.partial.json holds the runs completed so far while
// the bench runs.

#include <fmt/core.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "command.hpp"
#include "interrupt.hpp"
#include "output.hpp"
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
  int seeds = 10;
  std::string out = "out/bench";
  SharedSolveFlags shared;
};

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
  const SolveSettings base = f.shared.settings();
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
  const studies::ClosedCycleBenchConfig config = studies::closed_cycle_bench_config(
      scenario_ids, solvers, f.seeds, guess_label(base), base);

  // Load every scenario first: a bad name or a guess file that does not fit fails before any
  // solve.
  studies::Bench harness;
  auto position = std::make_shared<std::string>();  // "[3/20]": the run in progress
  for (const std::string& id : scenario_ids) {
    Scenario scenario = load_scenario(id);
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
  check_output_dir(f.out, "--out");
  OutputTransaction files(f.out);  // the directory is made on commit

  studies::BenchOptions options;
  options.solvers = solvers;
  options.seeds.clear();
  for (int seed = 1; seed <= f.seeds; ++seed) options.seeds.push_back(seed);
  options.guesses = {guess_label(base)};
  options.baseline_solver = "ipopt";
  const nlohmann::ordered_json config_json = studies::closed_cycle_bench_config_json(config);
  options.on_start = [position, &f](const studies::BenchCase&, const std::string&, int index,
                                    int total) {
    if (stop_requested()) throw Interrupted(bench_interrupted_summary(f.out, index, total));
    *position = fmt::format("[{}/{}]", index + 1, total);
  };
  options.on_record = [&](const std::vector<studies::BenchRecord>& records, int total) {
    // The run in hand was stopped by the interrupt: abandoned, the partial file keeps the others.
    if (stop_requested()) {
      throw Interrupted(
          bench_interrupted_summary(f.out, static_cast<int>(records.size()) - 1, total));
    }
    const studies::BenchRecord& r = records.back();
    std::fprintf(stderr, "[%d/%d] %s %s seed %llu: %s, %s, gain %.3f m, %.2f s\n",
                 static_cast<int>(records.size()), total, r.problem.c_str(), r.solver.c_str(),
                 static_cast<unsigned long long>(r.seed), r.status.c_str(),
                 r.feasible ? "feasible" : "infeasible", r.objective, r.wall_time_s);
    std::fflush(stderr);
    // The runs so far, replaced atomically after each one: an interrupted bench keeps them,
    // and the complete files of an earlier bench in DIR stay until this one completes.
    nlohmann::ordered_json partial =
        studies::bench_json(studies::summarize(harness.problems(), options, records), config_json);
    partial["runs_completed"] = static_cast<int>(records.size());
    partial["runs_total"] = total;
    OutputTransaction progress(f.out);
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
  std::error_code ignored;
  std::filesystem::remove(std::filesystem::path(f.out) / kPartialFile, ignored);
  fmt::print("{}", md);
  fmt::print("\nwrote {}/bench.json, {}/bench.csv, {}/bench.md\n", f.out, f.out, f.out);
  return kExitOk;
}

}  // namespace

void add_bench_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "bench", "Run every solver x scenario x seed and compare with the seed paper");
  cmd->footer(fmt::format(
      "Writes DIR/bench.json, DIR/bench.csv and DIR/bench.md. Runs are sequential in one process, "
      "so their timings are comparable; progress goes to stderr. After each run, "
      "DIR/{} holds the runs so far (bench.json's layout with runs_completed and "
      "runs_total), so an interrupted bench keeps them; it is removed when the bench "
      "completes.\n"
      "--budget small runs every stage for a few iterations only (smoke tests); --budget fast "
      "gives the compositions in --solvers (e.g. hybrid+sqp) a short global phase that only "
      "starts the local solver, then {} basin hops (unless --hops), and the other solvers their "
      "default budget.\n"
      "bench.md sets every method beside the seed paper's figure (Tables 2-9, 2-12) of the method "
      "it reproduces (pso, ds, hybrid: the seed's methods as it describes them) or builds on "
      "(ds-lbfgs, hybrid-lbfgs, compositions: the project's).",
      kPartialFile, kCompositionHops));
  auto f = std::make_shared<BenchFlags>();
  cmd->add_option("--scenarios", f->scenarios, "Comma-separated scenarios (default S1,S2)");
  cmd->add_option("--solvers", f->solvers,
                  "Comma-separated solvers: pso, ds, hybrid (the seed's methods), ds-lbfgs, "
                  "hybrid-lbfgs (the project's L-BFGS variants), ipopt, sqp, nlopt:<algorithm>, "
                  "global+local compositions such as hybrid+sqp (default "
                  "pso,ds,hybrid,hybrid+sqp; --budget screened gives hybrid+sqp its best "
                  "budget and the others their default)");
  cmd->add_option("--seeds", f->seeds, "Seeds 1..N per solver and scenario (default 10)");
  f->shared.add_to(*cmd,
                   "Multi-start per run: N starts (seeds seed..seed+N-1, the first from --guess, "
                   "the others random, or random manoeuvres with --guess manoeuvre), keeping the "
                   "best feasible (default 1)");
  cmd->add_option("--out", f->out, "Output directory (default out/bench)")
      ->check(output_directory_check());
  cmd->callback([&run, f] { run = [f] { return bench(*f); }; });
}

}  // namespace updraft::cli
