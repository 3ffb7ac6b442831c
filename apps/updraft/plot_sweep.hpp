#pragma once
// The figures of `updraft sweep` (plot.hpp's module; docs/figures.md), from its rows:
//   one swept parameter   gain_map: the altitude gain against the parameter, feasible cases as
//                         filled points on a line, infeasible ones as open squares at their gain
//                         (cases without a result counted in the title)
//   two                   gain_map: a heat map of the gain over the two parameters (cells around
//                         a full-factorial grid's points, filled discs for Latin hypercube
//                         samples), each case's point marked, infeasible cases crossed out (the
//                         title says which mark is which)
//   more                  gain_map over the first two parameters (the others noted in the
//                         title), and gain_pairs: the gain map of every pair in one matrix

#include <vector>

#include "plot.hpp"
#include "updraft/studies/sweep.hpp"

namespace updraft::cli {

FigureSet sweep_figures(const studies::SweepSpec& spec, const std::vector<studies::SweepRow>& rows);

}  // namespace updraft::cli
