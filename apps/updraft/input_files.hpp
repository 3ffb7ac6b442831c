#pragma once
// The readers of the files `updraft` takes back as input (besides scenario files): the --guess
// result.json of an earlier solve and the trajectory.csv, result.json and summary.json that `plot`
// reads. They work on the file's text, so that the fuzz harnesses (fuzz/) drive them without the
// file system; the callers check that the file is regular and small enough (kMaxInputFileBytes)
// and read it. Bad content throws UsageError (exit 2) with one line naming the file and what is
// wrong; no input reaches undefined behaviour or another exception.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "updraft/problems/scenario.hpp"

namespace updraft::cli {

// The "solution" array of a result.json text (written by `updraft solve`) as a starting point for
// `problem`: see read_guess_file (solve_common.hpp). `path` names the file in errors.
Vector parse_guess_json(const std::string& text, const std::string& path,
                        const ScenarioProblem& problem);

// The columns `plot` draws from a trajectory.csv (written by simulate, solve or mpc): a header line
// naming at least t, x, y, h, V, gamma, psi, phi, CL, Wx, Wy and Wz (in any order, more columns
// allowed), then rows of as
// many cells, each drawn cell a finite number; empty lines are skipped; at least 2 rows.
struct TrajectoryColumns {
  std::vector<double> t, x, y, h, v, gamma, psi, phi, cl, wx, wy, wz;
};
TrajectoryColumns parse_trajectory_csv(const std::string& text, const std::string& path);

// The controller's plans of an mpc output's plans.csv (written by `updraft mpc`), for the
// figures: the header "plan,t,x,y,h,V", then rows of 6 finite numbers (empty lines skipped), as
// rows [plan, t, x, y, h, V].
std::vector<std::array<double, 6>> parse_plans_csv(const std::string& text,
                                                   const std::string& path);

// The thermal estimate of an mpc output's estimate.csv (written by `updraft mpc --estimate`), for
// the figures: the header "t,x_center_est,y_center_est,strength_est,radius_est,x_center,y_center,
// strength,radius,centre_error", then rows of 10 finite numbers (empty lines skipped), at least
// one.
std::vector<std::array<double, 10>> parse_estimate_csv(const std::string& text,
                                                       const std::string& path);

// The figure title's run details from a result.json (solve) or summary.json (simulate, mpc) text:
// "<scenario>, <solver> seed <seed>, gain <m> in <s>, feasible" (", receding-horizon flight" for
// an mpc summary, ", initial guess" for a simulate summary); members missing or of another
// type are left out or shown as '?'; control characters become spaces (the title is one line of
// the gnuplot script). nullopt if the text is not a JSON object.
std::optional<std::string> describe_run_json(const std::string& text);

}  // namespace updraft::cli
