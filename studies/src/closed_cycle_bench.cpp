#include "updraft/studies/closed_cycle_bench.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "updraft/cycles/composition.hpp"

#include "text.hpp"

namespace updraft::studies {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The seed's paper 2 (shared/seed/000_999c0a64038f3164.txt): Table 2-9 "Method Performance
// Comparison" (S1, single thermal) and Table 2-12 "Thermal and Wind Gradient Scenario Algorithm
// Performance" (S2). The paper has no PSO-only result (PSO runs only inside HS).
constexpr SeedFigure kSeedFigures[] = {
    {"S1", "HS", "Table 2-9", 27.0, 8.6, false},
    {"S1", "DS", "Table 2-9", 26.0, 7.5, false},
    {"S2", "HS", "Table 2-12", 57.8, 9.9, false},
    {"S2", "DS", "Table 2-12", kNaN, kNaN, true},  // "Failure", "NA"
};

// docs/best_cycles.md: the best cycles of multi-start studies (scripts/multistart_cycles.sh) with
// every bound of MODELS.md section 4 held at every instant; exact-model analyses.
constexpr KnownOptimum kKnownOptima[] = {
    {"S1", 19.6702, "docs/best_cycles.md"},
    {"S2", 30.6359, "docs/best_cycles.md"},
};

using internal::joined;
using internal::num;

// "HS 8.6 m in 27 s", "DS failed", "PSO not reported" or "-" (no counterpart).
std::string seed_text(const std::string& scenario, const std::string& solver) {
  const SeedCounterpart c = seed_counterpart(solver);
  if (c.method.empty()) return "-";
  const auto f = seed_figure(scenario, solver);
  if (!f) return c.method + " not reported";
  if (f->failed) return c.method + " failed";
  return fmt::format("{} {} m in {} s", c.method, num(f->gain_m, 1),
                     fmt::format("{:g}", f->time_s));
}


// The bench.md header's note on the screened start ("" without one): the compositions' (--budget
// screened) if they take one, else the one of --screen.
std::string screening_note(const ClosedCycleBenchConfig& c) {
  const bool compositions = c.composition_screening_starts > 0;
  const int starts = compositions ? c.composition_screening_starts : c.screening_starts;
  const int steps = compositions ? c.composition_screening_steps : c.screening_steps;
  const bool restoration = !compositions || c.composition_screening_restoration;
  const int cap = compositions ? c.composition_screening_max_iterations : -1;
  const int prune = compositions ? c.composition_screening_prune_iteration : -1;
  if (starts <= 0) return "";
  return fmt::format(
      "; screened start{}: {} random manoeuvres besides the start, each solved on the first "
      "smoothing width on {} RK4 steps{}{}{}",
      compositions ? " (compositions)" : "", starts,
      steps > 0 ? std::to_string(steps) : std::string("the scenario's"),
      cap >= 0 ? fmt::format(" for at most {} iterations", cap) : std::string(),
      prune >= 1 ? fmt::format(", pruned at iteration {} below {:g} % of the best converged gain",
                               prune, 100.0 * c.composition_screening_prune_fraction)
                 : std::string(),
      restoration ? "" : " (a manoeuvre that would need the SQP's restoration phase drops out)");
}

// "as the seed describes it (Table 2-6)" / "project variant" / "project composition" / "-".
std::string reproduces_text(const std::string& solver) {
  const SeedCounterpart c = seed_counterpart(solver);
  if (c.method.empty()) return "- (not in the seed)";
  if (c.faithful) {
    const char* table = c.method == "HS"   ? "Table 2-6"
                        : c.method == "DS" ? "Table 2-5"
                                           : "Table 2-4";
    return fmt::format("{}, as the seed describes it ({})", c.method, table);
  }
  return fmt::format("{}, project {}", c.method,
                     solver.find('+') != std::string::npos ? "composition" : "variant");
}

}  // namespace

SeedCounterpart seed_counterpart(const std::string& solver) {
  const std::string global = solver.substr(0, solver.find('+'));
  SeedCounterpart c;
  if (global == "hybrid" || global == "hybrid-lbfgs") c.method = "HS";
  if (global == "ds" || global == "ds-lbfgs") c.method = "DS";
  if (global == "pso") c.method = "PSO";
  c.faithful = solver == "pso" || solver == "ds" || solver == "hybrid";
  return c;
}

std::optional<SeedFigure> seed_figure(const std::string& scenario, const std::string& solver) {
  const std::string method = seed_counterpart(solver).method;
  for (const SeedFigure& f : kSeedFigures) {
    if (scenario == f.scenario && method == f.method) return f;
  }
  return std::nullopt;
}

std::optional<KnownOptimum> known_optimum(const std::string& scenario) {
  for (const KnownOptimum& k : kKnownOptima) {
    if (scenario == k.scenario) return k;
  }
  return std::nullopt;
}

ClosedCycleBenchConfig closed_cycle_bench_config(const std::vector<std::string>& scenarios,
                                                 const std::vector<std::string>& solvers, int seeds,
                                                 const std::string& guess,
                                                 const CycleSolveSettings& base,
                                                 std::uint64_t first_seed) {
  ClosedCycleBenchConfig config;
  config.scenarios = scenarios;
  config.solvers = solvers;
  config.seeds = seeds;
  config.first_seed = first_seed;
  config.guess = guess;
  config.budget = to_string(base.budget);
  config.threads = base.threads;
  config.starts = base.starts;
  config.hops = base.hops.value_or(0);
  const bool any_composition = std::any_of(solvers.begin(), solvers.end(), [](const auto& s) {
    return parse_composed_solver(s).has_value();
  });
  if (any_composition && base.budget != SolveBudget::kSmall && !base.hops) {
    config.composition_hops =
        base.budget == SolveBudget::kScreened ? kScreenedComposition.basin_hops : kCompositionHops;
  }
  config.hop_size = base.hop_size;
  config.hop_batch = base.hop_batch;
  config.presmoothing_m = base.presmoothing_m.value_or(std::vector<double>{});
  if (any_composition && base.budget == SolveBudget::kFast && !base.presmoothing_m)
    config.composition_presmoothing_m = kFastCompositionPresmoothing;
  if (any_composition && base.budget == SolveBudget::kScreened && !base.presmoothing_m)
    config.composition_presmoothing_m = kScreenedComposition.presmoothing_m;
  config.screening_starts = base.screening_starts.value_or(0);
  config.screening_steps = base.screening_steps.value_or(0);
  if (any_composition && base.budget == SolveBudget::kScreened) {
    config.composition_screening_starts =
        base.screening_starts.value_or(kScreenedComposition.screening_starts);
    config.composition_screening_steps =
        base.screening_steps.value_or(kScreenedComposition.screening_steps);
    config.composition_screening_restoration = kScreenedComposition.screening_restoration;
    config.composition_screening_max_iterations = kScreenedComposition.screening_max_iterations;
    config.composition_screening_prune_iteration = kScreenedComposition.screening_prune_iteration;
    config.composition_screening_prune_fraction = kScreenedComposition.screening_prune_fraction;
  }
  return config;
}

nlohmann::ordered_json closed_cycle_bench_config_json(const ClosedCycleBenchConfig& config) {
  return nlohmann::ordered_json{
      {"scenarios", config.scenarios},
      {"solvers", config.solvers},
      {"seeds", config.seeds},
      {"first_seed", config.first_seed},
      {"guess", config.guess},
      {"budget", config.budget},
      {"threads", config.threads},
      {"starts", config.starts},
      {"hops", config.hops},
      {"hop_size", config.hop_size},
      {"hop_batch", config.hop_batch},
      {"composition_hops", config.composition_hops},
      {"presmoothing_m", config.presmoothing_m},
      {"composition_presmoothing_m", config.composition_presmoothing_m},
      {"screening_starts", config.screening_starts},
      {"screening_steps", config.screening_steps},
      {"composition_screening_starts", config.composition_screening_starts},
      {"composition_screening_steps", config.composition_screening_steps},
      {"composition_screening_restoration", config.composition_screening_restoration},
      {"composition_screening_max_iterations", config.composition_screening_max_iterations},
      {"composition_screening_prune_iteration", config.composition_screening_prune_iteration},
      {"composition_screening_prune_fraction", config.composition_screening_prune_fraction}};
}

std::string closed_cycle_bench_preamble(const ClosedCycleBenchConfig& config) {
  std::string scen = joined(config.scenarios), solv = joined(config.solvers);
  return fmt::format(
      "Scenarios {}; solvers {}; seeds {}..{}; {} guess; {} budget; {} thread(s); {} start(s) "
      "per run{}. Runs are sequential in one process. Times are wall-clock seconds of the whole "
      "solve pipeline (all starts); gains (m) are over feasible runs only (exact model, "
      "MODELS.md section 4 tolerances); success = feasible fraction; gaps are to the best known "
      "optimum; time ratio = median time / Ipopt's median time in this run. Seed paper: Tables "
      "2-9 (S1) and 2-12 (S2) of paper 2, on other hardware (2006) and with other budgets; "
      "pso, ds and hybrid are the seed's methods as it describes them (Tables 2-4, 2-5, 2-6 with "
      "the parameters of Tables 2-10 and 2-13), ds-lbfgs, hybrid-lbfgs and the compositions "
      "(global+local, whose global phase is the -lbfgs variant) the project's; each is set "
      "beside the seed figure of the method it reproduces or builds on (HS, DS, PSO).\n",
      scen, solv, config.first_seed, config.first_seed + config.seeds - 1, config.guess,
      config.budget != "fast" && config.budget != "screened"
          ? config.budget
          : config.budget + " (compositions; the other solvers default)",
      config.threads, config.starts,
      (config.hops > 0 ? fmt::format("; basin hopping (NLP solvers and compositions): stop after "
                                     "{} hops without improvement, hop size {}",
                                     config.hops, config.hop_size)
       : config.composition_hops > 0
           ? fmt::format("; basin hopping (compositions): stop after {} hops without "
                         "improvement, hop size {}",
                         config.composition_hops, config.hop_size)
           : std::string()) +
          (config.hop_batch > 1
               ? fmt::format("; {} basin-hop candidates per round", config.hop_batch)
               : std::string()) +
          (!config.presmoothing_m.empty()
               ? fmt::format("; smoothing continuation {} m before the first local solve",
                             fmt::join(config.presmoothing_m, ", "))
           : !config.composition_presmoothing_m.empty()
               ? fmt::format("; smoothing continuation (compositions) {} m before the first "
                             "local solve",
                             fmt::join(config.composition_presmoothing_m, ", "))
               : std::string()) +
          screening_note(config));
}

CycleSolveSettings closed_cycle_run_settings(const CycleSolveSettings& base,
                                             const std::string& solver, std::uint64_t seed) {
  CycleSolveSettings s = base;
  s.solver = solver;
  s.seed = seed;
  if (!takes_basin_hops(solver)) {  // box solvers take no basin hops
    s.hops = 0;
    s.hop_batch = 1;
    s.presmoothing_m = std::vector<double>{};
  }
  if (is_composition_budget(s.budget) && !parse_composed_solver(solver)) {
    // fast and screened are for compositions; the others run the default budget and take a
    // screened start only with a continuation of their own.
    s.budget = SolveBudget::kDefault;
  }
  if (presmoothing(s).empty()) s.screening_starts = 0;
  return s;
}

ClosedCycleBenchProblem::ClosedCycleBenchProblem(Scenario scenario, CycleSolveSettings base,
                                                 SolveFunction solve)
    : scenario_(std::move(scenario)), base_(std::move(base)), solve_(std::move(solve)) {
  if (scenario_.kind != ScenarioKind::kClosedCycle) {
    throw std::invalid_argument("ClosedCycleBenchProblem: '" + scenario_.id +
                                "' is not a closed-cycle scenario");
  }
  if (!solve_) {
    solve_ = [](const Scenario& sc, const CycleSolveSettings& s, const BenchCase&) {
      return solve_scenario_cycle(sc, s);
    };
  }
}

BenchObjective ClosedCycleBenchProblem::objective() const {
  BenchObjective o;
  o.sense = ObjectiveSense::kMaximize;
  o.key = "altitude_gain_m";
  o.stem = "gain";
  o.unit = "m";
  o.description = "altitude gain";
  return o;
}

std::optional<std::pair<double, std::string>> ClosedCycleBenchProblem::known_best() const {
  if (const auto k = known_optimum(scenario_.id)) return std::make_pair(k->gain_m, k->source);
  return std::nullopt;
}

BenchRecord ClosedCycleBenchProblem::run(const BenchCase& c) const {
  CycleSolveSettings s = closed_cycle_run_settings(base_, c.solver, c.seed);
  if (c.guess == "default" || (s.warm_start && c.guess == s.warm_start_label)) {
    s.guess = CycleGuessKind::kDefault;
  } else {
    s.guess = parse_cycle_guess_kind(c.guess);  // throws std::invalid_argument
    s.warm_start.reset();
  }
  const CycleSolveRun run = solve_(scenario_, s, c);
  const SolverResult& r = run.result.solve;
  const CycleAnalysis& a = run.result.cycle;
  BenchRecord out;
  out.status = to_string(r.status);
  out.usable = is_usable(r.status);
  out.feasible = out.usable && a.feasible;
  out.objective = a.altitude_gain_m;
  out.wall_time_s = r.wall_time_s;
  out.cost_evals = r.cost_evals;
  out.grad_evals = r.grad_evals;
  out.iterations = r.iterations;
  out.figures = {{"tf_s", a.tf_s}, {"max_closure_ratio", a.max_closure_ratio}};
  return out;
}

void ClosedCycleBenchProblem::annotate(const BenchStats& s, nlohmann::ordered_json& e) const {
  const SeedCounterpart c = seed_counterpart(s.solver);
  e["seed_method"] =
      c.method.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(c.method);
  e["seed_faithful"] = c.faithful;
  const auto f = seed_figure(s.problem, s.solver);
  e["seed_paper"] = f ? nlohmann::ordered_json{{"method", f->method},
                                               {"table", f->table},
                                               {"time_s", number_or_null(f->time_s)},
                                               {"altitude_gain_m", number_or_null(f->gain_m)},
                                               {"failed", f->failed}}
                      : nlohmann::ordered_json(nullptr);
}

std::string ClosedCycleBenchProblem::reference_cell(const BenchStats& s) const {
  return seed_text(s.problem, s.solver);
}

std::string ClosedCycleBenchProblem::markdown_appendix(const std::vector<BenchStats>& stats) const {
  const std::string& scenario = scenario_.id;
  std::string s = fmt::format(
      "\n### {}: seed paper vs this run\n\n"
      "| method | reproduces | seed paper | success | gain median m | gain best m | "
      "gain median - seed m | time median s | time / seed |\n"
      "|---|---|---|---:|---:|---:|---:|---:|---:|\n",
      scenario);
  for (const bool faithful : {true, false}) {
    for (const BenchStats& st : stats) {
      if (seed_counterpart(st.solver).faithful != faithful) continue;
      const auto f = seed_figure(scenario, st.solver);
      const bool figure = f && !f->failed;
      s += fmt::format("| {} | {} | {} | {}/{} | {} | {} | {} | {} | {} |\n", st.solver,
                       reproduces_text(st.solver),
                       f ? fmt::format("{} ({})", seed_text(scenario, st.solver), f->table)
                         : seed_text(scenario, st.solver),
                       st.feasible, st.runs, num(st.objective_median, 3), num(st.objective_best, 3),
                       figure ? num(st.objective_median - f->gain_m, 2) : std::string("-"),
                       num(st.time_median_s, 2),
                       figure ? num(st.time_median_s / f->time_s, 3) : std::string("-"));
    }
  }
  return s;
}

}  // namespace updraft::studies
