#pragma once
// Solver construction by name.

#include <memory>
#include <string>

#include "updraft/solvers/solver.hpp"

namespace updraft {

// "pso", "ds" or "hybrid" with default options. Throws
// std::invalid_argument("unknown solver 'x' (expected pso, ds, hybrid)").
std::unique_ptr<Solver> make_solver(const std::string& name);

}  // namespace updraft
