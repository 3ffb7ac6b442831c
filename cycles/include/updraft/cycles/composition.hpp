#pragma once
// Names of the closed-cycle compositions: "<global>+<local>", a closed-cycle method
// (closed_cycle_method_names: pso, ds, ds-lbfgs, hybrid, hybrid-lbfgs) whose cycle starts an NLP
// backend (backends::is_nlp_solver: ipopt, sqp, nlopt:<algorithm>), e.g. "hybrid+sqp"; the global
// phase runs composition_global_method(global) (hybrid -> hybrid-lbfgs) and the pair is solved by
// solve_closed_cycle_composed.

#include <optional>
#include <string>

#include "updraft/cycles/closed_cycle_nlp.hpp"

namespace updraft {

// The two halves of a composition name "<global>+<local>": global one of
// closed_cycle_method_names() and local an NLP backend (backends::is_nlp_solver). std::nullopt for
// any other name (no '+', or a half that is not one of those).
struct ComposedSolverName {
  std::string global;
  std::string local;
};
std::optional<ComposedSolverName> parse_composed_solver(const std::string& name);

// The closed-cycle transcription suited to a backend: multiple shooting (sparse, exact Hessian)
// for Ipopt and the SQP, single shooting (dense, few variables) for NLopt's algorithms. For a
// composition, the transcription of its local backend.
CycleTranscription cycle_transcription_for(const std::string& name);

}  // namespace updraft
