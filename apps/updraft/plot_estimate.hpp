#pragma once
// Figures of an mpc flight with online thermal estimation (`updraft mpc --estimate --plot`, or
// `updraft plot DIR` on its folder), from DIR/estimate.csv beside the flight's figures
// (plot_flight.hpp):
//   estimate_track   top view: the estimated thermal centre's track and the plant's (true)
//                    centre over time (a marker every 200 rows), over the true Wz field at the
//                    flight's end (the scenario's wind with its first cosine thermal set to
//                    estimate.csv's last true centre, strength and radius), with the glider's
//                    path; the first estimate an open square, the last a filled one
//   estimate_errors  the estimate's errors against time: centre distance (m), strength and
//                    radius (estimate minus truth, m/s and m)
// with estimate.dat and estimate_wz_grid.dat beside them.

#include <array>
#include <string>
#include <vector>

#include "input_files.hpp"
#include "plot.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft::cli {

// Adds both figures to `set` (whose flight.dat holds the path in columns 2 and 3). `rows`: the
// parsed estimate.csv (parse_estimate_csv), at least one; `scenario` gives the wind field (null or
// without a cosine thermal: no Wz map).
void add_estimate_figures(FigureSet& set, const std::vector<std::array<double, 10>>& rows,
                          const TrajectoryColumns& c, const Scenario* scenario,
                          const std::string& details);

}  // namespace updraft::cli
