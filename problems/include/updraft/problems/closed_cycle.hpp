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

// Feasibility tolerances of MODELS.md section 4. The airspeed range is the OCP's state bound on V
// (3..30 m/s for S1 and S2), checked at every grid node t_k = k tf / N, k = 0..N.
struct CycleTolerances {
  double position_m = 0.5;    // |x(tf) - x(0)|, |y(tf) - y(0)|
  double airspeed_mps = 0.1;  // |V(tf) - V(0)|
  double angle_rad = 0.01;    // |gamma(tf) - gamma(0)|, |psi(tf) - psi(0) - dpsi|
  // Throws std::invalid_argument "CycleTolerances.<field> must be finite and > 0, got <v>".
  void validate() const;
  // The tolerance of closure residual i (order x, y, V, gamma, psi).
  double of(int i) const { return i < 2 ? position_m : (i == 2 ? airspeed_mps : angle_rad); }
};

struct CycleAnalysis {
  double altitude_gain_m = 0.0;  // h(tf) - h(0)
  double tf_s = 0.0;             // cycle time
  double climb_rate_mps = 0.0;   // altitude_gain_m / tf_s
  // Periodicity residuals [x(tf) - x(0) (m), y(tf) - y(0) (m), V(tf) - V(0) (m/s),
  // gamma(tf) - gamma(0) (rad), psi(tf) - psi(0) - heading_change (rad)].
  std::array<double, 5> closure{};
  double min_airspeed_mps = 0.0;  // over the N + 1 grid nodes
  double max_airspeed_mps = 0.0;
  double airspeed_lower_mps = 0.0;  // the bound used (OCP state bound)
  double airspeed_upper_mps = 0.0;
  // max_i |closure_i| / tol_i and the airspeed excess / tolerance-free check; <= 1 on closure
  // and airspeed within bounds means feasible.
  double max_closure_ratio = 0.0;
  bool feasible = false;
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

// The objective `ocp` minimizes, for an analysed cycle: -climb_rate_mps
// (CycleObjective::kClimbRate) or -altitude_gain_m.
double cycle_objective(const ClosedCycleOcp& ocp, const CycleAnalysis& cycle);

}  // namespace updraft
