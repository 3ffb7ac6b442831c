#include "solve_collocation.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "collocation_guess.hpp"
#include "common_flags.hpp"
#include "command.hpp"
#include "multipliers_output.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "solve_files.hpp"
#include "updraft/core/stop_request.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/cycles/cycle_collocation.hpp"
#include "updraft/solvers/backends.hpp"

namespace updraft::cli {

namespace {

// The flags that only the multiple-shooting pipeline takes; UsageError naming the first given.
void refuse_shooting_settings(const SolveSettings& s) {
  auto refuse = [](const std::string& flag) {
    throw UsageError(flag +
                     " applies to the multiple-shooting transcription only, not to "
                     "--transcription trapezoidal / hermite-simpson / radau");
  };
  if (s.starts != 1) refuse("--starts");
  if (s.hops) refuse("--hops");
  if (s.presmoothing_m) refuse("--presmooth");
  if (s.screening_starts || s.screening_steps) refuse("--screen");
  if (s.budget != SolveBudget::kDefault) refuse("--budget");
  if (std::isfinite(s.max_time_s)) refuse("--max-time");
  if (s.hop_batch != 1) refuse("--hop-batch");
  if (s.max_iterations) refuse("--max-iterations");
  if (is_library_guess(s.guess_file)) refuse("--guess library:DIR");
}

}  // namespace

void CollocationFlags::add_to(CLI::App& cmd) {
  cmd.add_option("--transcription", transcription,
                 "multiple-shooting (default), or trapezoidal, hermite-simpson, radau: direct "
                 "collocation with mesh refinement (--solver ipopt or sqp)")
      ->type_name("NAME");
  cmd.add_option("--intervals", intervals, "Collocation: intervals of the first mesh (default 50)")
      ->type_name("N");
  cmd.add_option("--mesh-tolerance", mesh_tolerance,
                 "Collocation: largest relative local error per interval (default 1e-6)")
      ->type_name("T");
  cmd.add_option("--radau-points", radau_points,
                 "Collocation: points per Radau interval (default 3)")
      ->type_name("N");
  cmd.add_option("--max-refinements", max_refinements,
                 "Collocation: refined meshes after the first (default 8)")
      ->type_name("N");
  cmd.add_option("--scaling", scaling,
                 "Collocation: none (default) or auto (every state, control, parameter, tf and "
                 "constraint scaled from its bounds; docs/collocation.md)")
      ->type_name("MODE");
  cmd.add_option("--scale", scales,
                 "Collocation: one scale factor, e.g. state.h=1e-3, control.CL=1, "
                 "constraint.NAME=0.1, tf=0.05, objective=0.1 (repeatable)")
      ->type_name("KIND.NAME=VALUE");
  cmd.add_option("--controls", controls,
                 "Collocation: free (default: a control value at every collocation point, with "
                 "bounds at every instant) or scenario (the scenario's own control "
                 "parameterization, the problem multiple shooting solves)")
      ->type_name("free|scenario");
  cmd.add_option("--hs-form", hs_form,
                 "Collocation, hermite-simpson: separated (default: the midpoint states are "
                 "unknowns) or compressed (the midpoint states eliminated: the same NLP with "
                 "multiple shooting's size)")
      ->type_name("separated|compressed");
}

bool CollocationFlags::compressed() const {
  if (hs_form != "separated" && hs_form != "compressed")
    throw UsageError(fmt::format("--hs-form: expected separated or compressed, got '{}'", hs_form));
  if (hs_form == "compressed" && transcription != "hermite-simpson")
    throw UsageError(fmt::format(
        "--hs-form compressed applies to --transcription hermite-simpson, not {}", transcription));
  return hs_form == "compressed";
}

bool CollocationFlags::scenario_controls() const {
  if (controls == "free") return false;
  if (controls == "scenario") return true;
  throw UsageError(fmt::format("--controls: expected free or scenario, got '{}'", controls));
}

ScalingOptions CollocationFlags::scaling_options() const {
  ScalingOptions out;
  try {
    out.mode = parse_scaling_mode(scaling);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--scaling: ") + e.what());
  }
  for (const std::string& text : scales) {
    try {
      parse_scaling_override(text, out);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--scale ") + e.what());
    }
  }
  return out;
}

bool CollocationFlags::collocation() const {
  if (transcription == "multiple-shooting") return false;
  try {
    parse_collocation_method(transcription);
  } catch (const std::invalid_argument&) {
    throw UsageError(fmt::format(
        "--transcription: expected multiple-shooting, trapezoidal, hermite-simpson or radau, got "
        "'{}'",
        transcription));
  }
  return true;
}

int solve_by_collocation(const Scenario& scenario, const SolveSettings& settings,
                         const CollocationFlags& flags, const std::string& out,
                         const nlohmann::ordered_json& settings_json) {
  if (settings.solver != "ipopt" && settings.solver != "sqp") {
    throw UsageError(fmt::format("--solver {}: --transcription {} takes ipopt or sqp",
                                 settings.solver, flags.transcription));
  }
  refuse_shooting_settings(settings);
  CycleCollocationOptions options;
  options.method = parse_collocation_method(flags.transcription);
  options.intervals = flags.intervals;
  options.radau_points = flags.radau_points;
  options.refinement.tolerance = flags.mesh_tolerance;
  options.refinement.max_refinements = flags.max_refinements;
  options.scaling = flags.scaling_options();
  const bool scenario_controls = flags.scenario_controls();
  if (scenario_controls && options.scaling.mode != ScalingMode::kNone)
    throw UsageError("--scaling auto applies to --controls free only");
  options.refinement.compressed = flags.compressed();
  if (options.refinement.compressed && options.scaling.mode != ScalingMode::kNone)
    throw UsageError("--scaling auto applies to --hs-form separated only");
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    std::string what = e.what();
    for (const auto& [field, flag] :
         {std::pair<std::string, std::string>{"CycleCollocationOptions.intervals", "--intervals"},
          {"CycleCollocationOptions.radau_points", "--radau-points"},
          {"MeshRefinementOptions.tolerance", "--mesh-tolerance"},
          {"MeshRefinementOptions.max_refinements", "--max-refinements"}})
      if (what.rfind(field, 0) == 0) what = flag + what.substr(field.size());
    throw UsageError(what);
  }

  const ScenarioProblem problem = build_problem(scenario);
  const auto ocp = std::dynamic_pointer_cast<const ClosedCycleOcp>(problem.ocp);
  if (!ocp) throw UsageError(scenario.id + ": --transcription needs a closed-cycle scenario");
  try {
    options.scaling.validate_names(ocp->info());
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--scale: ") + e.what());
  }
  // The start: a --guess file (collocation_guess.hpp), else a shooting vector of the scenario's
  // problem simulated by RK4 at its steps; resampled on the first mesh.
  Trajectory guess;
  Vector theta0;  // the scenario's control parameters of a shooting guess (else fitted)
  if (!settings.guess_file.empty()) {
    guess = read_collocation_guess(settings.guess_file, problem);
  } else {
    Vector v = problem.guess;
    if (settings.guess == CycleGuessKind::kRandom) {
      v = draw_cycle_guess(*ocp, problem.controls, problem.steps, settings.seed);
    } else if (settings.guess == CycleGuessKind::kManoeuvre) {
      v = draw_manoeuvre_guess(*ocp, problem.controls, problem.steps, settings.seed);
    }
    const SingleShooting shooting(ocp, problem.controls, problem.steps);
    guess = shooting.simulate(v);
    theta0 = v.segment(shooting.layout().theta_offset(), shooting.layout().num_theta());
  }
  const auto solver = backends::make_nlp_solver(settings.solver, settings.backend_options);
  // Every iteration record of every mesh's solve, its phase prefixed by the mesh ("mesh0/ipopt";
  // a record 0 starts a solve): the progress line, --verbose's lines and result.json's
  // iteration_log. SIGINT / SIGTERM stops the solve in progress with the best so far.
  std::vector<IterationRecord> records;
  int mesh_index = -1;
  CycleCollocationResult r;
  {
    ProgressLine line(scenario.id + " " + flags.transcription);
    solver->mutable_common_options().callback = [&](const IterationRecord& record) {
      if (record.iteration == 0) ++mesh_index;
      IterationRecord labelled = record;
      labelled.phase = "mesh" + std::to_string(std::max(0, mesh_index)) + "/" + record.phase;
      records.push_back(labelled);
      line.record(labelled);
      print_iteration(labelled);
      return !stop_requested();
    };
    r = scenario_controls
            ? solve_cycle_collocation(ocp, problem.controls, guess, theta0, *solver, options)
            : solve_cycle_collocation(ocp, guess, *solver, options);
  }

  const CycleAnalysis& c = r.cycle;
  const SolverResult& s = r.refinement.result;
  long iterations = 0;
  for (const MeshIteration& m : r.refinement.history) iterations += m.iterations;
  nlohmann::ordered_json j;
  add_run_identity_json(scenario, settings, j);
  j["transcription"] = flags.transcription;
  add_solve_outcome_json(s, c, j);
  j["reintegrated"] = reintegrated_json(
      r.reintegrated, scenario_controls ? "the scenario's control parameterization"
                                        : "the collocation's control polynomial");
  j["collocated_altitude_gain_m"] = number_or_null(r.collocated_gain_m);
  j["objective"] = number_or_null(s.objective);
  j["iterations"] = iterations;
  j["wall_time_s"] = r.wall_time_s;
  nlohmann::ordered_json mesh;
  mesh["method"] = flags.transcription;
  if (options.method == CollocationMethod::kRadau) mesh["radau_points"] = flags.radau_points;
  mesh["tolerance"] = flags.mesh_tolerance;
  mesh["scaling"] = to_string(options.scaling.mode);
  mesh["scale"] = flags.scales;  // the --scale overrides, as given
  mesh["controls"] = flags.controls;
  if (options.method == CollocationMethod::kHermiteSimpson) mesh["form"] = flags.hs_form;
  mesh["converged"] = r.refinement.mesh_converged;
  mesh["max_error"] = number_or_null(r.refinement.max_error);
  mesh["message"] = r.refinement.message;
  mesh["intervals"] = r.refinement.collocation->intervals();
  // The final mesh, where "solution" lives (what --guess needs to read it back).
  mesh["breaks"] = r.refinement.collocation->mesh().breaks;
  if (options.method == CollocationMethod::kRadau)
    mesh["points"] = r.refinement.collocation->mesh().points;
  nlohmann::ordered_json history = nlohmann::ordered_json::array();
  for (const MeshIteration& m : r.refinement.history) {
    history.push_back({{"intervals", m.intervals},
                       {"variables", m.variables},
                       {"status", to_string(m.status)},
                       {"objective", number_or_null(m.objective)},
                       {"max_error", number_or_null(m.max_error)},
                       {"iterations", m.iterations},
                       {"wall_time_s", m.wall_time_s}});
  }
  mesh["history"] = std::move(history);
  j["mesh"] = std::move(mesh);
  j["multipliers"] =
      multipliers_json(r.refinement.multipliers, r.refinement.collocation->ocp().info());
  j["iteration_log"] = iterations_json(records);
  j["settings"] = settings_json;
  j["solution"] = std::vector<double>(r.solution.data(), r.solution.data() + r.solution.size());

  SolveRun run;
  run.scenario = scenario;
  run.problem = problem;
  run.result.solve = s;
  run.result.cycle = c;
  run.trajectory = r.trajectory;
  run.exact_wind = with_wind_smoothing(*ocp, 0.0)->model().wind;
  run.transcription = flags.transcription;
  const SolveFiles written = write_solve_files(out, run, std::move(j));

  fmt::print("{}: {} + {} ({} guess): {}, {}\n", scenario.id, flags.transcription, settings.solver,
             guess_label(settings), to_string(s.status),
             c.feasible ? "feasible" : "INFEASIBLE (" + c.violation + ")");
  fmt::print("  {}\n", r.refinement.brief_report());
  print_gain_and_closure(!written.divergence.empty(), c.altitude_gain_m, c.tf_s, c.climb_rate_mps,
                         c.closure, c.max_closure_ratio,
                         fmt::format(", re-integrated; collocated {:.4f} m", r.collocated_gain_m));
  fmt::print("  {} iterations, {:.3f} s\n", iterations, r.wall_time_s);
  if (!written.divergence.empty()) {
    throw NumericalError(fmt::format("the re-integrated cycle diverged: {} (wrote {}/result.json)",
                                     written.divergence, out));
  }
  fmt::print("  wrote {}/trajectory.csv, {}/result.json\n", out, out);
  if (!is_usable(s.status)) {
    throw NumericalError(fmt::format("the solve failed ({}): {}", to_string(s.status), s.message));
  }
  return kExitOk;
}

}  // namespace updraft::cli
