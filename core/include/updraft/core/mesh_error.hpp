#pragma once
// The local error of a transcribed solution, per mesh interval (a collocation interval or an RK4
// step): the state reached by integrating the dynamics over the interval from its first state,
// under the solution's own control history, with the adaptive Dormand-Prince 5(4) integrator,
// against the transcription's state at the interval's end,
//     e_k = max_i |x_i(t_{k+1}) - X_{k+1, i}| / (1 + max_j |X_{j, i}|),
// a relative error scaled by each state's largest magnitude over the trajectory's points.
// Collocation::estimate_error gives it for collocation meshes (and drives mesh refinement);
// estimate_shooting_error for multiple shooting tells whether its RK4 grid is fine enough.

#include <string>

#include "updraft/core/adaptive_integration.hpp"
#include "updraft/core/multiple_shooting.hpp"

namespace updraft {

struct MeshErrorEstimate {
  Vector interval_error;  // one per interval (step)
  double max_error = 0.0;
  bool ok = true;       // every interval integrated
  std::string message;  // why not
};

// The estimate for a multiple-shooting point z (its node states, control parameters, p, tf).
// Precondition: z.size() == ms.num_variables().
MeshErrorEstimate estimate_shooting_error(const MultipleShooting& ms, const ConstVectorRef& z,
                                          const AdaptiveIntegrationOptions& options = {});

}  // namespace updraft
