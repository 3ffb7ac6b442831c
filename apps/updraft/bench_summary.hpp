#pragma once
// `updraft bench` bookkeeping: one record per solve, the per-(scenario, method) statistics, the
// seed paper's reference figures, and the bench.json / bench.csv / bench.md texts.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace updraft::cli {

struct BenchRun {
  std::string scenario;
  std::string solver;
  std::uint64_t seed = 0;
  std::string status;
  bool usable = false;
  bool feasible = false;
  double altitude_gain_m = 0.0;
  double tf_s = 0.0;
  double max_closure_ratio = 0.0;
  double wall_time_s = 0.0;
  long cost_evals = 0;
  long grad_evals = 0;
  int iterations = 0;
};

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

struct BenchStats {
  std::string scenario;
  std::string solver;
  int runs = 0;
  int usable = 0;
  int feasible = 0;
  double success_rate = 0.0;                                       // feasible / runs
  double time_median_s = 0.0, time_min_s = 0.0, time_max_s = 0.0;  // over all runs
  double gain_median_m = 0.0, gain_best_m = 0.0;            // over feasible runs; NaN if none
  double cost_evals_median = 0.0, grad_evals_median = 0.0;  // over all runs
  double gap_to_best_pct = 0.0;      // (best known - method best) / |best known| * 100; NaN if the
                                     // method has no feasible run
  double gap_median_pct = 0.0;       // the same for the method's median feasible gain
  double time_ratio_to_ipopt = 0.0;  // time_median_s / Ipopt's time_median_s in this run; NaN
                                     // without an ipopt entry
};

// The best optimum recorded in docs/best_cycles.md for a builtin scenario (S1, S2), if any.
struct KnownOptimum {
  const char* scenario;
  double gain_m;
  const char* source;
};
std::optional<KnownOptimum> known_optimum(const std::string& scenario);

struct BenchScenarioBest {
  std::string scenario;
  bool found = false;  // any feasible run
  double gain_m = 0.0;
  std::string solver;
  std::uint64_t seed = 0;
  // Best known optimum: max(this run's best, the recorded KnownOptimum); NaN if neither exists.
  double best_known_m = 0.0;
  std::string best_known_source;
};

struct BenchConfig {
  std::vector<std::string> scenarios;
  std::vector<std::string> solvers;
  int seeds = 0;
  std::string guess;
  std::string budget;
  int threads = 1;
  int starts = 1;
  int hops = 0;  // --hops: basin hops of the NLP solvers and compositions (0 = off)
  double hop_size = 0.01;
  int hop_batch = 1;         // --hop-batch: basin-hop candidates per round
  int composition_hops = 0;  // without --hops, the basin hops the compositions take
  std::vector<double> presmoothing_m;  // --presmooth (m), empty = off
  // Without --presmooth, the smoothing continuation the compositions take (--budget fast).
  std::vector<double> composition_presmoothing_m;
  // --screen / --screen-steps: the screened start of the runs with a smoothing continuation.
  int screening_starts = 0;
  int screening_steps = 0;
  // Without --screen / --screen-steps, the screened start the compositions take (--budget
  // screened; 0 = none).
  int composition_screening_starts = 0;
  int composition_screening_steps = 0;
  // ... and whether their screening solves may restore
  // (ClosedCycleNlpOptions::screening_restoration).
  bool composition_screening_restoration = true;
};

struct BenchSummary {
  std::vector<BenchStats> stats;  // scenario-major, in the configured order
  std::vector<BenchScenarioBest> best;
};

double median(std::vector<double> values);  // NaN if empty
BenchSummary summarize(const BenchConfig& config, const std::vector<BenchRun>& runs);

nlohmann::ordered_json bench_json(const BenchConfig& config, const std::vector<BenchRun>& runs,
                                  const BenchSummary& summary);
std::string bench_csv(const std::vector<BenchRun>& runs);
std::string bench_markdown(const BenchConfig& config, const BenchSummary& summary);

}  // namespace updraft::cli
