#pragma once
// Figures of the 6DOF static-soaring mission, the sensitivity study and the trade studies, made by
// the plotting module (plot.hpp) and written beside their tables:
//   static-soar   top_view (the path over both thermals' Wz, labelled contours, the uniform wind),
//                 thermal_profile (Wz against the distance from each thermal's centre: the seed's
//                 Figure 1-1 for the scenario's thermals), altitude_wind, attitude (heading, pitch,
//                 bank with the guidance's commands), deflections (with their limit), body_velocity
//                 (u, v, w) and energy (per unit weight) against time
//   sensitivity   sensitivity: the altitude gained in each case, ours beside the seed's
//   trade-study   trade_bank (climb rate per bank / pitch / radius row), trade_mass (final
//                 potential energy per mass / wing area row), trade_drag (climb rates against CD0,
//                 one line per Oswald efficiency), ours beside the seed's where it has figures

#include <string>

#include "plot.hpp"
#include "updraft/control/static_soar.hpp"
#include "updraft/studies/sensitivity.hpp"

namespace updraft::cli {

FigureSet static_soar_figures(const control::StaticSoarScenario& sc,
                              const control::StaticSoarResult& r);

FigureSet sensitivity_figures(const studies::SensitivityResult& r);

// `kind`: bank, mass or drag; `csv`: the trade_<kind>.csv text the command writes (numbers only).
FigureSet trade_figures(const std::string& kind, const std::string& csv);

}  // namespace updraft::cli
