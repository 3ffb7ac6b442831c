#include "updraft/cycles/scenario_solve.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "updraft/core/single_shooting.hpp"
#include "updraft/cycles/closed_cycle_nlp.hpp"
#include "updraft/cycles/composition.hpp"
#include "updraft/problems/closed_cycle.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/solvers/internal.hpp"

namespace updraft {

bool is_composition_budget(SolveBudget budget) {
  return budget == SolveBudget::kFast || budget == SolveBudget::kScreened;
}

std::string to_string(SolveBudget budget) {
  switch (budget) {
    case SolveBudget::kSmall:
      return "small";
    case SolveBudget::kThorough:
      return "thorough";
    case SolveBudget::kFast:
      return "fast";
    case SolveBudget::kScreened:
      return "screened";
    case SolveBudget::kDefault:
      break;
  }
  return "default";
}

namespace {

bool screened_composition(const CycleSolveSettings& s) {
  return s.budget == SolveBudget::kScreened && parse_composed_solver(s.solver);
}

}  // namespace

int basin_hops(const CycleSolveSettings& s) {
  const bool composition = parse_composed_solver(s.solver).has_value();
  if (screened_composition(s)) return s.hops.value_or(kScreenedComposition.basin_hops);
  return s.hops.value_or(composition && s.budget != SolveBudget::kSmall ? kCompositionHops : 0);
}

std::vector<double> presmoothing(const CycleSolveSettings& s) {
  const bool composition = parse_composed_solver(s.solver).has_value();
  if (screened_composition(s))
    return s.presmoothing_m.value_or(kScreenedComposition.presmoothing_m);
  return s.presmoothing_m.value_or(composition && s.budget == SolveBudget::kFast
                                       ? kFastCompositionPresmoothing
                                       : std::vector<double>{});
}

int screening_starts(const CycleSolveSettings& s) {
  return s.screening_starts.value_or(screened_composition(s) ? kScreenedComposition.screening_starts
                                                             : 0);
}

int screening_steps(const CycleSolveSettings& s) {
  return s.screening_steps.value_or(screened_composition(s) ? kScreenedComposition.screening_steps
                                                            : 0);
}

int screening_max_iterations(const CycleSolveSettings& s) {
  return screened_composition(s) ? kScreenedComposition.screening_max_iterations : -1;
}

int screening_prune_iteration(const CycleSolveSettings& s) {
  return screened_composition(s) ? kScreenedComposition.screening_prune_iteration : -1;
}

double screening_prune_fraction(const CycleSolveSettings& s) {
  return screened_composition(s) ? kScreenedComposition.screening_prune_fraction
                                 : ClosedCycleNlpOptions{}.screening_prune_fraction;
}

bool screening_restoration(const CycleSolveSettings& s) {
  return screened_composition(s) ? kScreenedComposition.screening_restoration : true;
}

bool warm_continuation(const CycleSolveSettings& s) {
  return screened_composition(s) && kScreenedComposition.warm_continuation;
}

ClosedCycleSolveOptions make_solve_options(const CycleSolveSettings& s) {
  const auto composed = parse_composed_solver(s.solver);
  ClosedCycleSolveOptions o(composed ? composition_global_method(composed->global) : s.solver);
  o.seed = s.seed;
  o.guess = s.guess;
  o.num_threads = s.threads;
  o.max_wall_time_s = s.max_time_s;
  if (s.budget == SolveBudget::kThorough) {
    o.continuation_iterations = 4000;
    o.exact_polish_iterations = 2000;
    o.hybrid.polish_max_iterations = 6000;
    o.ds.lbfgs_memory = 40;
    o.hybrid.ds.lbfgs_memory = 40;
  }
  if (is_composition_budget(s.budget)) {
    // The global phase of a composition only finds the basin; the local NLP solver closes the
    // cycle. So: 5 HS blocks, no polish, one penalty stage, no exact-model stage or closure
    // repair. The rescue stays: it runs only when that phase ends on an infeasible cycle, as from
    // S2's random guesses (the tf = 2 s trap), where the SQP could not close the cycle
    // (0 of 10 seeds feasible without it, 10 of 10 with it; docs/closed_cycle_solvers.md).
    o.hybrid.max_cycles = 5;
    o.hybrid.polish_max_iterations = 0;
    o.penalty_scales = {o.penalty_scales.front()};
    o.exact_polish_iterations = 0;
    o.restore_feasibility = false;
  }
  if (s.budget == SolveBudget::kScreened) {
    // The screened start does not depend on the global cycle closing (its manoeuvres are
    // screened beside it), so the rescue only costs time: S2 from S2.toml's guess and from
    // random guesses, seeds 1-10, 10 of 10 within 1 % with and without it, 0.1 s faster without.
    o.rescue_attempts = 0;
  }
  if (s.budget == SolveBudget::kSmall) {
    // Smoke-test budget: every stage runs, each for a few iterations only.
    o.pso.num_particles = 10;
    o.pso.max_iterations = 8;
    o.ds.max_iterations = 15;
    o.hybrid.pso.num_particles = 10;
    o.hybrid.initial_pso_iterations = 4;
    o.hybrid.subsequent_pso_iterations = 3;
    o.hybrid.ds_steps = 5;
    o.hybrid.max_cycles = 2;
    o.hybrid.polish_max_iterations = 10;
    o.continuation_iterations = 10;
    o.exact_polish_iterations = 10;
    o.restoration_iterations = 3;
  }
  return o;
}

namespace {

// Smoke-test budget of the NLP backends (Ipopt iterations, NLopt evaluations).
constexpr int kSmallNlpIterations = 30;

ClosedCycleSolveResult solve_start(const CycleSolveRun& run,
                                   const std::shared_ptr<const ClosedCycleOcp>& ocp,
                                   const CycleSolveSettings& s, ProgressCallback callback) {
  const Vector& guess = s.warm_start ? *s.warm_start : run.problem.guess;
  const auto composed = parse_composed_solver(s.solver);
  if (!composed && !backends::is_nlp_solver(s.solver)) {
    ClosedCycleSolveOptions options = make_solve_options(s);
    options.callback = std::move(callback);
    return solve_closed_cycle(ocp, run.problem.controls, run.problem.steps, guess, options);
  }
  const std::string nlp_name = composed ? composed->local : s.solver;
  std::unique_ptr<NlpSolver> solver =
      s.max_iterations ? backends::make_capped_nlp_solver(
                             nlp_name, s.budget == SolveBudget::kSmall
                                           ? std::min(*s.max_iterations, kSmallNlpIterations)
                                           : *s.max_iterations)
      : s.budget == SolveBudget::kSmall ? backends::make_nlp_solver(nlp_name, kSmallNlpIterations)
                                        : backends::make_nlp_solver(nlp_name);
  if (screened_composition(s)) {  // before the user's --option, which may override it
    backends::apply_backend_options(
        *solver, {{"sqp", "degenerate_hessian_iterations",
                   std::to_string(kScreenedComposition.degenerate_hessian_iterations)}});
  }
  backends::apply_backend_options(*solver, s.backend_options);  // after the budget and the caps
  ClosedCycleNlpOptions options;
  options.transcription = cycle_transcription_for(nlp_name);
  options.seed = s.seed;
  options.guess = s.guess;
  options.basin_hops = basin_hops(s);
  options.hop_size = s.hop_size;
  options.hop_batch = s.hop_batch;
  options.presmoothing_m = presmoothing(s);
  options.screening_starts = screening_starts(s);
  options.screening_steps = screening_steps(s);
  options.screening_max_iterations = screening_max_iterations(s);
  options.screening_prune_iteration = screening_prune_iteration(s);
  options.screening_prune_fraction = screening_prune_fraction(s);
  options.screening_restoration = screening_restoration(s);
  options.warm_continuation = warm_continuation(s);
  options.max_wall_time_s = s.max_time_s;
  options.num_threads = s.threads;
  options.callback = callback;
  if (composed) {
    ClosedCycleSolveOptions global = make_solve_options(s);
    global.callback = std::move(callback);
    return solve_closed_cycle_composed(ocp, run.problem.controls, run.problem.steps, guess, global,
                                       *solver, options);
  }
  return solve_closed_cycle_nlp(ocp, run.problem.controls, run.problem.steps, guess, *solver,
                                options);
}

// Starts that run at the same time: with --starts > 1 and --threads N != 1 (0 = every core),
// min(N, starts) when the NLP backend (the local one of a composition) can solve concurrently
// (NlpSolver::concurrent_copy: sqp), each start then on one thread; else 1.
int concurrent_starts(const CycleSolveSettings& s) {
  if (s.starts <= 1 || s.threads == 1) return 1;
  const auto composed = parse_composed_solver(s.solver);
  const std::string nlp_name = composed ? composed->local : s.solver;
  if (!backends::is_nlp_solver(nlp_name) || !backends::make_nlp_solver(nlp_name)->concurrent_copy())
    return 1;
  const int threads = s.threads > 0
                          ? s.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::min(threads, s.starts);
}

// Is b a better start than a? Usable and feasible first, then gain; else closer to closure.
bool better_start(const ClosedCycleSolveResult& b, const ClosedCycleSolveResult& a) {
  const bool bf = is_usable(b.solve.status) && b.cycle.feasible;
  const bool af = is_usable(a.solve.status) && a.cycle.feasible;
  if (bf != af) return bf;
  if (bf) return b.cycle.altitude_gain_m > a.cycle.altitude_gain_m;
  if (is_usable(b.solve.status) != is_usable(a.solve.status)) return is_usable(b.solve.status);
  return b.cycle.max_closure_ratio < a.cycle.max_closure_ratio;
}

// A warm start never ends below its guess: if the guess is a feasible cycle on the exact model
// with a higher gain than the result, or the result is not a usable feasible cycle, the result
// becomes the guess, reported STALLED (usable: it made no progress from a usable point), its
// message starting "kept the <origin> cycle: <why>". Returns the why (empty if the result stands):
// the solve ended unusable, or its cycle is infeasible on the exact model, or it gains less; plus
// the status of its last stage when that did not converge. Invalid options or problems are
// reported as they are.
std::string keep_guess_if_better(const CycleSolveRun& run, const ClosedCycleOcp& ocp,
                                 const Vector& guess, const std::string& origin,
                                 ClosedCycleSolveResult& result) {
  const SolverStatus status = result.solve.status;
  if (status == SolverStatus::kInvalidOptions || status == SolverStatus::kInvalidProblem) return {};
  const CycleAnalysis g =
      analyze_cycle(ocp, run.problem.controls, run.problem.steps, guess);  // on the exact model
  if (!g.feasible) return {};
  const bool result_feasible = is_usable(status) && result.cycle.feasible;
  // A feasible result within kSameGainM of the guess's gain is the guess's cycle found again
  // (a solve from an optimum converges to it up to rounding): it stands with its own status.
  constexpr double kSameGainM = 1e-6;
  if (result_feasible && result.cycle.altitude_gain_m >= g.altitude_gain_m - kSameGainM) return {};
  std::string why;
  if (!is_usable(status)) {
    why = fmt::format("the solve ended {}", to_string(status));
  } else if (!result.cycle.feasible) {
    why = fmt::format("the solve ended {} on a cycle infeasible on the exact model ({})",
                      to_string(status), result.cycle.violation);
  } else {
    why = fmt::format("the solve ended {} on a cycle that gains less ({:.6f} m < {:.6f} m)",
                      to_string(status), result.cycle.altitude_gain_m, g.altitude_gain_m);
  }
  if (!result.stages.empty() && result.stages.back().status != SolverStatus::kConverged) {
    why += fmt::format("; its last stage, {}, ended {}", result.stages.back().name,
                       to_string(result.stages.back().status));
  }
  result.solve.solution = guess;
  result.solve.objective = cycle_objective(ocp, g);
  result.cycle = g;
  result.solve.status = SolverStatus::kStalled;
  result.solve.message = "kept the " + origin + " cycle: " + why + " (" + result.solve.message + ")";
  return why;
}

// StartOutcome::stopped_by_cap.
bool stopped_by_cap(const ClosedCycleSolveResult& result, const CycleSolveSettings& s) {
  auto capped = [&s](SolverStatus status) {
    return status == SolverStatus::kTimeLimitReached ||
           (s.max_iterations && status == SolverStatus::kBudgetExhausted);
  };
  if (capped(result.solve.status)) return true;
  // A cap that ended the start on an infeasible point reads INFEASIBLE: the start used its whole
  // time, or Ipopt says which limit it hit.
  if (std::isfinite(s.max_time_s) && result.solve.wall_time_s >= s.max_time_s) return true;
  const std::string& m = result.solve.message;
  if (m.find("Maximum_CpuTime_Exceeded") != std::string::npos) return true;
  if (s.max_iterations && m.find("Maximum_Iterations_Exceeded") != std::string::npos) return true;
  const bool composed = parse_composed_solver(s.solver).has_value();
  for (const CycleSolveStage& stage : result.stages) {
    // Not the user's caps: a composition's global phase ends on its own move budget, and a
    // screening solve on the screened composition's cap (screening_max_iterations).
    if (composed && stage.name.rfind("local:", 0) != 0) continue;
    if (stage.name.find("screen") != std::string::npos) continue;
    if (capped(stage.status)) return true;
  }
  return false;
}

}  // namespace

CycleSolveRun solve_scenario_cycle(const Scenario& scenario, const CycleSolveSettings& settings,
                                   CycleSolveObserver* observer) {
  if (scenario.kind != ScenarioKind::kClosedCycle) {
    throw std::invalid_argument(fmt::format(
        "{}: scenario '{}' is a {} problem; a cycle solve takes closed-cycle scenarios (S1, S2)",
        scenario.source, scenario.id, to_string(scenario.kind)));
  }
  check_cycle_solve_settings(settings);
  CycleSolveRun run{scenario, build_problem(scenario), {}, {}, {}, {}, 0, {}};
  auto ocp = std::dynamic_pointer_cast<const ClosedCycleOcp>(run.problem.ocp);
  if (!ocp) throw std::runtime_error("the closed-cycle scenario did not build a ClosedCycleOcp");
  ClosedCycleModel exact;
  exact.wind = scenario.wind;
  run.exact_wind = with_wind_smoothing(exact, 0.0).wind;
  if (takes_basin_hops(settings.solver)) {  // an NLP backend or a composition
    run.transcription = to_string(cycle_transcription_for(settings.solver));
  }
  if (settings.warm_start) {
    const SingleShooting ss(run.problem.ocp, run.problem.controls, run.problem.steps);
    if (settings.warm_start->size() != ss.num_variables()) {
      throw std::invalid_argument(fmt::format(
          "warm_start has {} entries, the scenario has {} decision variables",
          settings.warm_start->size(), ss.num_variables()));
    }
    run.problem.guess = *settings.warm_start;
    for (std::size_t i = 0; i < settings.further_warm_starts.size(); ++i) {
      const std::size_t n = settings.further_warm_starts[i].guess.size();
      if (n != ss.num_variables()) {
        throw std::invalid_argument(
            fmt::format("further_warm_starts[{}] has {} entries, the scenario has {} decision "
                        "variables",
                        i, n, ss.num_variables()));
      }
    }
  }

  // Each start is deterministic for its seed, whatever runs beside it, so concurrent starts give
  // the one-after-another result; they are reduced in start order below.
  const int workers = concurrent_starts(settings);
  const auto start_settings = [&settings, workers](int k) {
    CycleSolveSettings s = settings;
    s.seed = settings.seed + static_cast<std::uint64_t>(k);
    s.further_warm_starts.clear();
    const std::size_t further = settings.further_warm_starts.size();
    if (k > 0 && static_cast<std::size_t>(k) <= further) {
      const CycleSolveSettings::WarmStart& w = settings.further_warm_starts[k - 1];
      s.warm_start = w.guess;
      s.warm_start_label = w.label;
      s.warm_start_origin = w.origin;
    } else if (k > 0) {
      if (s.guess != CycleGuessKind::kManoeuvre) s.guess = CycleGuessKind::kRandom;
      s.warm_start.reset();
    }
    if (workers > 1) s.threads = 1;
    return s;
  };
  std::vector<ClosedCycleSolveResult> results(settings.starts);
  const auto solve_one = [&](int k) {
    ProgressCallback callback;
    if (observer != nullptr) callback = observer->start_began(k, settings.starts);
    if (!callback) callback = [](const IterationRecord&) { return true; };
    results[k] = solve_start(run, ocp, start_settings(k), std::move(callback));
    if (observer != nullptr) observer->start_ended(k);
  };
  const auto t0 = std::chrono::steady_clock::now();
  if (settings.only_start) {
    solve_one(*settings.only_start);
  } else if (workers <= 1) {
    for (int k = 0; k < settings.starts; ++k) solve_one(k);
  } else {
    std::atomic<int> next{0};
    std::mutex error_mutex;
    std::exception_ptr error;
    std::vector<std::thread> pool;
    for (int w = 0; w < workers; ++w) {
      pool.emplace_back([&] {
        for (int k = next++; k < settings.starts; k = next++) {
          try {
            solve_one(k);
          } catch (...) {
            std::lock_guard<std::mutex> lock(error_mutex);
            if (!error) error = std::current_exception();
            next = settings.starts;
          }
        }
      });
    }
    for (std::thread& t : pool) t.join();
    if (error) std::rethrow_exception(error);
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  long cost_evals = 0, grad_evals = 0;
  int iterations = 0;
  double wall_time_s = 0.0;
  const int first = settings.only_start.value_or(0);
  const int last = settings.only_start ? first + 1 : settings.starts;
  for (int k = first; k < last; ++k) {
    const CycleSolveSettings s = start_settings(k);
    ClosedCycleSolveResult& result = results[k];
    if (result.solve.status == SolverStatus::kInvalidOptions) {
      throw std::runtime_error("the solver rejected its options: " + result.solve.message);
    }
    const std::string kept =
        s.warm_start ? keep_guess_if_better(run, *ocp, *s.warm_start, s.warm_start_origin, result)
                     : "";
    const SolverResult& r = result.solve;
    run.starts.push_back({s.seed, s.warm_start ? s.warm_start_label : to_string(s.guess),
                          to_string(r.status), is_usable(r.status) && result.cycle.feasible,
                          result.cycle.altitude_gain_m, result.cycle.max_closure_ratio,
                          r.wall_time_s, stopped_by_cap(result, s)});
    cost_evals += r.cost_evals;
    grad_evals += r.grad_evals;
    iterations += r.iterations;
    wall_time_s += r.wall_time_s;
    if (k == first || better_start(result, run.result)) {
      run.result = std::move(result);
      run.best_start = k - first;
      run.kept_guess = kept;
    }
  }
  if (workers > 1) wall_time_s = elapsed_s;
  run.result.solve.cost_evals = cost_evals;
  run.result.solve.grad_evals = grad_evals;
  run.result.solve.iterations = iterations;
  run.result.solve.wall_time_s = wall_time_s;
  const SingleShooting exact_ss(with_wind_smoothing(*ocp, 0.0), run.problem.controls,
                                run.problem.steps);
  run.trajectory = exact_ss.simulate(run.result.solve.solution);
  return run;
}

void check_cycle_solve_settings(const CycleSolveSettings& s) {
  if (!is_cycle_solver_name(s.solver)) {
    throw std::invalid_argument(fmt::format("solver: unknown name '{}'", s.solver));
  }
  internal::require(s.starts >= 1, "starts", ">= 1", s.starts);
  internal::require(s.threads >= 0, "threads", ">= 0 (0 = all cores)", s.threads);
  internal::require(!std::isnan(s.max_time_s) && s.max_time_s > 0.0, "max_time_s",
                    "a number of seconds > 0", s.max_time_s);
  if (s.hops) internal::require(*s.hops >= 0, "hops", ">= 0", *s.hops);
  internal::require(s.hop_size > 0.0 && s.hop_size <= 1.0, "hop_size", "in (0, 1]", s.hop_size);
  internal::require(s.hop_batch >= 1, "hop_batch", ">= 1", s.hop_batch);
  if (s.max_iterations) {
    internal::require(*s.max_iterations >= 1, "max_iterations", ">= 1", *s.max_iterations);
    if (!takes_basin_hops(s.solver)) {
      throw std::invalid_argument(fmt::format(
          "max_iterations applies to NLP solvers and compositions, not to '{}'", s.solver));
    }
  }
  if (s.only_start) {
    internal::require(*s.only_start >= 0 && *s.only_start < s.starts, "only_start",
                      "in [0, starts)", *s.only_start);
  }
  if (!s.further_warm_starts.empty()) {
    if (!s.warm_start) {
      throw std::invalid_argument("further_warm_starts need a warm_start (the first start's)");
    }
    if (s.further_warm_starts.size() >= static_cast<std::size_t>(s.starts)) {
      throw std::invalid_argument(
          fmt::format("starts must be > further_warm_starts.size() = {}, got {}",
                      s.further_warm_starts.size(), s.starts));
    }
  }
  const double stage1_smoothing_m = ClosedCycleNlpOptions{}.smoothing_m;
  if (const std::optional<double> bad = invalid_presmoothing_width(
          s.presmoothing_m.value_or(std::vector<double>{}), stage1_smoothing_m)) {
    throw std::invalid_argument(fmt::format(
        "presmoothing_m must list finite widths in metres, strictly decreasing and > {}, got {}",
        stage1_smoothing_m, *bad));
  }
  if (s.screening_starts) {
    internal::require(*s.screening_starts >= 0, "screening_starts", ">= 0", *s.screening_starts);
  }
  if (s.screening_steps) {
    internal::require(*s.screening_steps >= 0, "screening_steps", ">= 0", *s.screening_steps);
  }
  if (const char* field = box_solver_misapplied_setting(s)) {
    throw std::invalid_argument(
        fmt::format("{} applies to NLP solvers and compositions, not to '{}'", field, s.solver));
  }
  if (is_composition_budget(s.budget) && !parse_composed_solver(s.solver)) {
    throw std::invalid_argument(
        fmt::format("budget {} applies to compositions (global+local, e.g. hybrid+sqp), not to '{}'",
                    to_string(s.budget), s.solver));
  }
  if (screening_starts(s) > 0 && presmoothing(s).empty()) {
    throw std::invalid_argument(
        "a screened start needs a smoothing continuation (presmoothing_m): the screening solves "
        "run on its first width");
  }
}

const char* box_solver_misapplied_setting(const CycleSolveSettings& s) {
  if (takes_basin_hops(s.solver)) return nullptr;
  return s.hops.value_or(0) > 0  ? "hops"
         : s.hop_batch > 1       ? "hop_batch"
         : !s.presmoothing_m.value_or(std::vector<double>{}).empty() ? "presmoothing_m"
         : s.screening_starts.value_or(0) > 0                        ? "screening_starts"
                                                                     : nullptr;
}

std::vector<std::string> cycle_solver_names() {
  std::vector<std::string> names = closed_cycle_method_names();
  for (const std::string& n : backends::solver_names()) {
    if (backends::is_nlp_solver(n)) names.push_back(n);
  }
  return names;
}

bool is_cycle_solver_name(const std::string& name) {
  const auto names = cycle_solver_names();
  return std::find(names.begin(), names.end(), name) != names.end() ||
         parse_composed_solver(name).has_value();
}

bool takes_basin_hops(const std::string& solver) {
  return backends::is_nlp_solver(solver) || parse_composed_solver(solver).has_value();
}


}  // namespace updraft
