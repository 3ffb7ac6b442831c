#pragma once
// Hybrid optimal search (HS) of paper 2, Table 2-6 and eq 91: a global swarm search (PsoSolver)
// composed with a local projected-gradient descent (DirectShootingSolver), in the spirit of
// pagmo's basin hopping. The components are the library's PSO and DS classes.
//
//   T = init_region_fraction, centre = initial guess
//   Step 1: PSO(initial_pso_iterations, T) around the centre -> gbest      ("hybrid/pso")
//   cycle = 1..max_cycles:
//     Step 2: DS(ds_steps) from gbest -> v_k, J_k                           ("hybrid/ds")
//             J_PG0 = J at the start of the first DS block.
//     Decision 1: if the DS block still made progress (relative decrease over the block
//             > ds_progress_tolerance and DS did not converge or fail), return to Step 2.
//             Otherwise the cost is "sufficiently high" for a local method to be stuck:
//             update T by eq 91, T = T * ratio(J_k, J_PG0), and re-seed PSO around v_k for
//             subsequent_pso_iterations moves (Step 1). A PSO restart that fails to improve the
//             best point counts as unproductive; after max_unproductive_restarts in a row, or when
//             T < min_region_fraction, the cycle loop ends.
//   Polish: DS from the best point with polish_max_iterations (to convergence) ("hybrid/polish").
//
// Eq 91 with signed costs: the seed's costs are positive and decrease, so J_k / J_PG0 in (0, 1]
// shrinks the search region as the cost improves. Altitude-gain costs are negative, where the raw
// ratio would be > 1 and grow the region on improvement. We use the sign-aware magnitude ratio
//   ratio = J_k / J_PG0   if J_PG0 > 0 and J_k >= 0,
//         = J_PG0 / J_k   if J_PG0 < 0 and J_k < 0,
//         = min_region_ratio otherwise (the cost crossed zero: a large improvement),
// which is <= 1 whenever J_k <= J_PG0, clamped to [min_region_ratio, 1] for each update.
//
// The closed-cycle method "hybrid" (closed_cycle_solve.hpp) runs these defaults, which are
// Tables 2-10 and 2-13 of the seed (N_HS = max_cycles and the final polish are not in the seed:
// the polish runs DS to its eq 86 test, as the seed's DS does); "hybrid-lbfgs" is the project's
// tuned variant.
//
// Status: that of the polish (kConverged when it converged); kTimeLimitReached / kUserStopped if
// stopped early. The solution is the best point ever evaluated by a phase.
// Deterministic for a fixed pso.seed whatever pso.num_threads (block b uses a seed derived from
// pso.seed and b).

#include <string>

#include "updraft/solvers/direct_shooting.hpp"
#include "updraft/solvers/pso.hpp"

namespace updraft {

struct HybridOptions {
  PsoOptions pso;                       // swarm parameters (max_iterations and
                                        // init_region_fraction are ignored; see below)
  DsOptions ds;                         // descent parameters (max_iterations ignored)
  int initial_pso_iterations = 40;      // N_PSO of the first block, >= 0
  int ds_steps = 20;                    // N_PG per DS block, >= 1
  int subsequent_pso_iterations = 30;   // N_PSO of the later blocks, >= 0
  double init_region_fraction = 0.05;   // initial T%, in (0, 1]
  int max_cycles = 20;                  // N_HS: number of DS blocks, >= 1
  double ds_progress_tolerance = 1e-3;  // relative decrease per DS block that counts as progress
  int max_unproductive_restarts = 3;    // PSO restarts without improvement before polishing, >= 1
  double min_region_fraction = 1e-4;    // stop re-seeding when T falls below, in [0, 1]
  double min_region_ratio = 0.1;        // lower clamp of the eq 91 ratio, in (0, 1]
  int polish_max_iterations = 2000;     // final DS iterations, >= 0

  // Validates this struct and the nested pso / ds options (messages name e.g.
  // "HybridOptions.ds_steps" or "PsoOptions.c1").
  void validate() const;
};

class HybridSolver : public Solver {
 public:
  explicit HybridSolver(HybridOptions options = {});

  std::string name() const override { return "hybrid"; }
  const HybridOptions& options() const { return options_; }
  // The components (configured from options().pso and options().ds).
  const PsoSolver& global_solver() const { return pso_; }
  const DirectShootingSolver& local_solver() const { return ds_; }

  void validate_options() const override { options_.validate(); }
  std::string check_problem(const BoxProblem& problem) const override;

 protected:
  SolverResult do_solve(const BoxProblem& problem, const Vector& guess,
                        SolveContext& context) const override;

 private:
  HybridOptions options_;
  PsoSolver pso_;
  DirectShootingSolver ds_;
};

// The eq 91 ratio described above.
double hybrid_region_ratio(double current_cost, double first_ds_cost, double min_ratio);

}  // namespace updraft
