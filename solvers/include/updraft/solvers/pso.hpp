#pragma once
// Local-best (ring) particle swarm optimization, paper 2 eqs 81-84 and Table 2-4.
//
// Per move k = 1..max_iterations, for every particle i and component j:
//   V_ij = w_k V_ij + c1 r1 (pbest_ij - x_ij) + c2 r2 (lbest_ij - x_ij)      (eq 81)
//   V_ij = clamp(V_ij, -vmax_j, vmax_j),  vmax_j = velocity_clamp_fraction (ub_j - lb_j)
//   V_ij = [x_ij + V_ij]_# - x_ij                                           (eqs 82, 84)
//   x_ij = x_ij + V_ij                                                       (eq 83)
// with r1, r2 uniform in [0, 1), the inertia w_k falling linearly from inertia_start (first move)
// to inertia_end (last move), pbest_i the best point particle i has visited and lbest_i the best
// pbest in its ring neighbourhood {i - L, ..., i + R} (indices mod num_particles, L = neighbours /
// 2, R = neighbours - L; neighbours >= num_particles - 1 gives the global-best swarm). Ties go to
// the lower index. A non-finite fitness never becomes a personal best.
//
// Initialization (Table 2-4 "randomly in region T% of the total feasible region"): particle 0 is
// the centre (the initial guess) itself; the others are uniform in the box
// [c - T/2 (ub - lb), c + T/2 (ub - lb)] clipped to the bounds, with velocities
// (uniform point of that box - x) / 2. All bounds must be finite. Two readings of the text: T% is
// a fraction of each bound width (of the volume it would be T^(1/n) per width, 0.92 for S1's 36
// unknowns: nearly the whole box), and the centre is kept as a particle although Table 2-4 draws
// every particle at random, so that HS's "update v = gbest" never leaves a better guess (S1 from
// its default guess: swarms without it end 7..40 m of penalized cost above the guess after 40
// moves, docs/closed_cycle_solvers.md "The methods by name").
//
// Evaluation count of one search: (num_particles - 1) for the initial swarm (the centre's value is
// known) + num_particles per move.
//
// DETERMINISM: random numbers are drawn on the solving thread in a fixed order from a portable
// xoshiro256** generator seeded with `seed`; fitnesses are evaluated in parallel and reduced in
// index order, so a given seed gives bit-identical results for every num_threads (provided the
// problem itself is deterministic).

#include <cstdint>
#include <string>

#include "updraft/solvers/solver.hpp"

namespace updraft {

struct PsoOptions {
  int num_particles = 25;                // swarm size, >= 2
  int neighbours = 8;                    // ring neighbourhood size (total, half each side), >= 0
  double inertia_start = 0.9;            // I_w at the first move, >= 0
  double inertia_end = 0.4;              // I_w at the last move, >= 0
  double c1 = 2.0;                       // cognitive (personal-best) acceleration, >= 0
  double c2 = 2.0;                       // social (local-best) acceleration, >= 0
  int max_iterations = 200;              // number of moves (N_PSO), >= 0
  double init_region_fraction = 1.0;     // T%: initial box width as a fraction of the bound widths,
                                         // in (0, 1]
  double velocity_clamp_fraction = 0.2;  // vmax as a fraction of the bound widths, in (0, 1]
  // Stop (kConverged) when max_i max_j |x_ij - gbest_j| / (ub_j - lb_j) <= collapse_tolerance.
  double collapse_tolerance = 1e-9;  // >= 0 (0 disables)
  // Stop (kStalled) when the global best has not improved for this many moves; 0 disables.
  int max_stall_iterations = 0;  // >= 0
  std::uint64_t seed = 42;       // random seed
  int num_threads = 1;           // evaluation threads including the caller; 0 = hardware

  // Throws std::invalid_argument, e.g. "PsoOptions.num_particles must be >= 2, got 0".
  void validate() const;
};

// Outcome of one swarm search (used by composite solvers).
struct PsoSearchResult {
  SolverStatus status = SolverStatus::kBudgetExhausted;
  std::string message;
  Vector best;  // global best point
  double best_value = 0.0;
  int iterations = 0;  // moves made
};

class PsoSolver : public Solver {
 public:
  explicit PsoSolver(PsoOptions options = {}) : options_(std::move(options)) {}

  std::string name() const override { return "pso"; }
  const PsoOptions& options() const { return options_; }
  PsoOptions& mutable_options() { return options_; }

  // One swarm search around `center` (inside the bounds, J(center) = center_value, which may be
  // NaN to have it evaluated) with initial region fraction `init_region_fraction` and at most
  // `max_iterations` moves, using `seed`. The best of the swarm is never worse than the centre.
  // For composite solvers: options are assumed valid and `context` comes from Solver::solve.
  // Records are reported with the given phase name.
  PsoSearchResult search(const BoxProblem& problem, const Vector& center, double center_value,
                         double init_region_fraction, int max_iterations, std::uint64_t seed,
                         const std::string& phase, SolveContext& context) const;

  void validate_options() const override { options_.validate(); }
  std::string check_problem(const BoxProblem& problem) const override;

 protected:
  SolverResult do_solve(const BoxProblem& problem, const Vector& guess,
                        SolveContext& context) const override;

 private:
  PsoOptions options_;
};

}  // namespace updraft
