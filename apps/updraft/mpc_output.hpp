#pragma once
// Shared by `updraft mpc` and `updraft sensitivity`: closed-loop statistics as JSON and the
// plant trajectory as CSV (the columns of `simulate`).

#include <nlohmann/json.hpp>
#include <string>

#include "updraft/control/mpc.hpp"

namespace updraft::cli {

// trajectory.csv: t,x,y,h,V,gamma,psi,phi,CL,Wx,Wy,Wz; one row per control update (the plant
// state at t_k, the control applied over [t_k, t_k + dt], the plant's wind at the state).
std::string closed_loop_csv(const control::ClosedLoopResult& r);

// Summary statistics (see cmd_mpc.cpp for the fields).
nlohmann::ordered_json closed_loop_summary(const Scenario& s, const control::ClosedLoopResult& r);

}  // namespace updraft::cli
