// updraft solve ID|FILE [--solver NAME] [--budget NAME] [--seed N] [--guess KIND|FILE]
//                [--starts N] [--workers N] [--max-time S] [--max-iterations N] [--threads N]
//                [--guess library:DIR [--neighbours K] [--library-starts N]]
//                [--set KEY=VALUE ...] [--out DIR] [--plot]
//                [--quiet|--verbose] [the NLP pipeline's --hops, --presmooth, --screen, ...]
//                [--transcription trapezoidal|hermite-simpson|radau [--intervals N]
//                 [--mesh-tolerance T] ...: collocation with mesh refinement,
//                 solve_collocation.hpp]
// Solves a closed-cycle scenario by solve_scenario_cycle (cycles/scenario_solve.hpp) and writes
// DIR/trajectory.csv (the solution re-simulated on the exact model, columns as `simulate`) and
// DIR/result.json (written for every solve that ran, whatever its outcome: solve_files.hpp);
// --plot renders the figures of `updraft plot` into DIR afterwards (a missing gnuplot: one note on
// stderr, the solve stands). Without flags it runs the project's best composition, hybrid+sqp
// under the screened budget (docs/usage.md says why). The default DIR names the scenario, solver,
// budget, guess and seed, then a hash of any other setting given (output_folder.hpp).
// --workers W (or a launch by mpirun) runs the starts of a multi-start as child processes of this
// program (solve_workers.hpp), each `updraft solve ... --start-index K`, and writes the same
// output set as the in-process multi-start.

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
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
#include "solve_workers.hpp"
#include "updraft/cycles/composition.hpp"
#include "updraft/parallel/task_farm.hpp"

namespace updraft::cli {

namespace {

// The solver and budget `updraft solve ID` runs without flags: measured in docs/usage.md.
constexpr const char* kDefaultSolver = "hybrid+sqp";

// The options that select a run's settings but are not spelled out in its default folder name;
// their values are hashed into it.
// --workers is not among them: it changes how the starts run, not the result.
const std::vector<std::string> kHashedOptions = {
    "--starts", "--max-time", "--max-iterations", "--hops", "--hop-size", "--hop-batch",
    "--presmooth", "--screen", "--screen-steps", "--set", "--neighbours", "--library-starts",
    "--option",
    // collocation (solve_collocation.hpp)
    "--transcription", "--intervals", "--mesh-tolerance", "--radau-points", "--max-refinements",
    "--scaling", "--scale", "--controls", "--hs-form"};

struct SolveFlags {
  std::string scenario;
  std::string solver = kDefaultSolver;
  std::string seed = "1";
  std::string out;
  bool plot = false;
  std::vector<std::string> settings;  // --set
  int neighbours = 4;                 // --neighbours
  int library_starts = 1;             // --library-starts
  SharedSolveFlags shared;
  int workers = 1;         // --workers: 1 = the starts in this process
  int max_iterations = 0;  // --max-iterations, if given
  int start_index = -1;    // --start-index (internal): solve start K alone
  const CLI::Option* max_iterations_option = nullptr;
  const CLI::Option* start_index_option = nullptr;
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
  return default_output_dir(name, hashed);
}

// The multi-start on worker processes (solve_workers.hpp): the same files and summary.
int solve_in_workers(const SolveFlags& f, const Scenario& scenario, const SolveSettings& s,
                     const std::string& out) {
  WorkerSolve w = solve_starts_in_workers(
      s, start_arguments(*f.command, f.scenario), out, f.workers,
      fmt::format("solve {} {} seed {}, {} starts", scenario.id, s.solver, s.seed, s.starts));
  if (!parallel::is_coordinator()) return kExitOk;  // an MPI rank that only ran starts
  nlohmann::ordered_json& r = w.result;
  r["settings"] = f.settings;  // --set, applied to the scenario of "source"
  {
    OutputTransaction files(out);
    if (!w.trajectory_csv.empty()) files.add("trajectory.csv", w.trajectory_csv);
    files.add("result.json", json_text(r));
    files.commit();
  }
  const auto& starts = r["start_outcomes"];
  const int best = r.value("best_start", 1) - 1;
  int feasible = 0;
  for (const auto& o : starts) feasible += o.value("feasible", false) ? 1 : 0;
  const auto num = [&r](const char* key) {
    return r.contains(key) && r[key].is_number() ? r[key].get<double>() : std::nan("");
  };
  fmt::print("{}: {} seed {} ({} guess, {} budget): {}, {}\n", scenario.id, s.solver, s.seed,
             guess_label(s), to_string(s.budget), r.value("status", std::string("?")),
             r.value("feasible", false)
                 ? std::string("feasible")
                 : "INFEASIBLE (" + r.value("violation", std::string()) + ")");
  fmt::print(
      "  multi-start: {} starts on {}, {} feasible, {} stopped by a cap, kept start {} "
      "(seed {}, {} guess)\n",
      s.starts,
      r["workers"].is_string() ? std::string("the MPI ranks") : r["workers"].dump() + " workers",
      feasible, w.stopped_by_cap, best + 1, starts[best]["seed"].dump(),
      starts[best].value("guess", std::string()));
  const auto closure = [&r](const char* key) {
    const auto& c = r["closure"];
    return c.contains(key) && c[key].is_number() ? c[key].get<double>() : std::nan("");
  };
  print_gain_and_closure(w.trajectory_csv.empty(), num("altitude_gain_m"), num("tf_s"),
                         num("climb_rate_mps"),
                         {closure("x_m"), closure("y_m"), closure("V_mps"), closure("gamma_rad"),
                          closure("psi_rad")},
                         num("max_closure_ratio"));
  fmt::print(
      "  {} iterations, {} cost evals, {} gradient evals, {:.3f} s in the starts, {:.3f} s "
      "elapsed\n",
      r.value("iterations", 0L), r.value("cost_evals", 0L), r.value("grad_evals", 0L),
      num("wall_time_s"), num("elapsed_s"));
  if (w.trajectory_csv.empty()) {
    throw NumericalError(fmt::format("the re-simulated cycle diverged: {} (wrote {}/result.json)",
                                     r.value("diverged", std::string()), out));
  }
  fmt::print("  wrote {}/trajectory.csv, {}/result.json\n", out, out);
  if (interrupt_signal() != 0 || w.interrupted) {
    throw Interrupted(fmt::format(
        "the multi-start stopped ({} of {} starts finished); wrote {}/trajectory.csv and "
        "{}/result.json with the best cycle so far",
        starts.size() - static_cast<std::size_t>(std::count_if(starts.begin(), starts.end(),
                                                               [](const auto& o) {
                                                                 return o.value("worker_status",
                                                                                std::string()) ==
                                                                        "cancelled";
                                                               })),
        s.starts, out, out));
  }
  if (f.plot) plot_flight_after_run(out, scenario);
  if (!r.value("usable", false)) {
    throw NumericalError(fmt::format("the solve failed ({}): {}", r.value("status", std::string()),
                                     r.value("message", std::string())));
  }
  return kExitOk;
}

int solve(const SolveFlags& f) {
  const bool collocation = f.collocation.collocation();
  if (!collocation)
    for (const char* flag :
         {"--intervals", "--mesh-tolerance", "--radau-points", "--max-refinements", "--scaling",
          "--scale", "--controls", "--hs-form"})
      if (f.command->count(flag) > 0)
        throw UsageError(std::string(flag) +
                         " applies to --transcription trapezoidal / hermite-simpson / radau");
  const std::string solver =
      collocation && f.command->count("--solver") == 0 ? std::string("ipopt") : f.solver;
  check_solver_name(solver, "--solver");
  const std::uint64_t seed = parse_seed(f.seed, "--seed");
  SolveSettings s = f.shared.settings(parse_composed_solver(solver).has_value());
  s.solver = solver;
  s.seed = seed;
  s.library_neighbours = f.neighbours;
  if (f.command->count("--neighbours") > 0 && !is_library_guess(s.guess_file)) {
    throw UsageError("--neighbours applies to --guess library:DIR");
  }
  if (f.command->count("--library-starts") > 0) {
    s.library_starts = f.library_starts;
    // Without --starts: one start per library candidate.
    if (f.command->count("--starts") == 0 && f.library_starts > 1) s.starts = f.library_starts;
    check_library_starts(s);
  }
  if (f.max_iterations_option->count() > 0) {
    if (f.max_iterations < 1) {
      throw UsageError(fmt::format("--max-iterations must be >= 1, got {}", f.max_iterations));
    }
    if (!takes_basin_hops(f.solver)) {
      throw UsageError(
          fmt::format("--max-iterations applies to NLP solvers (ipopt, sqp, nlopt:<algorithm>) and "
                      "compositions, not to '{}'",
                      f.solver));
    }
    s.max_iterations = f.max_iterations;
  }
  check_core_count("--workers", f.workers);
  if (f.start_index_option->count() > 0) {
    if (f.start_index < 0 || f.start_index >= s.starts) {
      throw UsageError(fmt::format("--start-index must be in [0, --starts = {}), got {}", s.starts,
                                   f.start_index));
    }
    s.only_start = f.start_index;
  }
  const bool mpi = parallel::launched_by_mpi() && parallel::built_with_mpi();
  if (!parallel::is_coordinator()) set_verbosity(Verbosity::kQuiet);
  Scenario scenario = load_scenario(f.scenario);
  apply_scenario_settings(scenario, f.settings);
  if (!scenario.guess_note.empty() && s.guess_file.empty() && s.guess == CycleGuessKind::kDefault) {
    print_note(scenario.id + ": " + scenario.guess_note);
  }
  const std::string out = f.out.empty() ? default_out(scenario.id, s, f) : f.out;
  check_output_dir(out, "--out");
  if (collocation) return solve_by_collocation(scenario, s, f.collocation, out, f.settings);
  if (!s.only_start && (mpi || (f.workers != 1 && s.starts > 1))) {
    checked_solve_settings(scenario, s);  // bad flags stop the run before any start
    return solve_in_workers(f, scenario, s, out);
  }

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
  if (!run.library_guess.is_null()) {
    std::string used;
    for (const auto& c : run.library_guess["cases"]) {
      used += fmt::format("{}{} (d {:.3g}, w {:.3g})", used.empty() ? "" : ", ",
                          c["case"].get<std::string>(), c["distance"].get<double>(),
                          c["weight"].get<double>());
    }
    fmt::print("  library guess: {} from {}\n", run.library_guess["chosen"].get<std::string>(),
               used);
  }
  if (!run.kept_guess.empty()) fmt::print("  kept the --guess cycle: {}\n", run.kept_guess);
  if (s.starts > 1) {
    int feasible = 0, capped = 0;
    for (const StartOutcome& o : run.starts) {
      feasible += o.feasible ? 1 : 0;
      capped += o.stopped_by_cap ? 1 : 0;
    }
    fmt::print(
        "  multi-start: {} starts, {} feasible, {} stopped by a cap, kept start {} (seed {}, {} "
        "guess)\n",
        s.starts, feasible, capped, run.best_start + 1, run.starts[run.best_start].seed,
        run.starts[run.best_start].guess);
  }
  print_gain_and_closure(!written.divergence.empty(), c.altitude_gain_m, c.tf_s, c.climb_rate_mps,
                         c.closure, c.max_closure_ratio);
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
      "Without flags: the best composition, hybrid+sqp with the screened budget (S1: about 1.5 s "
      "of CPU, within 0.5 % of the best known cycle).\n"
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
  add_workers_flag(*cmd, f->workers,
                   "Worker processes that run the starts, 0 = all cores (default 1: the starts in "
                   "this process; under mpirun: one per rank)");
  f->max_iterations_option =
      cmd->add_option("--max-iterations", f->max_iterations,
                      "Iteration limit of each NLP solve of a start, restoration included "
                      "(default: the backend's own)")
          ->type_name("N");
  f->start_index_option =
      cmd->add_option("--start-index", f->start_index, "Solve start K of the multi-start alone")
          ->type_name("K")
          ->group("");  // internal: how --workers runs one start
  cmd->add_option("--neighbours", f->neighbours,
                  "With --guess library:DIR: the nearest library cases blended and tried "
                  "(default 4)")
      ->type_name("K");
  cmd->add_option("--library-starts", f->library_starts,
                  "With --guess library:DIR: the first N starts begin from the N best-ranked "
                  "distinct candidates (the nearest cases and their blend), at most --neighbours "
                  "+ 1; --starts defaults to N (default 1)")
      ->type_name("N");
  f->collocation.add_to(*cmd);
  add_set_flag(*cmd, f->settings);
  add_out_flag(*cmd, f->out, "out/<id>-<solver>-<budget>-seed<N>...");
  add_plot_flags(*cmd, f->plot);
  add_verbosity_flags(*cmd);
  cmd->callback([&run, f] { run = [f] { return solve(*f); }; });
}

}  // namespace updraft::cli
