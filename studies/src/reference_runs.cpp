#include "updraft/studies/reference_runs.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "updraft/core/mesh_error.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/solvers/collocation_nlp.hpp"
#include "updraft/solvers/nlp_adapters.hpp"

namespace updraft::studies {

void ReferenceRunOptions::validate() const {
  auto fail = [](const char* field, const char* rule, double v) {
    std::ostringstream os;
    os << "ReferenceRunOptions." << field << " must be " << rule << ", got " << v;
    throw std::invalid_argument(os.str());
  };
  if (!(std::isfinite(mesh_tolerance) && mesh_tolerance > 0.0))
    fail("mesh_tolerance", "finite and > 0", mesh_tolerance);
  if (max_iterations < 1) fail("max_iterations", ">= 1", max_iterations);
  if (initial_intervals < 1) fail("initial_intervals", ">= 1", initial_intervals);
}

std::vector<std::string> reference_transcriptions() {
  return {"ms", "trapezoidal", "hermite-simpson", "radau"};
}

ReferenceRun run_reference(const reference::ReferenceProblem& problem,
                           const std::string& transcription, const std::string& solver_name,
                           const ReferenceRunOptions& options) {
  options.validate();
  const bool ms = transcription == "ms";
  const CollocationMethod method =
      ms ? CollocationMethod::kHermiteSimpson : parse_collocation_method(transcription);
  const auto solver =
      backends::make_nlp_solver(solver_name, options.max_iterations, options.backend_options);

  ReferenceRun run;
  run.problem = problem.name;
  run.transcription = transcription;
  run.solver = solver_name;
  run.reference = problem.reference_objective;
  run.tolerance = problem.relative_tolerance;
  run.applicable = ms || problem.reference_is_continuous;

  // Every record, its phase prefixed by the mesh ("mesh0/ipopt"): a record 0 starts a solve.
  std::vector<IterationRecord> history;
  int solve_index = -1;
  solver->mutable_common_options().callback = [&](const IterationRecord& r) {
    if (r.iteration == 0) ++solve_index;
    IterationRecord record = r;
    record.phase = (ms ? "ms/" : "mesh" + std::to_string(std::max(0, solve_index)) + "/") + r.phase;
    history.push_back(record);
    return !options.callback || options.callback(record);
  };
  const auto start = std::chrono::steady_clock::now();
  MultipleShooting shooting(problem.ocp, problem.controls, problem.steps);
  const Vector z_ms = reference::multiple_shooting_guess(shooting, problem);
  SolverResult result;
  if (ms) {
    result = solver->solve(MultipleShootingNlp(shooting), z_ms);
    run.iterations = result.iterations;
    run.mesh = "N = " + std::to_string(problem.steps) + " steps";
    if (is_usable(result.status)) {
      const MeshErrorEstimate est = estimate_shooting_error(shooting, result.solution);
      run.mesh_error = est.max_error;
      run.mesh_converged = est.ok && est.max_error <= options.mesh_tolerance;
    }
  } else {
    CollocationOptions collocation;
    collocation.scaling.mode = options.scaling;
    const Collocation mesh0(problem.ocp, method,
                            CollocationMesh::uniform(options.initial_intervals, method, 3),
                            collocation);
    MeshRefinementOptions refine;
    refine.tolerance = options.mesh_tolerance;
    const MeshRefinementResult r = solve_with_mesh_refinement(
        mesh0, mesh0.guess_from_trajectory(shooting.trajectory(z_ms)), *solver, refine);
    result = r.result;
    run.multipliers = r.multipliers;
    for (const MeshIteration& it : r.history) run.iterations += it.iterations;
    run.mesh_converged = r.mesh_converged;
    run.mesh_error = r.max_error;
    run.mesh = std::to_string(options.initial_intervals) + " -> " +
               std::to_string(r.collocation->intervals()) + " intervals";
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.history = thin_history(history);
  run.status = to_string(result.status);
  run.usable = is_usable(result.status);
  run.objective = result.objective;
  run.relative_error = problem.relative_error(result.objective);
  if (!std::isfinite(run.relative_error)) run.relative_error = INFINITY;
  return run;
}

}  // namespace updraft::studies
