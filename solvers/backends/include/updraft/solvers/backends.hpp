#pragma once
// Solver construction by name, including the Ipopt and NLopt backends (target updraft::backends,
// which links updraft::ipopt, updraft::nlopt and updraft::sqp; updraft::solvers links none of
// them).
//
//   "pso", "ds", "hybrid"      -> updraft::make_solver (box-constrained solvers)
//   "ipopt"                    -> IpoptSolver with default IpoptOptions
//   "sqp"                      -> sqp::SparseSqpSolver (updraft/sqp/sparse_sqp.hpp): the paper-3
//                                 SQP with sparse UMFPACK KKT steps; needs the exact Hessian
//   "nlopt:<algorithm>"        -> NloptSolver with NloptOptions::algorithm = <algorithm>, one of
//                                 nlopt_algorithm_names() (e.g. "nlopt:slsqp", "nlopt:cobyla")
//   "<global>+<local>"         -> a closed-cycle composition (solve_closed_cycle_composed): a
//                                 closed-cycle method (closed_cycle_method_names: pso, ds,
//                                 ds-lbfgs, hybrid, hybrid-lbfgs) whose result starts an NLP
//                                 backend, e.g. "hybrid+sqp"; the global phase runs
//                                 composition_global_method(global) (hybrid -> hybrid-lbfgs);
//                                 see parse_composed_solver

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "updraft/solvers/closed_cycle_nlp.hpp"
#include "updraft/solvers/closed_cycle_solve.hpp"
#include "updraft/solvers/factory.hpp"
#include "updraft/solvers/nlp.hpp"

namespace updraft::backends {

// Any solver above. Throws std::invalid_argument("unknown solver 'x' (expected ...)").
std::unique_ptr<Solver> make_solver(const std::string& name);
// The constrained solvers only ("ipopt", "sqp", "nlopt:<algorithm>"); throws
// std::invalid_argument.
std::unique_ptr<NlpSolver> make_nlp_solver(const std::string& name);
// The same with a budget: Ipopt max_iter, SQP max_iterations, NLopt maxeval = max_iterations
// (>= 1).
std::unique_ptr<NlpSolver> make_nlp_solver(const std::string& name, int max_iterations);
// Every accepted name.
std::vector<std::string> solver_names();
// Whether `name` is a constrained (NLP) backend: "ipopt", "sqp" or "nlopt:<algorithm>".
bool is_nlp_solver(const std::string& name);
// The closed-cycle transcription suited to a backend: multiple shooting (sparse, exact Hessian)
// for Ipopt and the SQP, single shooting (dense, few variables) for NLopt's algorithms.
// For a composition, the transcription of its local backend.
CycleTranscription cycle_transcription_for(const std::string& name);

// The two halves of a composition name "<global>+<local>": global one of
// closed_cycle_method_names() ("pso", "ds", "ds-lbfgs", "hybrid", "hybrid-lbfgs") and local an
// NLP backend (is_nlp_solver). std::nullopt for any other name (no '+', or a half
// that is not one of those).
struct ComposedSolverName {
  std::string global;
  std::string local;
};
std::optional<ComposedSolverName> parse_composed_solver(const std::string& name);

}  // namespace updraft::backends
