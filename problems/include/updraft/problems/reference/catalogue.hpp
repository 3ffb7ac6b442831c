#pragma once
// The whole reference catalogue (see each header for the problem, its optimum and its source).
// What each covers:
//   brachistochrone             minimum time, free tf (cycloid, analytic)
//   bryson-denham               a state bound active along an arc (Bryson & Ho)
//   goddard                     a singular thrust arc, free tf (COPS)
//   linear-quadratic            random LQ problems (Riccati, exact discrete optimum)
//   moon-lander                 bang-bang, free tf, fixed states of large magnitude (Meditch)
//   particle-steering           minimum time (COPS)
//   min-time-double-integrator  minimum time, bang-bang, a large fixed initial state (analytic)
//   path-constrained-lq         a path constraint c(x) active along an arc (analytic)
//   periodic-tracking           periodic boundary conditions and a static parameter (analytic)

#include <vector>

#include "updraft/problems/reference/brachistochrone.hpp"
#include "updraft/problems/reference/bryson_denham.hpp"
#include "updraft/problems/reference/goddard.hpp"
#include "updraft/problems/reference/linear_quadratic.hpp"
#include "updraft/problems/reference/min_time_double_integrator.hpp"
#include "updraft/problems/reference/moon_lander.hpp"
#include "updraft/problems/reference/particle_steering.hpp"
#include "updraft/problems/reference/path_constrained_lq.hpp"
#include "updraft/problems/reference/periodic_tracking.hpp"

namespace updraft::reference {

// Every catalogue problem on `steps` RK4 steps (its control grid), in a fixed order; the
// linear-quadratic problem with seed 1.
inline std::vector<ReferenceProblem> catalogue(int steps) {
  return {brachistochrone(steps),
          bryson_denham(steps),
          goddard(steps),
          linear_quadratic(steps, 1),
          moon_lander(steps),
          particle_steering(steps),
          min_time_double_integrator(steps),
          path_constrained_lq(steps),
          periodic_tracking(steps)};
}

}  // namespace updraft::reference
