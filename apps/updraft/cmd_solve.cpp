// updraft solve ID|FILE [--solver NAME] [--budget NAME] [--seed N] [--guess KIND|FILE]
//                [--starts N] [--threads N] [--set KEY=VALUE ...] [--out DIR] [--plot]
//                [--quiet|--verbose] [the NLP pipeline's --hops, --presmooth, --screen, ...]
//                [--transcription trapezoidal|hermite-simpson|radau [--intervals N]
//                 [--mesh-tolerance T] ...: collocation with mesh refinement, solve_collocation.hpp]
// Solves a closed-cycle scenario by solve_scenario_cycle (cycles/scenario_solve.hpp) and writes
// DIR/trajectory.csv (the solution re-simulated on the exact model, columns as `simulate`) and
// DIR/result.json (written for every solve that ran, whatever its outcome: solve_files.hpp);
// --plot renders the figures of `updraft plot` into DIR afterwards (a missing gnuplot: one note on
// stderr, the solve stands). Without flags it runs the project's best composition, hybrid+sqp
// under the screened budget (docs/usage.md says why). The default DIR names the scenario, solver,
// budget, guess and seed, then a hash of any other setting given (output_folder.hpp).

#include <fmt/core.h>

#include <iostream>
#include <memory>
#include <new>

#include "command.hpp"
#include "common_flags.hpp"
#include "interrupt.hpp"
#include "output.hpp"
#include "output_folder.hpp"
#include "plot_flight.hpp"
#include "progress.hpp"
#include "solve_collocation.hpp"
#include "solve_common.hpp"
#include "solve_files.hpp"
#include "updraft/cycles/composition.hpp"

namespace updraft::cli {

namespace {

// The solver and budget `updraft solve ID` runs without flags: measured in docs/usage.md.
constexpr const char* kDefaultSolver = "hybrid+sqp";

// The options that select a run's settings but are not spelled out in its default folder name;
// their values are hashed into it.
const std::vector<std::string> kHashedOptions = {"--starts",   "--max-time",     "--hops",
                                                 "--hop-size", "--hop-batch",    "--presmooth",
                                                 "--screen",   "--screen-steps", "--set",
                                                 // collocation (solve_collocation.hpp)
                                                 "--transcription", "--intervals",
                                                 "--mesh-tolerance", "--radau-points",
                                                 "--max-refinements"};

struct SolveFlags {
  std::string scenario;
  std::string solver = kDefaultSolver;
  std::string seed = "1";
  std::string out;
  bool plot = false;
  std::vector<std::string> settings;  // --set
  SharedSolveFlags shared;
  CollocationFlags collocation;  // --transcription and its mesh flags
  const CLI::App* command = nullptr;
};

// out/<id>-<solver>-<budget>[-<guess>]-seed<N>[-<hash of the other settings given>].
std::string default_out(const std::string& id, const SolveSettings& s, const SolveFlags& f) {
  std::vector<std::string> hashed = given_option_values(*f.command, kHashedOptions);
  std::string guess;
  if (!s.guess_file.empty()) {
    guess = "-guessfile";
    hashed.push_back("--guess=" + s.guess_file);
  } else if (s.guess != CycleGuessKind::kDefault) {
    guess = "-" + guess_label(s);
  }
  std::string name =
      fmt::format("{}-{}-{}{}-seed{}", id, s.solver, to_string(s.budget), guess, s.seed);
  if (!hashed.empty()) name += "-" + settings_hash(hashed);
  return default_output_dir(name);
}

int solve(const SolveFlags& f) {
  const bool collocation = f.collocation.collocation();
  const std::string solver =
      collocation && f.command->count("--solver") == 0 ? std::string("ipopt") : f.solver;
  check_solver_name(solver, "--solver");
  const std::uint64_t seed = parse_seed(f.seed, "--seed");
  SolveSettings s = f.shared.settings(parse_composed_solver(solver).has_value());
  s.solver = solver;
  s.seed = seed;
  Scenario scenario = load_scenario(f.scenario);
  apply_scenario_settings(scenario, f.settings);
  if (!scenario.guess_note.empty() && s.guess_file.empty() && s.guess == CycleGuessKind::kDefault) {
    print_note(scenario.id + ": " + scenario.guess_note);
  }
  const std::string out = f.out.empty() ? default_out(scenario.id, s, f) : f.out;
  check_output_dir(out, "--out");
  if (collocation) return solve_by_collocation(scenario, s, f.collocation, out, f.settings);

  SolveRun run;
  try {
    run = run_solve(scenario, s, fmt::format("solve {} {} seed {}", scenario.id, s.solver, s.seed));
  } catch (const NumericalError& e) {  // the solve threw: its result.json says so
    nlohmann::ordered_json error = solve_error_json(scenario, s, e.what());
    error["settings"] = f.settings;  // --set, applied to the scenario of "source"
    OutputTransaction files(out);
    files.add("result.json", json_text(error));
    files.commit();
    throw NumericalError(fmt::format("{} (wrote {}/result.json)", e.what(), out));
  }
  nlohmann::ordered_json result = result_json(run, s);
  result["settings"] = f.settings;  // --set, applied to the scenario of "source"
  const SolveFiles written = write_solve_files(out, run, std::move(result));

  const SolverResult& r = run.result.solve;
  const CycleAnalysis& c = run.result.cycle;
  fmt::print("{}: {} seed {} ({} guess, {} budget): {}, {}\n", scenario.id, s.solver, s.seed,
             guess_label(s), to_string(s.budget), to_string(r.status),
             c.feasible ? "feasible" : "INFEASIBLE (" + c.violation + ")");
  if (!run.kept_guess.empty()) fmt::print("  kept the --guess cycle: {}\n", run.kept_guess);
  if (s.starts > 1) {
    int feasible = 0;
    for (const StartOutcome& o : run.starts) feasible += o.feasible ? 1 : 0;
    fmt::print("  multi-start: {} starts, {} feasible, kept start {} (seed {}, {} guess)\n",
               s.starts, feasible, run.best_start + 1, run.starts[run.best_start].seed,
               run.starts[run.best_start].guess);
  }
  fmt::print("  altitude gain {:.4f} m in tf = {:.4f} s ({:.4g} m/s)\n", c.altitude_gain_m, c.tf_s,
             c.climb_rate_mps);
  fmt::print(
      "  closure: x {:.3g} m, y {:.3g} m, V {:.3g} m/s, gamma {:.3g} rad, psi {:.3g} rad "
      "(max ratio {:.3g})\n",
      c.closure[0], c.closure[1], c.closure[2], c.closure[3], c.closure[4], c.max_closure_ratio);
  fmt::print("  {} iterations, {} cost evals, {} gradient evals, {:.3f} s\n", r.iterations,
             r.cost_evals, r.grad_evals, r.wall_time_s);
  if (!written.divergence.empty()) {
    throw NumericalError(fmt::format("the re-simulated cycle diverged: {} (wrote {}/result.json)",
                                     written.divergence, out));
  }
  fmt::print("  wrote {}/trajectory.csv, {}/result.json\n", out, out);
  if (interrupt_signal() != 0) {
    throw Interrupted(fmt::format(
        "the solve stopped after {} iterations ({}, {}); wrote "
        "{}/trajectory.csv and {}/result.json with the best cycle so far",
        r.iterations, to_string(r.status), c.feasible ? "feasible" : "infeasible", out, out));
  }
  if (f.plot) plot_flight_after_run(out, scenario);
  if (!is_usable(r.status)) {
    // The solvers turn an exception into a status with its what(), Ipopt reports its own status:
    // out of memory is said so.
    if (r.message.find("std::bad_alloc") != std::string::npos ||
        r.message.find("Ipopt: Insufficient_Memory") != std::string::npos) {
      throw std::bad_alloc();
    }
    throw NumericalError(fmt::format("the solve failed ({}): {}", to_string(r.status), r.message));
  }
  return kExitOk;
}

}  // namespace

void add_solve_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "solve", "Solve a closed-cycle scenario and write its trajectory and result");
  cmd->footer(
      "Without flags: the best composition, hybrid+sqp with the screened budget (S1: about 4 s "
      "of CPU, within 0.4 % of the best known cycle).\n"
      "Writes DIR/trajectory.csv and DIR/result.json. Exit 0 on a usable result (feasible or not: "
      "see 'feasible' in result.json), 1 if the solver failed, 2 on bad input. Solvers, budgets "
      "and options: docs/usage.md.");
  auto f = std::make_shared<SolveFlags>();
  f->command = cmd;
  cmd->add_option("scenario", f->scenario, "Builtin id (S1, S2) or a closed-cycle scenario file")
      ->required();
  cmd->add_option("--solver", f->solver,
                  "pso, ds, hybrid, ds-lbfgs, hybrid-lbfgs, ipopt, sqp, nlopt:<algorithm>, or "
                  "global+local such as hybrid+sqp (default hybrid+sqp)")
      ->type_name("NAME");
  add_seed_flag(*cmd, f->seed, "Random seed, an integer >= 0 (default 1)");
  f->shared.add_to(*cmd,
                   "Starts with the seeds seed..seed+N-1, the first from --guess, the others "
                   "random; keeps the best feasible (default 1)");
  f->collocation.add_to(*cmd);
  add_set_flag(*cmd, f->settings);
  add_out_flag(*cmd, f->out, "out/<id>-<solver>-<budget>-seed<N>...");
  add_plot_flags(*cmd, f->plot);
  add_verbosity_flags(*cmd);
  cmd->callback([&run, f] { run = [f] { return solve(*f); }; });
}

}  // namespace updraft::cli
