#pragma once
// The continuous multipliers of a collocation solution, recovered from the NLP's constraint
// multipliers: the costates p(t), the path-constraint multipliers mu(t), the boundary and
// periodic-control multipliers and the Hamiltonian H(t) along the solution, so that the
// optimality conditions can be checked (what Ipopt-based tools such as GPOPS-II and PSOPT report).
//
// Conventions (the NLP's are those of SolverResult::constraint_multipliers: Lagrangian
// J + lambda' g, lambda_i >= 0 at an active upper bound of row i, <= 0 at an active lower bound):
//   H(t)   = L(t, x, u, p) + p(t)' f(t, x, u, p)        (units of J per second)
//   p'     = -dH/dx - mu' dc/dx                           (costate, units of J per state unit)
//   p(tf)  =  dPhi/dx(tf) + nu' db/dx(tf),  p(0) = -(dPhi/dx(0) + nu' db/dx(0)) where x(0) is
//             free (nu the boundary multipliers; a fixed x(0) leaves p(0) unconstrained)
//   free tf: H(tf) = -(dPhi/dtf + nu' db/dtf), and an autonomous problem keeps H constant:
//             minimum time (Phi = tf) gives H = -1.
//   mu(t)  path-constraint multiplier density (units of J per constraint unit per second), same
//          sign as the NLP's: >= 0 where c <= cu is active, <= 0 where c >= cl is active.
//   nu     boundary multipliers: the NLP's boundary rows' multipliers unchanged (units of J per
//          constraint unit); periodic control rows likewise.
// Recovery per method (lambda the defect multipliers of a state, interval k of length h_k):
//   kTrapezoidal     the defect X_{k+1} - X_k - h_k/2 (f_k + f_{k+1}) has multiplier -p at the
//                    interval's midpoint; the points get p by linear interpolation between the
//                    midpoints in time (linear extrapolation at t = 0 and tf).
//   kHermiteSimpson  the Simpson row's multiplier is -p at the interval's midpoint, the
//                    interpolation row's is (2 h_k / 3) p' there; the interval's ends get
//                    p(t_m) -/+ (h_k / 2) p'(t_m), the mean of both intervals' values at a shared
//                    point.
//   kRadau           row r's multiplier is -w_r p(t_r) (w_r the scheme's quadrature weight on
//                    [0, 1]) at collocation point r; t = 0, which no row collocates, gets
//                    p(0) = sum_r lambda_r D_r0 of the first interval (the exact transversality
//                    of the discrete problem where x(0) is free).
//   H(t_j)           from the point's state and control; Radau's U_0, which no defect nor the
//                    quadrature holds, is replaced by the extrapolation to t = 0 of the control
//                    polynomial through the first interval's collocation points.
//   path rows        mu_j = lambda_cj / W_j with W_j = sum over the intervals holding point j of
//                    h_k w_q (the point's quadrature weight, s). Radau's t = 0 has W_0 = 0: its
//                    path multiplier is a point impulse and is reported unscaled (J per
//                    constraint unit) in row 0.
// The costates are accurate to O(h^2) (trapezoidal, Hermite-Simpson) where the solution is
// smooth; next to a corner of the optimal control (a bang-bang switch, the entry of a state
// constraint arc) they converge more slowly. docs/collocation.md has the measured errors.

#include <string>

#include "updraft/core/collocation.hpp"

namespace updraft {

struct CollocationMultipliers {
  bool available = false;    // false: the backend reported no multipliers (the rest is empty)
  Vector t;                  // P point times (s), those of Collocation::trajectory
  Matrix costate;            // P x nx: p(t_j)
  Matrix path;               // P x nc: mu(t_j) (see above for Radau's row 0)
  Vector point_weight;       // P: W_j (s), the path rows' scale
  Vector boundary;           // nb: nu
  Vector periodic_controls;  // 2 nu (values then rates) with periodic_controls, else empty
  Vector hamiltonian;        // P: H(t_j) = L + p' f at the points
  bool tf_free = false;      // tf_lower < tf_upper
  // tf_free and tf on one of its bounds (relative 1e-9): the bound's multiplier then enters the
  // tf condition, and H(tf) differs from hamiltonian_transversality by it.
  bool tf_at_bound = false;
  // -(dPhi/dtf + nu' db/dtf) at the solution: what H(tf) equals when tf is free.
  double hamiltonian_transversality = 0.0;
  // max_j H_j - min_j H_j (a free-tf autonomous problem: 0 in the limit of a fine mesh).
  double hamiltonian_spread() const;
};

// Recovers the multipliers of solution z from the NLP multipliers `lambda` (one per constraint of
// `collocation`, SolverResult::constraint_multipliers). Throws std::invalid_argument when
// lambda's size is neither 0 (returns available = false) nor num_constraints().
CollocationMultipliers recover_multipliers(const Collocation& collocation, const ConstVectorRef& z,
                                           const ConstVectorRef& lambda);

}  // namespace updraft
