#pragma once
// An independent check of a transcribed solution: the dynamics xdot = f(t, x, u(t), p) integrated
// over [0, tf] by the Dormand-Prince 5(4) pair with local error control, under the continuous
// control history u(t) of a ControlParameterization (evaluated at the instant, not at a step's
// sample points). The integration restarts at every control node, where a Hermite control is
// only C1 and a piecewise-constant one jumps, so each piece is smooth.
//
// Use it to tell a solution of the fixed-step RK4 problem from one that exploits RK4's error: a
// cycle that closes under RK4 but not here is an artefact of the step size.
//
// Units: those of the OCP. Thread safety: a pure function of its arguments.

#include <functional>
#include <string>
#include <vector>

#include "updraft/core/control_parameterization.hpp"
#include "updraft/core/ocp.hpp"

namespace updraft {

struct AdaptiveIntegrationOptions {
  double relative_tolerance = 1e-10;  // per component, > 0
  double absolute_tolerance = 1e-10;  // per component, > 0
  int max_steps = 1000000;            // accepted + rejected steps over [0, tf], >= 1
  // Throws std::invalid_argument "AdaptiveIntegrationOptions.<field> must be ..., got <v>".
  void validate() const;
};

struct AdaptiveIntegrationResult {
  // Reached tf with finite states within max_steps. Not ok also when the error control asks for
  // a step below 16 eps |t| (a singularity or a stiff point: t + h no longer moves t).
  bool ok = false;
  std::string message;  // why not, if !ok, with the time (s) where it stopped
  Vector x_final;       // x(tf)
  int accepted_steps = 0;
  int rejected_steps = 0;
};

// x(tf) from x0 under the control theta (theta in the layout of `controls`), parameters p.
// Preconditions: tf > 0 and finite, sizes matching the OCP.
AdaptiveIntegrationResult integrate_adaptive(const Ocp& ocp,
                                             const ControlParameterization& controls,
                                             const Vector& theta, const Vector& p, double tf,
                                             const Vector& x0,
                                             const AdaptiveIntegrationOptions& options = {});

// The control of one smooth piece: u(t) for t in [breaks[piece], breaks[piece + 1]].
using PieceControl = std::function<void(double t, int piece, VectorRef u)>;

// The same integrator under any piecewise-smooth control: x(breaks.back()) from
// x(breaks.front()) = x0, restarting at every break point. Preconditions: at least two finite,
// strictly increasing break points (s); sizes matching the OCP. Used by the collocation error
// estimate (updraft/core/collocation.hpp) with the collocation's own control interpolant.
AdaptiveIntegrationResult integrate_adaptive_pieces(const Ocp& ocp,
                                                    const std::vector<double>& breaks,
                                                    const PieceControl& control, const Vector& p,
                                                    const Vector& x0,
                                                    const AdaptiveIntegrationOptions& options = {});

}  // namespace updraft
