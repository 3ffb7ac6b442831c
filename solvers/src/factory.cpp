#include "updraft/solvers/factory.hpp"

#include <stdexcept>

#include "updraft/solvers/direct_shooting.hpp"
#include "updraft/solvers/hybrid.hpp"
#include "updraft/solvers/pso.hpp"

namespace updraft {

std::unique_ptr<Solver> make_solver(const std::string& name) {
  if (name == "pso") return std::make_unique<PsoSolver>();
  if (name == "ds") return std::make_unique<DirectShootingSolver>();
  if (name == "hybrid") return std::make_unique<HybridSolver>();
  throw std::invalid_argument("unknown solver '" + name + "' (expected pso, ds, hybrid)");
}

}  // namespace updraft
