#pragma once
// Figures of a point-mass flight (the trajectory.csv of simulate, solve and mpc), made by the
// plotting module (plot.hpp):
//   top_view       x-y path over the vertical wind Wz of the whole wind field (every thermal's
//                  extent and the path) at the path's mean altitude, t = 0: labelled Wz contours,
//                  the horizontal wind's direction and strength, start and end markers, direction
//                  arrows along the path, equal aspect; an mpc flight adds its recorded plans
//   side_view      altitude against the distance along the horizontal wind's direction, with the
//                  wind-gradient layer shaded and, beside it, the horizontal wind speed against h
//   controls       airspeed V, flight-path angle gamma, bank phi, lift coefficient CL, bank rate
//                  and CL rate against time, with the bounds of MODELS.md section 4 dashed (the
//                  rates are differences of consecutive trajectory.csv rows)
//   energy         energy per unit weight (potential h, kinetic V^2 / 2g, total) and the wind at
//                  the glider (Wx, Wy, Wz) against time
// each as PNG (300 dpi), PDF and SVG, with flight.dat, rates.dat, wind_wz_grid.dat,
// wind_profile.dat, arrows.dat (and plans.dat) and plot.gp beside them.

#include <filesystem>
#include <string>
#include <vector>

#include "input_files.hpp"
#include "plot.hpp"
#include "updraft/control/mpc.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft::cli {

// The plans of an mpc flight: plans.csv (`plan,t,x,y,h,V`, one row per predicted state; plan =
// the plan's index, t its state's time).
std::string closed_loop_plans_csv(const control::ClosedLoopResult& r);

// The figures of one flight. `details`: the run's description for the titles; `scenario` gives the
// wind field, the bounds and g (null: no wind map, no bound lines, g = 9.81); `plans_csv`: the
// text of an mpc flight's plans.csv ("" = none; UsageError naming `plans_path` if malformed).
FigureSet flight_figures(const TrajectoryColumns& c, const std::string& details,
                         const Scenario* scenario, const std::string& plans_csv = "",
                         const std::string& plans_path = "plans.csv");

// Renders the figures of DIR/trajectory.csv (title details from DIR/result.json or
// DIR/summary.json, plans from DIR/plans.csv when present, and the estimate figures of
// plot_estimate.hpp from DIR/estimate.csv when present) into DIR, all or nothing. Returns the
// written figure paths. UsageError for a missing or bad trajectory.csv or a missing gnuplot;
// NumericalError if gnuplot fails.
std::vector<std::filesystem::path> render_figures(const std::filesystem::path& dir,
                                                  const Scenario* scenario);

// The hook of the commands that write a flight and were asked for its figures: render_figures,
// printing "  figure PATH" per figure, or one line "updraft: note: no figures: <why>" on stderr.
// Never throws: the figures never fail the run.
void plot_flight_after_run(const std::filesystem::path& dir, const Scenario& scenario);

}  // namespace updraft::cli
