#pragma once
// Trajectory files shared by the subcommands that produce trajectories (simulate; later solve,
// mpc).
//
// trajectory.csv: header `t,x,y,h,V,gamma,psi,phi,CL,Wx,Wy,Wz`, one row per transcription node
// (every integration step), SI units and radians, wind W(r, t) of the scenario at the node.

#include <nlohmann/json.hpp>
#include <string>

#include "updraft/core/transcription.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft::cli {

// Throws NumericalError if any time, state or control is not finite.
void check_trajectory_finite(const Trajectory& tr);

std::string trajectory_csv(const Trajectory& tr, const WindField& wind);

// Summary statistics: scenario, kind, steps, tf_s, altitude_gain_m, closure_residuals (psi net of
// the heading change), airspeed range, max |bank|, final_state.
nlohmann::ordered_json trajectory_summary(const Scenario& scenario, const Trajectory& tr);

}  // namespace updraft::cli
