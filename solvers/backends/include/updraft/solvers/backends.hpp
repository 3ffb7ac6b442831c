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
//
// The closed-cycle compositions ("hybrid+sqp", ...) are named in updraft/cycles/composition.hpp.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "updraft/solvers/backend_options.hpp"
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
// A hard iteration cap (a per-start cap of a multi-start): make_nlp_solver(name, max_iterations),
// the restoration phase included: Ipopt counts its restoration iterations in max_iter, the sparse
// SQP's max_restoration_iterations is at most max_iterations (they count in its iterations too).
std::unique_ptr<NlpSolver> make_capped_nlp_solver(const std::string& name, int max_iterations);
// The same with the backend's native options applied last (apply_backend_options: those of
// other backends are skipped), so `ipopt.max_iter` overrides the budget. Throws
// std::invalid_argument.
std::unique_ptr<NlpSolver> make_nlp_solver(const std::string& name,
                                           const std::vector<BackendOption>& options);
std::unique_ptr<NlpSolver> make_nlp_solver(const std::string& name, int max_iterations,
                                           const std::vector<BackendOption>& options);
// Every accepted name.
std::vector<std::string> solver_names();
// Whether `name` is a constrained (NLP) backend: "ipopt", "sqp" or "nlopt:<algorithm>".
bool is_nlp_solver(const std::string& name);
}  // namespace updraft::backends
