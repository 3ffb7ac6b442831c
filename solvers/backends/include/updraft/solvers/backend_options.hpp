#pragma once
// The backends' native options by name, as `--option BACKEND.NAME=VALUE` gives them
// (docs/usage.md "Backend options"):
//
//   ipopt.NAME   any option Ipopt 3.11 registers, by its registered type (number, integer,
//                string) and range; tol, max_iter, constr_viol_tol, linear_solver, print_level
//                and hessian_approximation set IpoptOptions' fields (set_ipopt_option)
//   nlopt.NAME   ftol_rel, ftol_abs, xtol_rel (numbers >= 0), constraint_tol (> 0), maxeval,
//                local_maxeval (integers >= 1), population (integer >= 0), seed (integer >= 0),
//                local_algorithm (an NLopt algorithm name): the NloptOptions fields
//   sqp.NAME     every SparseSqpOptions field by its name (updraft/sqp/sparse_sqp.hpp):
//                tolerance, constraint_tolerance, max_iterations, initial_barrier, ... (numbers,
//                integers, and second_order_correction as true/false)
//
// An option applies to its backend only: `--solver ipopt,sqp --option ipopt.tol=1e-9` changes
// Ipopt's runs, not the SQP's. Every option is checked whether its backend runs or not.

#include <memory>
#include <string>
#include <vector>

#include "updraft/solvers/nlp.hpp"

namespace updraft::backends {

struct BackendOption {
  std::string backend;  // "ipopt", "nlopt" or "sqp"
  std::string name;     // the backend's own name of the option
  std::string value;    // as written
};

// Parses "BACKEND.NAME=VALUE" and checks it against BACKEND (see above). Throws
// std::invalid_argument naming what is wrong: "option 'tol=1' is not BACKEND.NAME=VALUE",
// "unknown backend 'foo' in option 'foo.x=1' (expected ipopt, nlopt, sqp)",
// "unknown nlopt option 'xtol'", "sqp option tolerance: bad value 'abc' (expected a number > 0)".
BackendOption parse_backend_option(const std::string& text);

// The backend names an option can address (ipopt, nlopt, sqp), and the option names of nlopt and
// sqp (Ipopt's are Ipopt's registered options).
std::vector<std::string> option_backends();
std::vector<std::string> backend_option_names(const std::string& backend);

// Applies every option of `solver`'s backend in order (a later one overrides an earlier one);
// options of other backends are skipped. Throws std::invalid_argument as parse_backend_option
// does, and when the options together are invalid (e.g. sqp.acceptable_tolerance below
// sqp.tolerance).
void apply_backend_options(NlpSolver& solver, const std::vector<BackendOption>& options);

// Parses every text (parse_backend_option); throws on the first bad one.
std::vector<BackendOption> parse_backend_options(const std::vector<std::string>& texts);

}  // namespace updraft::backends
