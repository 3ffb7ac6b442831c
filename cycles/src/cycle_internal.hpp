#pragma once
// Stage bookkeeping shared by solve_closed_cycle and solve_closed_cycle_nlp.

#include <string>
#include <vector>

#include "updraft/cycles/closed_cycle_solve.hpp"

namespace updraft::internal {

// CommonOptions of a stage starting at pipeline time t0 (s): the remaining wall-time budget, and
// the pipeline callback (if any) fed with the stage's records renumbered, counted and timed from
// the pipeline's start, phases prefixed by "<stage>:".
CommonOptions cycle_stage_options(const ClosedCycleSolveResult& out, const std::string& stage,
                                  const ProgressCallback& callback, double t0,
                                  double max_wall_time_s);

// Appends `history` to out.solve.history: renumbered after the records there, evaluation counts
// offset by out.solve's counts so far, elapsed times by t0, phases prefixed by `prefix`.
void append_history(ClosedCycleSolveResult& out, const std::string& prefix,
                    const std::vector<IterationRecord>& history, double t0);

// Appends a finished stage: its CycleSolveStage, its history (renumbered, prefixed, offset by t0),
// counts and iterations; sets the aggregate status and message to the stage's, and the objective
// if the stage is usable.
void append_cycle_stage(ClosedCycleSolveResult& out, const std::string& stage, double rho,
                        double smoothing_m, const SolverResult& r, double t0);

}  // namespace updraft::internal
