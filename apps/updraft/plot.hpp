#pragma once
// Figures of a trajectory directory (like Figures 2-6..2-13 of the seed's paper 2), rendered by
// gnuplot run as a child process on a generated script:
//   top_view.{png,svg}       x-y path over the vertical wind Wz at the cycle's mean altitude
//                            (the scenario's WindField on a grid, t = 0),
//   altitude_wind.{png,svg}  altitude h and vertical wind Wz against time,
//   bank_lift.{png,svg}      bank angle phi (deg) and lift coefficient CL against time.
// The data files and the script stay beside the figures (wind_wz_grid.dat, plot.gp), so the
// figures can be re-rendered by `gnuplot plot.gp` in DIR.
//
// Everything is rendered into a private temporary directory inside DIR and renamed into place
// only when gnuplot exited 0 and produced every figure: a failure leaves DIR as it was.
// gnuplot is looked up on PATH, or taken from $UPDRAFT_GNUPLOT if set.

#include <filesystem>
#include <string>
#include <vector>

#include "updraft/problems/scenario.hpp"

namespace updraft::cli {

// The gnuplot program to run; throws UsageError (exit 2) naming it if it is not installed.
std::string find_gnuplot();

// Runs `program script` with working directory `dir`, stdin /dev/null and stdout+stderr into
// `log`; returns the exit status (-1 if killed by a signal). UsageError if `program` is not
// installed, NumericalError if it cannot be started or waited for.
int run_gnuplot(const std::string& program, const std::filesystem::path& dir,
                const std::string& script, const std::filesystem::path& log);

// Renders the figures of DIR/trajectory.csv (title details from DIR/result.json or
// DIR/summary.json when present). `scenario` provides the wind for the contour map; null = no
// wind map. Returns the written figure paths. UsageError for a missing or bad trajectory.csv or a
// missing gnuplot; NumericalError if gnuplot fails.
std::vector<std::filesystem::path> render_figures(const std::filesystem::path& dir,
                                                  const Scenario* scenario);

}  // namespace updraft::cli
