#pragma once
// Analysis of a closed soaring cycle (MODELS.md section 4): altitude gain, cycle time, closure
// (periodicity) residuals, airspeed range and feasibility, always on the EXACT wind model.
//
// Units: m, s, m/s, rad. The decision vector v is the unknown vector of
// SingleShooting(ocp, controls, steps) (ShootingLayout: [free x0 = y0, V0, gamma0, psi0; theta;
// tf]); the same layout serves the PenaltyOcp of the same OCP and any smoothed copy of it.

#include <array>
#include <memory>
#include <string>

#include "updraft/core/control_parameterization.hpp"
#include "updraft/problems/glider.hpp"

namespace updraft {

// Feasibility tolerances of MODELS.md section 4. Besides closure, every bound holds at every
// instant: the control values and rates on the whole of [0, tf] (the exact segment extremes of
// ControlBoundConstraints, and the controls sampled at every RK4 stage time), the airspeed (the
// OCP's state bound on V, 3..30 m/s for S1 and S2) at every RK4 stage point (the nodes and the
// three intermediate stage states of every step). A bound b counts as held when the quantity
// exceeds it by at most bound_relative * max(1, |b|), in the bound's own unit.
struct CycleTolerances {
  double position_m = 0.5;    // |x(tf) - x(0)|, |y(tf) - y(0)|
  double airspeed_mps = 0.1;  // |V(tf) - V(0)|
  double angle_rad = 0.01;    // |gamma(tf) - gamma(0)|, |psi(tf) - psi(0) - dpsi|
  double bound_relative = 1e-6;  // value, rate and path bounds (see above)
  // Throws std::invalid_argument "CycleTolerances.<field> must be finite and > 0, got <v>".
  void validate() const;
  // The tolerance of closure residual i (order x, y, V, gamma, psi).
  double of(int i) const { return i < 2 ? position_m : (i == 2 ? airspeed_mps : angle_rad); }
};

// The largest excess of each bound along the whole cycle (0 when it holds; > 0 by how much it
// is exceeded), in the bound's unit: bank phi (rad), bank rate (rad/s), CL, CL rate (1/s) and
// airspeed V (m/s), as CycleTolerances describes.
struct BoundViolations {
  double phi_rad = 0.0;
  double phi_rate_rad_s = 0.0;
  double cl = 0.0;
  double cl_rate_per_s = 0.0;
  double airspeed_mps = 0.0;
};

struct CycleAnalysis {
  double altitude_gain_m = 0.0;  // h(tf) - h(0)
  double tf_s = 0.0;             // cycle time
  double climb_rate_mps = 0.0;   // altitude_gain_m / tf_s
  // Periodicity residuals [x(tf) - x(0) (m), y(tf) - y(0) (m), V(tf) - V(0) (m/s),
  // gamma(tf) - gamma(0) (rad), psi(tf) - psi(0) - heading_change (rad)].
  std::array<double, 5> closure{};
  double min_airspeed_mps = 0.0;  // over every RK4 stage point
  double max_airspeed_mps = 0.0;
  double airspeed_lower_mps = 0.0;  // the bound used (OCP state bound)
  double airspeed_upper_mps = 0.0;
  // max_i |closure_i| / tol_i and the airspeed excess / tolerance-free check; <= 1 on closure
  // and airspeed within bounds means feasible.
  double max_closure_ratio = 0.0;
  BoundViolations bound_violations;
  // The control extremes along the cycle: max |phi| (rad), max |phidot| (rad/s), CL range and
  // max |CLdot| (1/s).
  double max_abs_phi_rad = 0.0;
  double max_abs_phi_rate_rad_s = 0.0;
  double min_cl = 0.0;
  double max_cl = 0.0;
  double max_abs_cl_rate_per_s = 0.0;
  bool bounds_held = false;  // every bound within CycleTolerances::bound_relative
  bool feasible = false;     // closure within tolerance and bounds_held
  std::string violation;  // empty if feasible, else e.g. "|dx| = 0.73 m > 0.5 m"

  // One line: "gain 12.34 m in 18.2 s, closure [..], V 4.1..17.3 m/s, feasible".
  std::string summary() const;
};

// A copy of `model` with every wind component's smoothing_m set to `smoothing_m` (0 = exact).
ClosedCycleModel with_wind_smoothing(ClosedCycleModel model, double smoothing_m);
// The OCP of `ocp` (same OcpInfo) with the wind smoothed over `smoothing_m` (0 = exact model).
std::shared_ptr<const ClosedCycleOcp> with_wind_smoothing(const ClosedCycleOcp& ocp,
                                                          double smoothing_m);
// The largest smoothing_m of the wind components (0 if the model is exact).
double wind_smoothing(const ClosedCycleModel& model);

// Simulates v on the exact model (the OCP's wind with smoothing 0, whatever `ocp` uses) with
// `steps` RK4 steps and analyses the cycle. Throws std::invalid_argument on a wrong size of v.
CycleAnalysis analyze_cycle(const ClosedCycleOcp& ocp, const ControlParameterization& controls,
                            int steps, const ConstVectorRef& v,
                            const CycleTolerances& tolerances = {});

// The verdict of a cycle whose gain, tf, closure, airspeed range and bound excesses
// (bound_violations and the control extremes) are filled in, by any transcription: sets
// bounds_held, max_closure_ratio, violation and feasible by the rule of analyze_cycle (closure
// within `tolerances`, every excess within bound_relative of its bound: control_bounds and
// rate_bounds for phi and CL, the OCP's state bound for V). `airspeed_where` says where V was
// checked, for the violation text (analyze_cycle: "at the RK4 stage points").
void apply_cycle_verdict(const ClosedCycleOcp& ocp, const Bounds& control_bounds,
                         const Bounds& rate_bounds, const CycleTolerances& tolerances,
                         const std::string& airspeed_where, CycleAnalysis& a);

// The cycle v re-integrated open loop on the exact model by the adaptive Dormand-Prince 5(4)
// integrator (updraft/core/adaptive_integration.hpp, relative and absolute tolerance 1e-10)
// under the continuous control history: closure residuals (order as CycleAnalysis::closure),
// altitude gain and the largest closure ratio. A cycle feasible under the problem's RK4 grid that
// does not close here exploits the integration error of the grid.
struct CycleReintegration {
  bool ok = false;  // the integration reached tf
  std::string message;
  std::array<double, 5> closure{};
  double altitude_gain_m = 0.0;
  double max_closure_ratio = 0.0;  // max_i |closure_i| / tol_i
  int steps = 0;                   // accepted steps
};
CycleReintegration reintegrate_cycle(const ClosedCycleOcp& ocp,
                                     const ControlParameterization& controls, int steps,
                                     const ConstVectorRef& v,
                                     const CycleTolerances& tolerances = {});

// The objective `ocp` minimizes, for an analysed cycle: -climb_rate_mps
// (CycleObjective::kClimbRate) or -altitude_gain_m.
double cycle_objective(const ClosedCycleOcp& ocp, const CycleAnalysis& cycle);

}  // namespace updraft
