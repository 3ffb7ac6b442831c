#pragma once
// The reference catalogue (updraft/problems/reference/catalogue.hpp) solved by name: one problem
// by one transcription and one NLP backend, checked against its published optimum. What
// `updraft reference` runs.
//
// Transcriptions: "ms" (multiple shooting on the problem's RK4 grid, exact Hessian) or a
// collocation method ("trapezoidal", "hermite-simpson", "radau": Radau with 3 points per
// interval) on a uniform mesh of `initial_intervals`, refined until the local error estimate is
// below mesh_tolerance (solve_with_mesh_refinement). Both start from the problem's documented
// guess (the collocation from its multiple-shooting guess as a trajectory). Multiple shooting's
// RK4 grid gets the same error estimate (estimate_shooting_error), reported, not refined.

#include <string>
#include <vector>

#include "updraft/core/collocation_multipliers.hpp"
#include "updraft/core/collocation_scaling.hpp"
#include "updraft/problems/reference/reference_problem.hpp"
#include "updraft/solvers/backend_options.hpp"
#include "updraft/solvers/solver.hpp"

namespace updraft::studies {

struct ReferenceRunOptions {
  double mesh_tolerance = 1e-6;  // the local error tolerance (collocation: refined to it), > 0
  int initial_intervals = 20;    // collocation: the first mesh's uniform intervals, >= 1
  int max_iterations = 1000;     // the backend's iteration budget per solve, >= 1
  // Collocation: the scaling mode of the transcription (updraft/core/collocation_scaling.hpp).
  ScalingMode scaling = ScalingMode::kNone;
  // The backends' native options (backends::parse_backend_option), applied after the budget to
  // the run's backend (options of other backends are skipped), so ipopt.max_iter overrides it.
  std::vector<backends::BackendOption> backend_options;
  // Called with every iteration record of every mesh's solve (optional; return false to stop).
  ProgressCallback callback;
  // Throws std::invalid_argument "ReferenceRunOptions.<field> must be ..., got <value>".
  void validate() const;
};

struct ReferenceRun {
  std::string problem, transcription, solver;
  std::string status;  // the last solve's SolverStatus name
  bool usable = false;
  double objective = 0.0;  // J (the catalogue minimizes)
  double reference = 0.0;  // the published optimum
  double relative_error = 0.0;
  double tolerance = 0.0;      // the source's digits (ReferenceProblem::relative_tolerance)
  std::string mesh;            // "N = 40 steps" or "20 -> 55 intervals"
  double mesh_error = 0.0;     // the final mesh's local error estimate
  bool mesh_converged = true;  // the error estimate is within mesh_tolerance
  int iterations = 0;          // summed over the meshes
  double seconds = 0.0;
  bool applicable = true;  // false: the reference is of the RK4 problem, not for collocation
  // Every iteration record of the run, mesh after mesh: each record's phase is prefixed by its
  // mesh ("mesh0/ipopt", "mesh1/ipopt", ...; iteration restarts at 0 on each mesh), thinned to
  // kMaxHistoryRecords by thin_history (solver.hpp).
  std::vector<IterationRecord> history;
  // Collocation: the last mesh's costates, multipliers and Hamiltonian
  // (updraft/core/collocation_multipliers.hpp); not available for "ms".
  CollocationMultipliers multipliers;
  // Usable and within tolerance; collocation also with its mesh converged (an RK4 grid coarser
  // than the tolerance is reported by mesh_converged, not counted against the run).
  bool passed() const {
    return applicable && usable && relative_error <= tolerance &&
           (transcription == "ms" || mesh_converged);
  }
};

// The transcription names in the order `updraft reference` lists them.
std::vector<std::string> reference_transcriptions();

// Solves `problem` (from its documented guess) by `transcription` and the backend `solver`
// (backends::make_nlp_solver). Solver failures are runs (not usable); an unknown transcription or
// solver throws std::invalid_argument naming it.
ReferenceRun run_reference(const reference::ReferenceProblem& problem,
                           const std::string& transcription, const std::string& solver,
                           const ReferenceRunOptions& options = {});

}  // namespace updraft::studies
