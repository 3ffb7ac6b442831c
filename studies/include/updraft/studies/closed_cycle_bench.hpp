#pragma once
// The closed-cycle scenarios (S1, S2, a user's closed-cycle scenario file) as bench problems: every
// solver and composition of a scenario solve (cycles/scenario_solve.hpp), the altitude gain as the
// objective (maximized), feasible by the cycle's exact-model analysis (closure and every bound at
// every instant: analyze_cycle), and the seed paper's figures (Tables 2-9, 2-12) beside each
// method in the rendered files. `updraft bench` is this with flag parsing and progress lines.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "updraft/cycles/scenario_solve.hpp"
#include "updraft/studies/bench.hpp"

namespace updraft::studies {

// The seed paper 2 method a bench method is measured against, by the global phase of its name:
// "HS" for hybrid, hybrid-lbfgs and hybrid+<local>; "DS" for ds, ds-lbfgs and ds+<local>; "PSO"
// for pso and pso+<local>; "" (none) for the NLP backends alone. faithful: the method is the
// seed's own as the paper describes it (pso = Table 2-4, ds = Table 2-5, hybrid = Table 2-6);
// the others are the project's variants and compositions.
struct SeedCounterpart {
  std::string method;  // "HS", "DS", "PSO" or ""
  bool faithful = false;
};
SeedCounterpart seed_counterpart(const std::string& solver);

// A result reported by the seed's paper 2 for one (scenario, seed method).
struct SeedFigure {
  const char* scenario;
  const char* method;  // "HS" or "DS" (the paper reports no PSO-only result)
  const char* table;   // "Table 2-9" (S1) or "Table 2-12" (S2)
  double time_s;       // solution time (s); NaN if not reported
  double gain_m;       // altitude gain (m); NaN if not reported
  bool failed;         // the paper reports a failure
};

// The seed's figure of the counterpart of `solver` (seed_counterpart) for `scenario`, if the paper
// reports one.
std::optional<SeedFigure> seed_figure(const std::string& scenario, const std::string& solver);

// The best optimum recorded in docs/best_cycles.md for a builtin scenario (S1, S2), if any.
struct KnownOptimum {
  const char* scenario;
  double gain_m;
  const char* source;
};
std::optional<KnownOptimum> known_optimum(const std::string& scenario);

// The settings of a closed-cycle bench as recorded in bench.json's "config" and described in
// bench.md's preamble.
struct ClosedCycleBenchConfig {
  std::vector<std::string> scenarios;
  std::vector<std::string> solvers;
  int seeds = 0;
  std::uint64_t first_seed = 1;  // the runs' seeds are first_seed..first_seed+seeds-1
  std::string guess;
  std::string budget;
  int threads = 1;
  int starts = 1;
  int hops = 0;  // basin hops of the NLP solvers and compositions (0 = off)
  double hop_size = 0.01;
  int hop_batch = 1;         // basin-hop candidates per round
  int composition_hops = 0;  // without explicit hops, the basin hops the compositions take
  std::vector<double> presmoothing_m;  // explicit smoothing continuation (m), empty = off
  // Without an explicit continuation, the one the compositions take (the fast budget).
  std::vector<double> composition_presmoothing_m;
  // Explicit screened start of the runs with a smoothing continuation.
  int screening_starts = 0;
  int screening_steps = 0;
  // Without an explicit one, the screened start the compositions take (the screened budget;
  // 0 = none), and whether their screening solves may restore.
  int composition_screening_starts = 0;
  int composition_screening_steps = 0;
  bool composition_screening_restoration = true;
  int composition_screening_max_iterations = -1;  // the screening solves' cap, -1: none
  // The screening's pruning (ClosedCycleNlpOptions::screening_prune_iteration, -1: none, and
  // screening_prune_fraction).
  int composition_screening_prune_iteration = -1;
  double composition_screening_prune_fraction = 0.0;
};

// The config of a bench of `base` (the settings every run starts from) over `scenarios`,
// `solvers` and seeds first_seed..first_seed+`seeds`-1; guess is the label of base's guess.
ClosedCycleBenchConfig closed_cycle_bench_config(const std::vector<std::string>& scenarios,
                                                 const std::vector<std::string>& solvers, int seeds,
                                                 const std::string& guess,
                                                 const CycleSolveSettings& base,
                                                 std::uint64_t first_seed = 1);
nlohmann::ordered_json closed_cycle_bench_config_json(const ClosedCycleBenchConfig& config);
// bench.md's preamble for a closed-cycle bench (one paragraph).
std::string closed_cycle_bench_preamble(const ClosedCycleBenchConfig& config);

// The settings of one run of `solver` with `seed` from `base`: box solvers take no basin hops,
// smoothing or screening; the compositions' budgets (fast, screened) fall back to the default for
// the other solvers; a screened start needs a smoothing continuation.
CycleSolveSettings closed_cycle_run_settings(const CycleSolveSettings& base,
                                             const std::string& solver, std::uint64_t seed);

class ClosedCycleBenchProblem : public BenchProblem {
 public:
  // How a run is solved; the default is solve_scenario_cycle without an observer.
  using SolveFunction =
      std::function<CycleSolveRun(const Scenario&, const CycleSolveSettings&, const BenchCase&)>;

  // `base`: the settings of every run (solver and seed are set per run, closed_cycle_run_settings;
  // a warm start in base applies to the "default" guess). Throws std::invalid_argument for a
  // scenario that is not a closed cycle.
  ClosedCycleBenchProblem(Scenario scenario, CycleSolveSettings base, SolveFunction solve = {});

  std::string name() const override { return scenario_.id; }
  BenchObjective objective() const override;
  std::optional<std::pair<double, std::string>> known_best() const override;
  // Guesses: "default" (the scenario's, or base's warm start), "random", "manoeuvre", or the
  // label of base's warm start.
  BenchRecord run(const BenchCase& c) const override;

  void annotate(const BenchStats& stats, nlohmann::ordered_json& entry) const override;
  std::string reference_column() const override { return "seed paper"; }
  std::string reference_cell(const BenchStats& stats) const override;
  std::string markdown_appendix(const std::vector<BenchStats>& stats) const override;

 private:
  Scenario scenario_;
  CycleSolveSettings base_;
  SolveFunction solve_;
};

}  // namespace updraft::studies
