#pragma once
// The --guess FILE of a collocation solve (`updraft solve --transcription ...`), as a trajectory
// that Collocation::guess_from_trajectory resamples onto the first mesh (states and controls
// interpolated linearly at its points, tf = the trajectory's last time):
//  * a trajectory.csv (written by simulate, solve or mpc; by name, *.csv): the columns t, x, y,
//    h, V, gamma, psi, phi and CL of input_files.hpp, t starting at 0 and strictly increasing;
//  * the result.json of a collocation solve on any mesh and method: its "solution" (the
//    collocation vector z) on the mesh of "mesh" ("method", "breaks" and for Radau "points"),
//    taken at that mesh's points;
//  * the result.json of a multiple-shooting solve: its "solution" (read_guess_file), simulated by
//    RK4 at the scenario's steps.
// Bad content throws UsageError "--guess PATH: ..." (one line, exit 2). Works on the text so that
// the parse needs no file system; read_collocation_guess reads the file first.

#include <memory>
#include <string>

#include "updraft/core/transcription.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft::cli {

Trajectory parse_collocation_guess(const std::string& text, const std::string& path,
                                   const ScenarioProblem& problem);
Trajectory read_collocation_guess(const std::string& path, const ScenarioProblem& problem);

}  // namespace updraft::cli
