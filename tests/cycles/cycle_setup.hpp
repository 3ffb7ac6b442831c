// The closed-cycle test problem built once for a test: S1's or S2's OCP, its controls, the single
// shooting on a given step count and the soaring guess of tests/problems/glider_fixtures.hpp.

#pragma once

#include "problems/glider_fixtures.hpp"
#include "updraft/core/single_shooting.hpp"

namespace updraft::testing {

// The fixture's cycle problem (S2's form when s2, else S1's) on `steps` RK4 steps (steps >= 1)
// with its soaring guess: S1's 20-degree circle, S2's figure eight.
struct CycleSetup {
  CycleSetup(bool s2, int steps)
      : ocp(make_cycle_ocp(s2)),
        controls(cycle_controls(s2)),
        ss(ocp, controls, steps),
        guess(soaring_guess(ss, s2)) {}
  decltype(make_cycle_ocp(false)) ocp;
  decltype(cycle_controls(false)) controls;
  SingleShooting ss;
  Vector guess;
};

}  // namespace updraft::testing
