#pragma once
// The closed-cycle problems of MODELS.md section 4 solved by direct collocation with mesh
// refinement (updraft/core/collocation.hpp, updraft/solvers/collocation_nlp.hpp) instead of RK4
// multiple shooting, with the SAME verdict as every other solve (apply_cycle_verdict).
//
// The transcription: the states and the free controls (phi, CL) at every collocation point, the
// control between the points the collocation's polynomial, its value and rate bounds at every
// instant (the Bernstein rows), the airspeed box on every point's state, the OCP's periodicity of
// x, y, V, gamma, psi (boundary rows), the periodicity of the controls and of their rates
// (CollocationOptions::periodic_controls), tf within the OCP's bounds (2..20 s for S1, S2).
//
// The verdict re-integrates the collocated cycle open loop from its first point on the EXACT
// wind model (smoothing 0) by the adaptive Dormand-Prince 5(4) integrator (tolerance 1e-10) under
// the collocation's continuous control polynomial: its closure and altitude gain are the cycle's.
// The airspeed is checked at every collocation point and at `samples_per_interval` instants of
// every interval of the re-integrated trajectory; the control values and rates of the polynomial
// at the same instants and at every point. So a collocated cycle and a shooting cycle
// (analyze_cycle, reintegrate_cycle) are compared on the same terms.
//
// Units: m, s, m/s, rad.

#include <memory>
#include <string>

#include "updraft/core/collocation.hpp"
#include "updraft/core/parameterized_collocation.hpp"
#include "updraft/problems/closed_cycle.hpp"
#include "updraft/solvers/collocation_nlp.hpp"

namespace updraft {

struct CycleCollocationOptions {
  CollocationMethod method = CollocationMethod::kHermiteSimpson;
  int intervals = 50;    // of the first (uniform) mesh, >= 1
  int radau_points = 3;  // per interval (kRadau only), 1..kMaxRadauPoints
  // Mesh refinement: tolerance (largest relative local error), limits, objective tolerance.
  MeshRefinementOptions refinement;
  // Wind smoothing of the collocated model (m, >= 0; 0 = the exact model). The verdict is always
  // on the exact model.
  double smoothing_m = 0.0;
  // The airspeed box on the points is tightened by this much (m/s), in [0, 1]: the bound holds
  // at the points only, and between them the re-integrated V dips below an active bound (on S1,
  // 30 Hermite-Simpson intervals: by 0.017 m/s at V = 3 m/s). The verdict uses the OCP's box.
  double airspeed_margin_mps = 0.05;
  // Instants per interval at which the re-integrated airspeed and the control polynomial are
  // checked (besides the points), >= 1.
  int samples_per_interval = 8;
  CycleTolerances tolerances;
  // The scaling the solver sees (updraft/core/collocation_scaling.hpp; names of ClosedCycleOcp's
  // states, controls and constraints).
  ScalingOptions scaling;
  // Throws std::invalid_argument "CycleCollocationOptions.<field> must be ..., got <value>".
  void validate() const;
};

struct CycleCollocationResult {
  MeshRefinementResult refinement;  // the mesh history, the final mesh and its error estimate
  Vector solution;      // z of refinement.collocation (of refinement.parameterized if that is set)
  CycleAnalysis cycle;  // the verdict (see above)
  CycleReintegration reintegrated;  // the same re-integration's closure and gain
  double collocated_gain_m = 0.0;   // h at the last point minus h at the first
  Trajectory trajectory;     // the re-integrated cycle at the points and samples (t, x, u, tf)
  double wall_time_s = 0.0;  // solves, estimates and verdict
};

// The collocated cycle z of `collocation` (whose OCP is a ClosedCycleOcp) under the verdict
// above; fills `trajectory` and `reintegrated` when given. Throws std::invalid_argument on a z
// of the wrong size or an OCP that is not a ClosedCycleOcp.
CycleAnalysis analyze_collocated_cycle(const Collocation& collocation, const ConstVectorRef& z,
                                       const CycleTolerances& tolerances = {},
                                       int samples_per_interval = 8,
                                       Trajectory* trajectory = nullptr,
                                       CycleReintegration* reintegrated = nullptr);
// The same for a cycle z of a ParameterizedCollocation: re-integrated under u(t; theta, tf), its
// control values and rates sampled from the parameterization at the same instants.
CycleAnalysis analyze_collocated_cycle(const ParameterizedCollocation& collocation,
                                       const ConstVectorRef& z,
                                       const CycleTolerances& tolerances = {},
                                       int samples_per_interval = 8,
                                       Trajectory* trajectory = nullptr,
                                       CycleReintegration* reintegrated = nullptr);

// Solves the closed cycle `ocp` by collocation with mesh refinement with `solver` (Ipopt, the
// sparse SQP: any NlpSolver taking sparse Jacobians and Hessians) from `guess` (a trajectory of
// any transcription, e.g. SingleShooting::simulate of the scenario's guess), then the verdict.
// Never throws for solver failures (they are the refinement's status); throws
// std::invalid_argument for invalid options.
CycleCollocationResult solve_cycle_collocation(std::shared_ptr<const ClosedCycleOcp> ocp,
                                               const Trajectory& guess, const NlpSolver& solver,
                                               const CycleCollocationOptions& options = {});

// The same with the controls of a parameterization (parameterized_collocation.hpp), e.g. the
// scenario's own (S1: 15 periodic Hermite segments for the bank, a constant CL), so that the
// collocation solves the problem multiple shooting solves: the states from `guess`, the
// parameters theta0 (size 0: fitted to the guess's controls by fit_control_parameters). The
// verdict re-integrates under u(t; theta, tf) and samples its values and rates. The result's
// solution is a z of refinement.parameterized. options.scaling must be none (else throws
// std::invalid_argument).
CycleCollocationResult solve_cycle_collocation(std::shared_ptr<const ClosedCycleOcp> ocp,
                                               const ControlParameterization& controls,
                                               const Trajectory& guess, const Vector& theta0,
                                               const NlpSolver& solver,
                                               const CycleCollocationOptions& options = {});

}  // namespace updraft
