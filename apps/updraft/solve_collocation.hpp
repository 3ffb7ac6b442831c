#pragma once
// `updraft solve ... --transcription trapezoidal|hermite-simpson|radau`: the closed cycle solved
// by direct collocation with mesh refinement (cycles/cycle_collocation.hpp) with Ipopt or the
// sparse SQP, from the scenario's guess (or --guess random / manoeuvre / a shooting result.json,
// simulated by RK4, or --guess a trajectory.csv / a collocation result.json of any mesh:
// collocation_guess.hpp), resampled on the first mesh, written as DIR/trajectory.csv (the cycle
// re-integrated on the exact model under the collocated control) and DIR/result.json: the verdict
// fields of every solve (feasible, violation, closure, bound_violations, reintegrated, ...), the
// collocation's transcription, mesh history, final mesh ("mesh": "breaks", Radau "points") and
// error estimate, "mesh"."controls" (free or scenario) and "solution" = the collocation vector
// z of the final mesh (with --controls scenario: the states at the points, then the scenario's
// control parameters theta, then tf; parameterized_collocation.hpp); with --hs-form compressed
// each mesh is solved with the midpoint states eliminated, and the solution is still the
// separated z (its midpoint states reconstructed), "mesh"."form" "compressed". The default
// transcription (multiple-shooting) is the solve of cmd_solve.cpp, unchanged.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "solve_common.hpp"
#include "updraft/core/collocation_scaling.hpp"

namespace updraft::cli {

struct CollocationFlags {
  std::string transcription = "multiple-shooting";
  int intervals = 50;
  double mesh_tolerance = 1e-6;
  int radau_points = 3;
  int max_refinements = 8;
  std::string scaling = "none";       // --scaling none|auto (ScalingOptions::mode)
  std::vector<std::string> scales;    // --scale KIND.NAME=VALUE overrides (parse_scaling_override)
  std::string controls = "free";      // --controls free|scenario
  std::string hs_form = "separated";  // --hs-form separated|compressed (hermite-simpson only)

  // Registers --transcription, --intervals, --mesh-tolerance, --radau-points, --max-refinements,
  // --scaling, --scale, --controls, --hs-form.
  void add_to(CLI::App& cmd);
  // Whether a collocation transcription was chosen (UsageError for an unknown name).
  bool collocation() const;
  // The --scaling mode and --scale overrides (UsageError naming the flag and the text).
  ScalingOptions scaling_options() const;
  // Whether --controls is "scenario" (the scenario's control parameterization) rather than "free"
  // (a control value at every collocation point); UsageError naming any other text.
  bool scenario_controls() const;
  // Whether --hs-form is "compressed" (the midpoint states eliminated:
  // core/compressed_hermite_simpson.hpp) rather than "separated"; UsageError naming any other
  // text, or "compressed" with another transcription than hermite-simpson.
  bool compressed() const;
};

// Solves `scenario` by collocation and writes `out`; prints the summary. Throws UsageError for a
// solver other than ipopt / sqp, settings that apply to multiple shooting only (--starts > 1,
// --hops, --budget, ...) or bad collocation flags; NumericalError when the solve fails (after
// writing result.json). `settings_json` goes into result.json's "settings" (--set).
int solve_by_collocation(const Scenario& scenario, const SolveSettings& settings,
                         const CollocationFlags& flags, const std::string& out,
                         const nlohmann::ordered_json& settings_json);

}  // namespace updraft::cli
