// updraft solve ID|FILE --solver pso|ds|ds-lbfgs|hybrid|hybrid-lbfgs|ipopt|sqp|nlopt:<alg>|
//                         <global>+<local>
//                [--guess default|random|manoeuvre|FILE] [--starts N] [--out DIR] [--plot]
//                [--threads N]
//                [--budget default|thorough|small|fast|screened] [--max-time S] [--hops N]
//                [--hop-size F] [--hop-batch N] [--presmooth W1,...|none]
//                [--screen N] [--screen-steps M]
//                [--seed N]
// Solves a closed-cycle scenario (MODELS.md section 4) with solve_closed_cycle (pso, ds, hybrid:
// the seed's methods; ds-lbfgs, hybrid-lbfgs: the project's variants)
// or solve_closed_cycle_nlp (Ipopt on multiple shooting, NLopt on single shooting), optionally
// as a multi-start keeping the best feasible start (--guess FILE: the first start from the
// "solution" of an earlier result.json of the same scenario, e.g. to polish it with another
// solver), and writes
// DIR/trajectory.csv (the solution re-simulated on the exact model, columns as `simulate`) and
// DIR/result.json (default DIR = out/<id>-<solver>-seed<N>); --plot renders the figures of
// `updraft plot` into DIR afterwards (a missing gnuplot: one note on stderr, the solve stands).

#include <fmt/core.h>

#include <iostream>
#include <memory>
#include <new>

#include "command.hpp"
#include "interrupt.hpp"
#include "output.hpp"
#include "plot_flight.hpp"
#include "solve_common.hpp"
#include "solve_files.hpp"

namespace updraft::cli {

namespace {

struct SolveFlags {
  std::string scenario;
  std::string solver;
  std::string seed = "1";
  std::string out;
  bool plot = false;
  SharedSolveFlags shared;
};

int solve(const SolveFlags& f) {
  check_solver_name(f.solver, "--solver");
  const std::uint64_t seed = parse_seed(f.seed, "--seed");
  SolveSettings s = f.shared.settings();
  s.solver = f.solver;
  s.seed = seed;
  const Scenario scenario = load_scenario(f.scenario);
  if (!scenario.guess_note.empty() && s.guess_file.empty() && s.guess == CycleGuessKind::kDefault) {
    fmt::print(stderr, "note: {}: {}\n", scenario.id, scenario.guess_note);
  }
  const std::string out =
      f.out.empty() ? fmt::format("out/{}-{}-seed{}", scenario.id, s.solver, s.seed) : f.out;
  check_output_dir(out, "--out");

  SolveRun run;
  try {
    run = run_solve(scenario, s, fmt::format("solve {} {} seed {}", scenario.id, s.solver, s.seed));
  } catch (const NumericalError& e) {  // the solve threw: its result.json says so
    OutputTransaction files(out);
    files.add("result.json", json_text(solve_error_json(scenario, s, e.what())));
    files.commit();
    throw NumericalError(fmt::format("{} (wrote {}/result.json)", e.what(), out));
  }
  const SolveFiles written = write_solve_files(out, run, result_json(run, s));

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
  cmd->footer(fmt::format(
      "Writes DIR/trajectory.csv (t,x,y,h,V,gamma,psi,phi,CL,Wx,Wy,Wz: the solution re-simulated "
      "on the exact model) and DIR/result.json. Exit 0 on a usable result (feasible or not: see "
      "'feasible' in result.json), 1 if the solver failed, 2 on bad input.\n"
      "--budget small runs every stage for a few iterations only (smoke tests; the cycle is "
      "poor). --budget fast (compositions only) cuts the global phase to 5 HS blocks at the first "
      "penalty scale, then runs the local solver (docs/closed_cycle_solvers.md). Compositions take {} basin hops in every budget but small "
      "unless --hops says otherwise.",
      kCompositionHops));
  auto f = std::make_shared<SolveFlags>();
  cmd->add_option("scenario", f->scenario, "Builtin id (S1, S2) or a closed-cycle scenario file")
      ->required();
  cmd->add_option(
         "--solver", f->solver,
         "pso, ds, hybrid (the seed's particle swarm, projected diagonally scaled "
         "conjugate-gradient direct shooting and hybrid search, paper 2 Tables 2-4, 2-5, 2-6), "
         "ds-lbfgs (DS with the L-BFGS direction), hybrid-lbfgs (the project's tuned HS: L-BFGS "
         "DS blocks of 60, no first swarm from a default guess), ipopt, sqp or "
         "nlopt:<algorithm> (slsqp, mma, ccsaq, lbfgs, cobyla, bobyqa, isres, crs2, direct, "
         "mlsl); or global+local, a box solver whose cycle starts an NLP solver, e.g. "
         "hybrid+sqp (the global phase runs the -lbfgs variant: hybrid+sqp = hybrid-lbfgs+sqp)")
      ->required();
  cmd->add_option("--seed", f->seed, "Random seed, integer >= 0 (default 1)");
  f->shared.add_to(*cmd,
                   "Multi-start: N starts with seeds seed..seed+N-1, the first from --guess, the "
                   "others from random guesses (random manoeuvres with --guess manoeuvre); keeps "
                   "the best feasible (default 1)");
  cmd->add_option("--out", f->out, "Output directory (default out/<id>-<solver>-seed<N>)")
      ->check(output_directory_check());
  cmd->add_flag("--plot", f->plot, "Render the figures of 'updraft plot' into DIR afterwards");
  cmd->callback([&run, f] { run = [f] { return solve(*f); }; });
}

}  // namespace updraft::cli
