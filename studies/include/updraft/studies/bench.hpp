#pragma once
// The benchmark harness: any set of problems x solvers x guesses x seeds, one record per run, the
// statistics per (problem, solver, guess) with time ratios to a baseline solver of the same run,
// and the bench.json / bench.csv / bench.md texts that `updraft bench` writes.
//
// A problem is a BenchProblem: it solves one case (solver name, seed, guess name) and judges the
// result by its own check of the problem as stated (not the solver's view of it). Adapters:
// OcpBenchProblem (studies/ocp_bench.hpp: a user's Ocp or a reference-catalogue problem on its
// transcription, NLP backends by name) and ClosedCycleBenchProblem (studies/closed_cycle_bench.hpp:
// the closed-cycle scenarios with every solver and composition of `updraft solve`).
//
// Usage:
//   updraft::studies::Bench bench;
//   bench.add_problem(std::make_shared<updraft::studies::OcpBenchProblem>(spec));
//   updraft::studies::BenchOptions options;
//   options.solvers = {"ipopt", "sqp"};
//   options.seeds = {1, 2, 3};
//   const updraft::studies::BenchReport report = bench.run(options);
//   std::cout << updraft::studies::bench_markdown(report);
//
// Runs are sequential in the calling thread, so their times are comparable.

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace updraft::studies {

enum class ObjectiveSense { kMinimize, kMaximize };

// How a problem's objective is compared and named in the rendered files.
struct BenchObjective {
  ObjectiveSense sense = ObjectiveSense::kMinimize;
  // The per-run key in bench.json and the column of bench.csv, e.g. "altitude_gain_m".
  std::string key = "objective";
  // The statistics' keys are <stem>_median<_unit> and <stem>_best<_unit> (e.g. gain_median_m);
  // the table columns "<stem> median <unit>".
  std::string stem = "objective";
  std::string unit;  // e.g. "m"; empty: dimensionless
  // In sentences: "Best feasible <description> in this run: ..."
  std::string description = "objective";
};

// One case of a bench: the solver's name, the seed and the guess's name ("default", "random",
// ..., as the problem understands them).
struct BenchCase {
  std::string solver;
  std::uint64_t seed = 1;
  std::string guess = "default";
};

// One run's record.
struct BenchRecord {
  std::string problem;
  std::string solver;
  std::uint64_t seed = 0;
  std::string guess;
  std::string status;     // the solver's status, e.g. "CONVERGED"
  bool usable = false;    // the status says the point may be used
  bool feasible = false;  // usable, and the problem's own check of the point passed
  double objective = std::numeric_limits<double>::quiet_NaN();
  double wall_time_s = 0.0;
  long cost_evals = 0;
  long grad_evals = 0;
  int iterations = 0;
  // Problem-specific figures (name, value), written after the objective in bench.json and
  // bench.csv, e.g. the closed cycles' tf_s and max_closure_ratio. Every record of a problem has
  // the same names in the same order.
  std::vector<std::pair<std::string, double>> figures;
};

// Statistics of one (problem, solver, guess) over its seeds.
struct BenchStats {
  std::string problem;
  std::string solver;
  std::string guess;
  int runs = 0;
  int usable = 0;
  int feasible = 0;
  double success_rate = 0.0;                                       // feasible / runs
  double time_median_s = 0.0, time_min_s = 0.0, time_max_s = 0.0;  // over all runs
  double objective_median = 0.0, objective_best = 0.0;  // over feasible runs; NaN if none
  double cost_evals_median = 0.0, grad_evals_median = 0.0;  // over all runs
  // How far the best and the median feasible objective fall short of the best known, in % of
  // |best known| (positive = worse); NaN without a feasible run or a best known value.
  double gap_to_best_pct = 0.0;
  double gap_median_pct = 0.0;
  // time_median_s / the baseline solver's time_median_s (same problem and guess, same run); NaN
  // without the baseline.
  double time_ratio_to_baseline = 0.0;
};

class BenchProblem {
 public:
  virtual ~BenchProblem() = default;
  virtual std::string name() const = 0;
  virtual BenchObjective objective() const { return {}; }
  // The best objective known from elsewhere (a reference solution, a recorded optimum) and its
  // source, if any. The report's best known value is the better of this and the run's best.
  virtual std::optional<std::pair<double, std::string>> known_best() const { return std::nullopt; }
  // Solves one case and fills status, usable, feasible, objective, time, counts, iterations and
  // figures (the harness fills problem, solver, seed and guess). Throws std::invalid_argument for
  // a solver or guess name the problem does not take.
  virtual BenchRecord run(const BenchCase& c) const = 0;

  // Optional annotations of the rendered files. Extra keys of a bench.json summary entry:
  virtual void annotate(const BenchStats& stats, nlohmann::ordered_json& entry) const {}
  // A last column of the bench.md table ("" = none): its header and each row's cell.
  virtual std::string reference_column() const { return ""; }
  virtual std::string reference_cell(const BenchStats& stats) const { return ""; }
  // Markdown after the problem's table ("" = none), given every statistic of the problem.
  virtual std::string markdown_appendix(const std::vector<BenchStats>& stats) const { return ""; }
};

struct BenchOptions {
  std::vector<std::string> solvers;             // at least one
  std::vector<std::uint64_t> seeds = {1};       // at least one
  std::vector<std::string> guesses = {"default"};  // at least one
  // The solver whose median time the ratios divide by ("" = no ratios).
  std::string baseline_solver = "ipopt";
  // Called after every run with the records so far and the total number of runs (e.g. to write
  // a partial file or a progress line). May throw to abandon the bench.
  std::function<void(const std::vector<BenchRecord>& records, int total)> on_record;
  // Called before every run ("[3/20] S1 hybrid+sqp seed 3").
  std::function<void(const BenchCase& c, const std::string& problem, int index, int total)>
      on_start;

  // "" if valid, else "<field> ...: <why>".
  std::string validate() const;
};

// The best feasible run of one problem and the best known value.
struct BenchBest {
  std::string problem;
  bool found = false;  // any feasible run
  double objective = 0.0;
  std::string solver;
  std::uint64_t seed = 0;
  std::string guess;
  // Best known: the better of this run's best and BenchProblem::known_best(); NaN if neither.
  double best_known = std::numeric_limits<double>::quiet_NaN();
  std::string best_known_source;
};

struct BenchReport {
  std::vector<std::shared_ptr<const BenchProblem>> problems;
  std::vector<std::string> solvers;
  std::vector<std::uint64_t> seeds;
  std::vector<std::string> guesses;
  std::string baseline_solver;
  std::vector<BenchRecord> records;  // problem-major, then solver, guess, seed
  std::vector<BenchStats> stats;     // problem-major, then solver, guess (configured order)
  std::vector<BenchBest> best;       // one per problem
};

class Bench {
 public:
  // Problem names must be unique; throws std::invalid_argument otherwise (or for null).
  void add_problem(std::shared_ptr<const BenchProblem> problem);
  const std::vector<std::shared_ptr<const BenchProblem>>& problems() const { return problems_; }

  // Runs every problem x solver x guess x seed in that order. Throws std::invalid_argument for
  // invalid options or no problem; exceptions of a problem's run() or a callback propagate.
  BenchReport run(const BenchOptions& options) const;

 private:
  std::vector<std::shared_ptr<const BenchProblem>> problems_;
};

// The statistics and bests of `records` (e.g. the runs completed so far).
BenchReport summarize(const std::vector<std::shared_ptr<const BenchProblem>>& problems,
                      const BenchOptions& options, std::vector<BenchRecord> records);

double median(std::vector<double> values);  // NaN if empty
nlohmann::ordered_json number_or_null(double value);  // a JSON number, or null if not finite

// bench.json: {"config": config (or, if null, the problems, solvers, seeds, guesses and baseline),
// "runs": [...], "summary": [...], "best_feasible": [...]}.
nlohmann::ordered_json bench_json(const BenchReport& report,
                                  const nlohmann::ordered_json& config = nullptr);
// bench.csv: one row per run (all digits).
std::string bench_csv(const BenchReport& report);
// bench.md: "# updraft bench", `preamble` (or a sentence naming the problems, solvers, seeds and
// guesses), then per problem its best lines, its table and its appendix.
std::string bench_markdown(const BenchReport& report, const std::string& preamble = "");

}  // namespace updraft::studies
