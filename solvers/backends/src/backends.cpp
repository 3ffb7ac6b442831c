#include "updraft/solvers/backends.hpp"

#include <algorithm>
#include <stdexcept>

#include "updraft/solvers/ipopt_solver.hpp"
#include "updraft/solvers/nlopt_solver.hpp"
#include "updraft/sqp/sparse_sqp.hpp"

namespace updraft::backends {

namespace {

std::string expected_list() {
  std::string s;
  for (const auto& n : solver_names()) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

std::vector<std::string> solver_names() {
  std::vector<std::string> names = {"pso", "ds", "hybrid", "ipopt", "sqp"};
  for (const auto& a : nlopt_algorithm_names()) names.push_back("nlopt:" + a);
  return names;
}

std::unique_ptr<NlpSolver> make_nlp_solver(const std::string& name) {
  if (name == "ipopt") return std::make_unique<IpoptSolver>();
  if (name == "sqp") return std::make_unique<sqp::SparseSqpSolver>();
  const std::string prefix = "nlopt:";
  if (name.rfind(prefix, 0) == 0) {
    const std::string algorithm = name.substr(prefix.size());
    for (const auto& a : nlopt_algorithm_names()) {
      if (a == algorithm) {
        NloptOptions options;
        options.algorithm = algorithm;
        return std::make_unique<NloptSolver>(options);
      }
    }
  }
  throw std::invalid_argument("unknown solver '" + name + "' (expected " + expected_list() + ")");
}

std::unique_ptr<NlpSolver> make_nlp_solver(const std::string& name, int max_iterations) {
  if (max_iterations < 1) {
    throw std::invalid_argument("max_iterations must be >= 1, got " +
                                std::to_string(max_iterations));
  }
  std::unique_ptr<NlpSolver> solver = make_nlp_solver(name);
  if (auto* ipopt = dynamic_cast<IpoptSolver*>(solver.get())) {
    ipopt->mutable_options().max_iterations = max_iterations;
  } else if (auto* sparse_sqp = dynamic_cast<sqp::SparseSqpSolver*>(solver.get())) {
    sparse_sqp->mutable_options().max_iterations = max_iterations;
  } else if (auto* nlopt = dynamic_cast<NloptSolver*>(solver.get())) {
    nlopt->mutable_options().max_evaluations = max_iterations;
  }
  return solver;
}

std::unique_ptr<NlpSolver> make_capped_nlp_solver(const std::string& name, int max_iterations) {
  std::unique_ptr<NlpSolver> solver = make_nlp_solver(name, max_iterations);
  if (auto* sparse_sqp = dynamic_cast<sqp::SparseSqpSolver*>(solver.get())) {
    auto& o = sparse_sqp->mutable_options();
    o.max_restoration_iterations = std::min(o.max_restoration_iterations, max_iterations);
  }
  return solver;
}

std::unique_ptr<NlpSolver> make_nlp_solver(const std::string& name,
                                           const std::vector<BackendOption>& options) {
  std::unique_ptr<NlpSolver> solver = make_nlp_solver(name);
  apply_backend_options(*solver, options);
  return solver;
}

std::unique_ptr<NlpSolver> make_nlp_solver(const std::string& name, int max_iterations,
                                           const std::vector<BackendOption>& options) {
  std::unique_ptr<NlpSolver> solver = make_nlp_solver(name, max_iterations);
  apply_backend_options(*solver, options);
  return solver;
}

bool is_nlp_solver(const std::string& name) {
  if (name == "ipopt" || name == "sqp") return true;
  const std::string prefix = "nlopt:";
  if (name.rfind(prefix, 0) != 0) return false;
  const auto& names = nlopt_algorithm_names();
  return std::find(names.begin(), names.end(), name.substr(prefix.size())) != names.end();
}

std::unique_ptr<Solver> make_solver(const std::string& name) {
  if (name == "pso" || name == "ds" || name == "hybrid") return updraft::make_solver(name);
  return make_nlp_solver(name);
}

}  // namespace updraft::backends
