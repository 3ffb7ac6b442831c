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

#include "bench_summary.hpp"
#include "command.hpp"
#include "output.hpp"
#include "solve_common.hpp"
#include "updraft/solvers/backends.hpp"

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

int bench(const BenchFlags& f) {
  BenchConfig config;
  config.scenarios = split_list(f.scenarios, "--scenarios");
  config.solvers = split_list(f.solvers, "--solvers");
  for (const std::string& s : config.solvers) check_solver_name(s, "--solvers");
  if (f.seeds < 1) throw UsageError(fmt::format("--seeds must be >= 1, got {}", f.seeds));
  const SolveSettings base = f.shared.settings();
  const bool any_hopping_solver =
      std::any_of(config.solvers.begin(), config.solvers.end(),
                  [](const std::string& s) { return takes_basin_hops(s); });
  if (base.hops.value_or(0) > 0 && !any_hopping_solver) {
    throw UsageError(
        "--hops applies to NLP solvers and compositions (e.g. hybrid+sqp), and --solvers has none");
  }
  if (!base.presmoothing_m.value_or(std::vector<double>{}).empty() && !any_hopping_solver) {
    throw UsageError(
        "--presmooth applies to NLP solvers and compositions (e.g. hybrid+sqp), and --solvers has "
        "none");
  }
  if (base.hop_batch > 1 && !any_hopping_solver) {
    throw UsageError(
        "--hop-batch applies to NLP solvers and compositions (e.g. hybrid+sqp), and --solvers has "
        "none");
  }
  if (base.screening_starts.value_or(0) > 0 && !any_hopping_solver) {
    throw UsageError(
        "--screen applies to NLP solvers and compositions (e.g. hybrid+sqp), and --solvers has "
        "none");
  }
  const bool any_composition = std::any_of(
      config.solvers.begin(), config.solvers.end(),
      [](const std::string& s) { return backends::parse_composed_solver(s).has_value(); });
  if (is_composition_budget(base.budget) && !any_composition) {
    throw UsageError(
        fmt::format("--budget {} applies to compositions (e.g. hybrid+sqp), and --solvers has none",
                    to_string(base.budget)));
  }
  config.seeds = f.seeds;
  config.guess = guess_label(base);
  config.budget = to_string(base.budget);
  config.threads = base.threads;
  config.starts = base.starts;
  config.hops = base.hops.value_or(0);
  if (any_composition && base.budget != SolveBudget::kSmall && !base.hops)
    config.composition_hops =
        base.budget == SolveBudget::kScreened ? kScreenedComposition.basin_hops : kCompositionHops;
  config.hop_size = base.hop_size;
  config.hop_batch = base.hop_batch;
  config.presmoothing_m = base.presmoothing_m.value_or(std::vector<double>{});
  if (any_composition && base.budget == SolveBudget::kFast && !base.presmoothing_m)
    config.composition_presmoothing_m = kFastCompositionPresmoothing;
  if (any_composition && base.budget == SolveBudget::kScreened && !base.presmoothing_m)
    config.composition_presmoothing_m = kScreenedComposition.presmoothing_m;
  config.screening_starts = base.screening_starts.value_or(0);
  config.screening_steps = base.screening_steps.value_or(0);
  if (any_composition && base.budget == SolveBudget::kScreened) {
    config.composition_screening_starts =
        base.screening_starts.value_or(kScreenedComposition.screening_starts);
    config.composition_screening_steps =
        base.screening_steps.value_or(kScreenedComposition.screening_steps);
    config.composition_screening_restoration = kScreenedComposition.screening_restoration;
  }
  // Load every scenario first: a bad name fails before any solve.
  std::vector<Scenario> scenarios;
  for (const std::string& id : config.scenarios) {
    scenarios.push_back(load_scenario(id));
    if (scenarios.back().kind != ScenarioKind::kClosedCycle) {
      throw UsageError(fmt::format("--scenarios: '{}' is not a closed-cycle scenario", id));
    }
    // A guess file must fit every scenario: checked here, before any solve.
    if (!base.guess_file.empty()) read_guess_file(base.guess_file, build_problem(scenarios.back()));
  }
  check_output_dir(f.out, "--out");
  OutputTransaction files(f.out);  // the directory is made on commit

  std::vector<BenchRun> runs;
  const int total = static_cast<int>(scenarios.size() * config.solvers.size()) * f.seeds;
  int done = 0;
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    const Scenario& scenario = scenarios[i];
    for (const std::string& solver : config.solvers) {
      for (int seed = 1; seed <= f.seeds; ++seed) {
        SolveSettings s = base;
        s.solver = solver;
        s.seed = static_cast<std::uint64_t>(seed);
        if (!takes_basin_hops(solver)) {  // box solvers take no basin hops
          s.hops = 0;
          s.hop_batch = 1;
          s.presmoothing_m = std::vector<double>{};
        }
        if (is_composition_budget(s.budget) && !backends::parse_composed_solver(solver)) {
          // fast and screened are for compositions; the others run the default budget and take
          // --screen only with a continuation of their own (--presmooth).
          s.budget = SolveBudget::kDefault;
        }
        if (presmoothing(s).empty()) s.screening_starts = 0;
        const std::string label = fmt::format("[{}/{}] {} {} seed {}", done + 1, total,
                                              config.scenarios[i], solver, seed);
        const SolveRun run = run_solve(scenario, s, label);
        const SolverResult& r = run.result.solve;
        const CycleAnalysis& c = run.result.cycle;
        runs.push_back({config.scenarios[i], solver, s.seed, to_string(r.status),
                        is_usable(r.status), is_usable(r.status) && c.feasible, c.altitude_gain_m,
                        c.tf_s, c.max_closure_ratio, r.wall_time_s, r.cost_evals, r.grad_evals,
                        r.iterations});
        ++done;
        std::fprintf(stderr, "%s: %s, %s, gain %.3f m, %.2f s\n", label.c_str(),
                     to_string(r.status), c.feasible ? "feasible" : "infeasible", c.altitude_gain_m,
                     r.wall_time_s);
        std::fflush(stderr);
        // The runs so far, replaced atomically after each one: an interrupted bench keeps them,
        // and the complete files of an earlier bench in DIR stay until this one completes.
        nlohmann::ordered_json partial = bench_json(config, runs, summarize(config, runs));
        partial["runs_completed"] = done;
        partial["runs_total"] = total;
        OutputTransaction progress(f.out);
        progress.add(kPartialFile, json_text(partial));
        progress.commit();
      }
    }
  }
  const BenchSummary summary = summarize(config, runs);
  const std::string md = bench_markdown(config, summary);
  files.add("bench.json", json_text(bench_json(config, runs, summary)));
  files.add("bench.csv", bench_csv(runs));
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
