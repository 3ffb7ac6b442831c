#pragma once
// The whole reference catalogue (see each header for the problem, its optimum and its source).

#include <vector>

#include "updraft/problems/reference/brachistochrone.hpp"
#include "updraft/problems/reference/bryson_denham.hpp"
#include "updraft/problems/reference/goddard.hpp"
#include "updraft/problems/reference/linear_quadratic.hpp"
#include "updraft/problems/reference/moon_lander.hpp"
#include "updraft/problems/reference/particle_steering.hpp"

namespace updraft::reference {

// Every catalogue problem on `steps` RK4 steps (its control grid), in a fixed order; the
// linear-quadratic problem with seed 1.
inline std::vector<ReferenceProblem> catalogue(int steps) {
  return {brachistochrone(steps),     bryson_denham(steps), goddard(steps),
          linear_quadratic(steps, 1), moon_lander(steps),   particle_steering(steps)};
}

}  // namespace updraft::reference
