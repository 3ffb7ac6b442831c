#include "solve_common.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "command.hpp"
#include "common_flags.hpp"
#include "input_files.hpp"
#include "progress.hpp"
#include "trajectory_output.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/core/stop_request.hpp"
#include "updraft/cycles/closed_cycle_nlp.hpp"
#include "updraft/cycles/composition.hpp"
#include "updraft/problems/closed_cycle.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/studies/trajectory_library.hpp"

namespace updraft::cli {

namespace {

std::string joined(const std::vector<std::string>& items) {
  std::string s;
  for (const std::string& i : items) s += (s.empty() ? "" : ", ") + i;
  return s;
}

}  // namespace

void check_solver_name(const std::string& name, const std::string& what) {
  if (is_cycle_solver_name(name)) return;
  const auto names = cycle_solver_names();
  throw UsageError(fmt::format(
      "{}: unknown solver '{}' (expected one of {}, or a composition "
      "<pso|ds|ds-lbfgs|hybrid|hybrid-lbfgs>+<ipopt|sqp|nlopt:algorithm> such as hybrid+sqp)",
      what, name, joined(names)));
}

std::uint64_t parse_seed(const std::string& text, const std::string& what) {
  std::uint64_t value = 0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  const bool digits = !text.empty() && std::all_of(text.begin(), text.end(),
                                                   [](char c) { return c >= '0' && c <= '9'; });
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (!digits || ec == std::errc::result_out_of_range || ec != std::errc() || ptr != last) {
    const char* why = !digits ? "a non-negative decimal integer"
                              : "a non-negative integer below 2^64 = 18446744073709551616";
    throw UsageError(fmt::format("{} must be {}, got '{}'", what, why, text));
  }
  return value;
}

CycleGuessKind parse_guess(const std::string& text, const std::string& what) {
  try {
    return parse_cycle_guess_kind(text);
  } catch (const std::invalid_argument&) {
    throw UsageError(fmt::format("{} must be default, random or manoeuvre, got '{}'", what, text));
  }
}

bool is_library_guess(const std::string& guess) {
  return guess.rfind(kLibraryGuessPrefix, 0) == 0;
}

std::string guess_label(const SolveSettings& settings) {
  return settings.guess_file.empty() ? to_string(settings.guess) : settings.guess_file;
}

std::string read_guess_text(const std::string& path) {
  auto fail = [&path](const std::string& why) {
    return UsageError(fmt::format("--guess {}: {}", path, why));
  };
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw fail(std::filesystem::exists(path, ec)
                   ? "not a regular file"
                   : "no such file (expected default, random, manoeuvre or "
                     "the result.json of an earlier solve)");
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw fail("cannot be read (" + ec.message() + ")");
  if (size > kMaxInputFileBytes) {
    throw fail(fmt::format("too large ({} bytes; at most {} MiB)", size, kMaxInputFileBytes >> 20));
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in || in.bad()) throw fail("cannot be read");
  return text.str();
}

Vector read_guess_file(const std::string& path, const ScenarioProblem& problem) {
  return parse_guess_json(read_guess_text(path), path, problem);
}

SolveBudget parse_budget(const std::string& text, const std::string& what) {
  if (text == "default") return SolveBudget::kDefault;
  if (text == "thorough") return SolveBudget::kThorough;
  if (text == "small") return SolveBudget::kSmall;
  if (text == "fast") return SolveBudget::kFast;
  if (text == "screened") return SolveBudget::kScreened;
  throw UsageError(
      fmt::format("{} must be default, thorough, small, fast or screened, got '{}'", what, text));
}

void check_settings(const SolveSettings& s) {
  if (s.starts < 1) throw UsageError(fmt::format("--starts must be >= 1, got {}", s.starts));
  check_core_count("--threads", s.threads);
  if (std::isnan(s.max_time_s) || s.max_time_s <= 0.0 ||
      (std::isinf(s.max_time_s) && s.max_time_s < 0.0)) {
    throw UsageError(
        fmt::format("--max-time must be a number of seconds > 0, got {}", s.max_time_s));
  }
  if (s.hops && *s.hops < 0) throw UsageError(fmt::format("--hops must be >= 0, got {}", *s.hops));
  if (!(s.hop_size > 0.0 && s.hop_size <= 1.0)) {
    throw UsageError(fmt::format("--hop-size must be in (0, 1], got {}", s.hop_size));
  }
  if (s.hop_batch < 1) {
    throw UsageError(fmt::format("--hop-batch must be >= 1, got {}", s.hop_batch));
  }
  const double stage1_smoothing_m = ClosedCycleNlpOptions{}.smoothing_m;
  if (const std::optional<double> bad = invalid_presmoothing_width(
          s.presmoothing_m.value_or(std::vector<double>{}), stage1_smoothing_m)) {
    throw UsageError(fmt::format(
        "--presmooth must list finite widths in metres, strictly decreasing and > {}, got {}",
        stage1_smoothing_m, *bad));
  }
  if (s.screening_starts && *s.screening_starts < 0) {
    throw UsageError(fmt::format("--screen must be >= 0, got {}", *s.screening_starts));
  }
  if (s.screening_steps && *s.screening_steps < 0) {
    throw UsageError(fmt::format("--screen-steps must be >= 0 (0 = the scenario's), got {}",
                                 *s.screening_steps));
  }
}

void SharedSolveFlags::add_to(CLI::App& cmd, const std::string& starts_help) {
  cmd.add_option("--guess", guess,
                 "Starting point: default (the scenario's), random, manoeuvre (a random weave or "
                 "circle), an earlier solve's result.json (collocation: also a trajectory.csv), "
                 "or library:DIR (a library's nearest cases)")
      ->type_name("KIND|FILE|library:DIR");
  cmd.add_option("--starts", starts, starts_help)->type_name("N");
  add_threads_flag(cmd, threads,
                   "Threads of one solve, or starts solved side by side (same result)");
  budget_option = cmd.add_option("--budget", budget,
                                 "default, thorough, small, fast or screened (default: screened "
                                 "for compositions such as hybrid+sqp, else default)")
                      ->type_name("NAME");
  max_time_option =
      cmd.add_option("--max-time", max_time_s, "Time limit of each start in s (default: none)")
          ->type_name("S");
  hops_option = cmd.add_option("--hops", hops,
                               fmt::format("Basin hops without improvement before stopping, 0 = "
                                           "off (default: {} for compositions outside the small "
                                           "and screened budgets, else 0)",
                                           kCompositionHops))
                    ->type_name("N");
  cmd.add_option("--hop-size", hop_size,
                 "Basin-hop step as a fraction of each variable's range (default 0.01)")
      ->type_name("F");
  presmooth_option = cmd.add_option("--presmooth", presmooth,
                                    "Wind-smoothing widths in m solved in turn first, e.g. 3,1, "
                                    "or none (default: the budget's)")
                         ->type_name("W1,...");
  screen_option = cmd.add_option("--screen", screen,
                                 "Random manoeuvres tried on the first smoothing width before "
                                 "the local solve (default: the budget's)")
                      ->type_name("N");
  screen_steps_option = cmd.add_option("--screen-steps", screen_steps,
                                       "RK4 steps of the --screen solves (default: the scenario's)")
                            ->type_name("N");
  cmd.add_option("--hop-batch", hop_batch,
                 "Basin-hop candidates per round, solved side by side with --threads (default 1)")
      ->type_name("N");
  add_backend_option_flag(cmd, backend_options);
}

SolveSettings SharedSolveFlags::settings(bool composition) const {
  SolveSettings s;
  if (guess == "default" || guess == "random" || guess == "manoeuvre") {
    s.guess = parse_guess(guess, "--guess");
  } else if (guess.empty()) {
    throw UsageError("--guess must be default, random, manoeuvre or a result.json file, got ''");
  } else {
    s.guess_file = guess;  // read and checked against the problem by run_solve
  }
  const bool budget_given = budget_option != nullptr && budget_option->count() > 0;
  s.budget = budget_given  ? parse_budget(budget, "--budget")
             : composition ? SolveBudget::kScreened
                           : SolveBudget::kDefault;
  s.backend_options = parse_backend_option_flags(backend_options);
  s.threads = threads;
  s.starts = starts;
  s.max_time_s = max_time_s;
  if (max_time_option != nullptr && max_time_option->count() > 0 &&
      !(std::isfinite(max_time_s) && max_time_s > 0.0)) {
    throw UsageError(
        fmt::format("--max-time must be a finite number of seconds > 0, got {}", max_time_s));
  }
  if (hops_option != nullptr && hops_option->count() > 0) s.hops = hops;
  s.hop_size = hop_size;
  s.hop_batch = hop_batch;
  if (screen_option != nullptr && screen_option->count() > 0) s.screening_starts = screen;
  if (screen_steps_option != nullptr && screen_steps_option->count() > 0)
    s.screening_steps = screen_steps;
  if (presmooth_option != nullptr && presmooth_option->count() > 0 && presmooth.empty()) {
    throw UsageError("--presmooth must be comma-separated widths in metres or none, got ''");
  }
  if (presmooth == "none") {
    s.presmoothing_m = std::vector<double>{};
  } else if (!presmooth.empty()) {
    s.presmoothing_m = std::vector<double>{};
    for (const std::string& item : split_list(presmooth, "--presmooth")) {
      char* end = nullptr;
      const double w = std::strtod(item.c_str(), &end);
      if (end != item.c_str() + item.size()) {
        throw UsageError(fmt::format("--presmooth must list numbers (m), got '{}'", item));
      }
      s.presmoothing_m->push_back(w);
    }
  }
  check_settings(s);
  return s;
}

std::vector<std::string> split_list(const std::string& text, const std::string& what) {
  std::vector<std::string> items;
  std::size_t begin = 0;
  while (true) {
    const std::size_t end = text.find(',', begin);
    std::string item =
        text.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    if (item.empty()) {
      throw UsageError(fmt::format(
          "{} must be a comma-separated list without empty items, got '{}'", what, text));
    }
    if (std::find(items.begin(), items.end(), item) != items.end()) {
      throw UsageError(fmt::format("{} lists '{}' twice", what, item));
    }
    items.push_back(std::move(item));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  return items;
}

namespace {

// The progress lines of a solve's starts (one at a time, or side by side).
class ProgressLines : public CycleSolveObserver {
 public:
  explicit ProgressLines(std::string label) : label_(std::move(label)) {}

  ProgressCallback start_began(int start, int starts) override {
    const std::string label =
        starts > 1 ? fmt::format("{} start {}/{}", label_, start + 1, starts) : label_;
    auto line = std::make_shared<ProgressLine>(label);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      lines_[start] = line;
    }
    return [line](const IterationRecord& r) {
      line->record(r);
      print_iteration(r);
      return !stop_requested();  // SIGINT / SIGTERM: the solver stops with the best so far
    };
  }

  void start_ended(int start) override {
    std::shared_ptr<ProgressLine> line;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      line = std::move(lines_[start]);
      lines_.erase(start);
    }
    if (line) line->stop();
  }

 private:
  std::string label_;
  std::mutex mutex_;
  std::map<int, std::shared_ptr<ProgressLine>> lines_;
};

// The warm start of a --guess library:DIR: loads the library, picks the candidate
// (studies::library_warm_start), sets it as `s`'s warm start and returns its record.
nlohmann::ordered_json library_warm_start_json(const Scenario& scenario,
                                               const SolveSettings& settings,
                                               CycleSolveSettings& s) {
  const std::string dir = settings.guess_file.substr(std::string(kLibraryGuessPrefix).size());
  if (dir.empty()) {
    throw UsageError("--guess library:DIR needs the folder of a trajectory library, got 'library:'");
  }
  if (settings.library_neighbours < 1) {
    throw UsageError(
        fmt::format("--neighbours must be >= 1, got {}", settings.library_neighbours));
  }
  check_library_starts(settings);
  studies::TrajectoryLibrary library;
  studies::LibraryWarmStart ws;
  try {
    library = studies::load_library(dir);
    studies::LibraryWarmStartOptions options;
    options.neighbours = settings.library_neighbours;
    ws = studies::library_warm_start(library, scenario, options);
  } catch (const studies::LibraryError& e) {
    throw UsageError(fmt::format("--guess {}: {}", settings.guess_file, e.what()));
  }
  // The first starts from the best-ranked distinct candidates (fewer when fewer are distinct:
  // the starts after them are random).
  const std::size_t used =
      std::min(static_cast<std::size_t>(settings.library_starts), ws.ranking.size());
  nlohmann::ordered_json started = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < used; ++k) {
    const studies::LibraryCandidate& c = ws.candidates[ws.ranking[k]];
    CycleSolveSettings::WarmStart w{c.guess, fmt::format("{} ({})", settings.guess_file, c.name),
                                    "library " + c.name};
    if (k == 0) {
      s.warm_start = std::move(w.guess);
      s.warm_start_label = std::move(w.label);
      s.warm_start_origin = std::move(w.origin);
    } else {
      s.further_warm_starts.push_back(std::move(w));
    }
    started.push_back(c.name);
  }
  const studies::LibraryCandidate& won = ws.candidates[ws.chosen];
  nlohmann::ordered_json j;
  j["library"] = library.dir;
  j["base"] = library.base;
  j["solver"] = library.solver;
  nlohmann::ordered_json query = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < library.parameter_names.size(); ++i) {
    query[library.parameter_names[i]] = ws.query[i];
  }
  j["query"] = std::move(query);
  j["scales"] = library.scales;
  j["weights_by"] = "inverse distance squared";
  nlohmann::ordered_json cases = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < ws.neighbours.size(); ++i) {
    const studies::LibraryCase& c = library.cases[ws.neighbours[i].index];
    nlohmann::ordered_json params = nlohmann::ordered_json::object();
    for (std::size_t k = 0; k < library.parameter_names.size(); ++k) {
      params[library.parameter_names[k]] = c.parameters[k];
    }
    cases.push_back({{"case", c.id},
                     {"parameters", std::move(params)},
                     {"distance", ws.neighbours[i].distance},
                     {"weight", ws.weights[i]},
                     {"gain_m", c.gain_m},
                     {"tf_s", c.tf_s}});
  }
  j["cases"] = std::move(cases);
  j["resampled"] = ws.resampled;
  nlohmann::ordered_json candidates = nlohmann::ordered_json::array();
  for (const studies::LibraryCandidate& c : ws.candidates) {
    candidates.push_back({{"name", c.name},
                          {"feasible", c.analysis.feasible},
                          {"altitude_gain_m", number_or_null(c.analysis.altitude_gain_m)},
                          {"tf_s", number_or_null(c.analysis.tf_s)},
                          {"max_closure_ratio", number_or_null(c.analysis.max_closure_ratio)},
                          {"bounds_held", c.analysis.bounds_held}});
  }
  j["candidates"] = std::move(candidates);
  j["best_evaluated"] = won.name;
  j["library_starts"] = settings.library_starts;
  j["started"] = std::move(started);
  j["chosen"] = won.name;  // the first start's; set_library_winner names the kept start's
  return j;
}

// "chosen" of the library guess record: the candidate the kept start (absolute index `start`)
// began from, null for a random start after the library's.
void set_library_winner(nlohmann::ordered_json& library_guess, int start) {
  const nlohmann::ordered_json& started = library_guess["started"];
  library_guess["chosen"] = start >= 0 && static_cast<std::size_t>(start) < started.size()
                                ? started[start]
                                : nlohmann::ordered_json();
}

}  // namespace

void check_library_starts(const SolveSettings& settings) {
  if (settings.library_starts == 1) return;
  if (!is_library_guess(settings.guess_file)) {
    throw UsageError("--library-starts applies to --guess library:DIR");
  }
  if (settings.library_starts < 1 || settings.library_starts > settings.library_neighbours + 1) {
    throw UsageError(fmt::format(
        "--library-starts must be in [1, --neighbours + 1 = {}] (the nearest cases and their "
        "blend), got {}",
        settings.library_neighbours + 1, settings.library_starts));
  }
  if (settings.starts < settings.library_starts) {
    throw UsageError(fmt::format("--starts {} is fewer than --library-starts {}", settings.starts,
                                 settings.library_starts));
  }
}

CycleSolveSettings checked_solve_settings(const Scenario& scenario, const SolveSettings& settings,
                                          nlohmann::ordered_json* library_guess_out) {
  if (scenario.kind != ScenarioKind::kClosedCycle) {
    throw UsageError(fmt::format(
        "{}: scenario '{}' is a {} problem; solve and bench take closed-cycle scenarios (S1, S2)",
        scenario.source, scenario.id, to_string(scenario.kind)));
  }
  if (const char* field = box_solver_misapplied_setting(settings)) {  // a box solver
    const std::string f = field;
    const char* flag = f == "hops"             ? "--hops"
                       : f == "hop_batch"      ? "--hop-batch"
                       : f == "presmoothing_m" ? "--presmooth"
                                               : "--screen";
    throw UsageError(fmt::format("{} applies to NLP solvers and compositions, not to '{}'", flag,
                                 settings.solver));
  }
  if (is_composition_budget(settings.budget) && !parse_composed_solver(settings.solver)) {
    throw UsageError(fmt::format(
        "--budget {} applies to compositions (global+local, e.g. hybrid+sqp), but --solver has "
        "'{}'",
        to_string(settings.budget), settings.solver));
  }
  if (screening_starts(settings) > 0 && presmoothing(settings).empty()) {
    const std::string what =
        settings.screening_starts
            ? fmt::format("--screen {}", *settings.screening_starts)
            : fmt::format("--budget {}'s screened start", to_string(settings.budget));
    throw UsageError(fmt::format(
        "{} needs a smoothing continuation (--presmooth W1,...): the screening solves run on "
        "its first width",
        what));
  }
  CycleSolveSettings s = settings;
  nlohmann::ordered_json library_guess;
  if (is_library_guess(settings.guess_file)) {
    library_guess = library_warm_start_json(scenario, settings, s);
  } else if (!settings.guess_file.empty()) {
    s.warm_start = read_guess_file(settings.guess_file, build_problem(scenario));
    s.warm_start_label = settings.guess_file;
    s.warm_start_origin = "--guess";
  }
  try {
    check_cycle_solve_settings(s);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (library_guess_out) *library_guess_out = std::move(library_guess);
  return s;
}

SolveRun run_solve(const Scenario& scenario, const SolveSettings& settings,
                   const std::string& label) {
  SolveRun run;
  const CycleSolveSettings s = checked_solve_settings(scenario, settings, &run.library_guess);
  ProgressLines progress(label);
  try {
    static_cast<CycleSolveRun&>(run) = solve_scenario_cycle(scenario, s, &progress);
  } catch (const ScenarioError&) {
    throw;
  } catch (const std::runtime_error& e) {  // the solver rejected its options
    throw NumericalError(e.what());
  }
  if (!run.library_guess.is_null()) {
    set_library_winner(run.library_guess, s.only_start.value_or(0) + run.best_start);
  }
  return run;
}


nlohmann::ordered_json closure_json(const std::array<double, 5>& c) {
  return {{"x_m", number_or_null(c[0])},
          {"y_m", number_or_null(c[1])},
          {"V_mps", number_or_null(c[2])},
          {"gamma_rad", number_or_null(c[3])},
          {"psi_rad", number_or_null(c[4])}};
}

void add_cycle_verdict_json(const CycleAnalysis& c, nlohmann::ordered_json& j) {
  j["altitude_gain_m"] = number_or_null(c.altitude_gain_m);
  j["tf_s"] = number_or_null(c.tf_s);
  j["climb_rate_mps"] = number_or_null(c.climb_rate_mps);
  j["closure"] = closure_json(c.closure);
  j["max_closure_ratio"] = number_or_null(c.max_closure_ratio);
  j["min_airspeed_mps"] = number_or_null(c.min_airspeed_mps);
  j["max_airspeed_mps"] = number_or_null(c.max_airspeed_mps);
  j["bounds_held"] = c.bounds_held;
  j["bound_violations"] = {{"phi_rad", number_or_null(c.bound_violations.phi_rad)},
                           {"phi_rate_rad_s", number_or_null(c.bound_violations.phi_rate_rad_s)},
                           {"CL", number_or_null(c.bound_violations.cl)},
                           {"CL_rate_per_s", number_or_null(c.bound_violations.cl_rate_per_s)},
                           {"V_mps", number_or_null(c.bound_violations.airspeed_mps)}};
  j["control_extremes"] = {{"max_abs_phi_rad", number_or_null(c.max_abs_phi_rad)},
                           {"max_abs_phi_rate_rad_s", number_or_null(c.max_abs_phi_rate_rad_s)},
                           {"min_CL", number_or_null(c.min_cl)},
                           {"max_CL", number_or_null(c.max_cl)},
                           {"max_abs_CL_rate_per_s", number_or_null(c.max_abs_cl_rate_per_s)}};
}

void add_run_identity_json(const Scenario& scenario, const SolveSettings& settings,
                           nlohmann::ordered_json& j) {
  j["scenario"] = scenario.id;
  j["source"] = scenario.source;
  j["solver"] = settings.solver;
  j["seed"] = settings.seed;
  j["guess"] = guess_label(settings);
}

void add_solve_outcome_json(const SolverResult& solve, const CycleAnalysis& cycle,
                            nlohmann::ordered_json& j) {
  j["status"] = to_string(solve.status);
  j["usable"] = is_usable(solve.status);
  j["feasible"] = cycle.feasible;
  j["violation"] = cycle.violation;
  j["message"] = solve.message;
  add_cycle_verdict_json(cycle, j);
}

void print_gain_and_closure(bool diverged, double gain_m, double tf_s, double climb_rate_mps,
                            const std::array<double, 5>& closure, double max_closure_ratio,
                            const std::string& gain_suffix) {
  if (diverged) return;
  fmt::print("  altitude gain {:.4f} m in tf = {:.4f} s ({:.4g} m/s){}\n", gain_m, tf_s,
             climb_rate_mps, gain_suffix);
  fmt::print(
      "  closure: x {:.3g} m, y {:.3g} m, V {:.3g} m/s, gamma {:.3g} rad, psi {:.3g} rad "
      "(max ratio {:.3g})\n",
      closure[0], closure[1], closure[2], closure[3], closure[4], max_closure_ratio);
}

nlohmann::ordered_json reintegrated_json(const CycleReintegration& re, const std::string& control) {
  nlohmann::ordered_json j;
  j["integrator"] = "Dormand-Prince 5(4), rtol = atol = 1e-10";
  if (!control.empty()) j["control"] = control;
  j["ok"] = re.ok;
  j["altitude_gain_m"] = number_or_null(re.altitude_gain_m);
  j["closure"] = closure_json(re.closure);
  j["max_closure_ratio"] = number_or_null(re.max_closure_ratio);
  j["closes"] = re.ok && re.max_closure_ratio <= 1.0;
  j["steps"] = re.steps;
  return j;
}

nlohmann::ordered_json result_json(const SolveRun& run, const SolveSettings& settings) {
  const SolverResult& r = run.result.solve;
  const CycleAnalysis& c = run.result.cycle;
  nlohmann::ordered_json j;
  add_run_identity_json(run.scenario, settings, j);
  j["budget"] = to_string(settings.budget);
  j["threads"] = settings.threads;
  add_solve_outcome_json(r, c, j);
  const auto* cycle_ocp = dynamic_cast<const ClosedCycleOcp*>(run.problem.ocp.get());
  if (cycle_ocp != nullptr && r.solution.size() > 0) {
    const CycleReintegration re =
        reintegrate_cycle(*cycle_ocp, run.problem.controls, run.problem.steps, r.solution);
    j["reintegrated"] = reintegrated_json(re, "");
  }
  j["objective"] = number_or_null(r.objective);
  j["iterations"] = r.iterations;
  j["cost_evals"] = r.cost_evals;
  j["grad_evals"] = r.grad_evals;
  j["wall_time_s"] = r.wall_time_s;
  j["steps"] = run.problem.steps;
  if (!run.transcription.empty()) j["transcription"] = run.transcription;
  if (const auto composed = parse_composed_solver(settings.solver)) {
    j["global_method"] = composition_global_method(composed->global);  // hybrid -> hybrid-lbfgs
  }
  j["starts"] = settings.starts;
  if (std::isfinite(settings.max_time_s)) j["max_time_s"] = settings.max_time_s;
  if (settings.max_iterations) j["max_iterations"] = *settings.max_iterations;
  if (takes_basin_hops(settings.solver)) {
    j["hops"] = basin_hops(settings);
    j["hop_size"] = settings.hop_size;
    j["hop_batch"] = settings.hop_batch;
    j["presmoothing_m"] = presmoothing(settings);
    j["screening_starts"] = screening_starts(settings);
    j["screening_steps"] = screening_steps(settings);
    j["screening_restoration"] = screening_restoration(settings);
    j["screening_max_iterations"] = screening_max_iterations(settings);
    j["screening_prune_iteration"] = screening_prune_iteration(settings);
    j["screening_prune_fraction"] = screening_prune_fraction(settings);
    j["warm_continuation"] = warm_continuation(settings);
  }
  j["best_start"] = run.best_start + 1;
  nlohmann::ordered_json starts = nlohmann::ordered_json::array();
  int stopped_by_cap = 0;
  for (const StartOutcome& o : run.starts) {
    starts.push_back({{"seed", o.seed},
                      {"guess", o.guess},
                      {"status", o.status},
                      {"feasible", o.feasible},
                      {"altitude_gain_m", number_or_null(o.altitude_gain_m)},
                      {"max_closure_ratio", number_or_null(o.max_closure_ratio)},
                      {"wall_time_s", o.wall_time_s},
                      {"stopped_by_cap", o.stopped_by_cap}});
    stopped_by_cap += o.stopped_by_cap ? 1 : 0;
  }
  j["start_outcomes"] = std::move(starts);
  j["starts_stopped_by_cap"] = stopped_by_cap;
  nlohmann::ordered_json stages = nlohmann::ordered_json::array();
  for (const CycleSolveStage& s : run.result.stages) {
    stages.push_back({{"name", s.name},
                      {"penalty_scale", number_or_null(s.penalty_scale)},
                      {"smoothing_m", number_or_null(s.smoothing_m)},
                      {"status", to_string(s.status)},
                      {"objective", number_or_null(s.objective)},
                      {"cost_evals", s.cost_evals},
                      {"grad_evals", s.grad_evals},
                      {"wall_time_s", s.wall_time_s}});
  }
  j["stages"] = std::move(stages);
  // History summary: one entry per phase (consecutive records of the same phase).
  nlohmann::ordered_json phases = nlohmann::ordered_json::array();
  const auto& h = r.history;
  for (std::size_t i = 0; i < h.size();) {
    std::size_t k = i;
    while (k + 1 < h.size() && h[k + 1].phase == h[i].phase) ++k;
    phases.push_back({{"phase", h[i].phase},
                      {"records", k - i + 1},
                      {"first_objective", number_or_null(h[i].objective)},
                      {"last_objective", number_or_null(h[k].objective)},
                      {"cost_evals", h[k].cost_evals},
                      {"grad_evals", h[k].grad_evals},
                      {"elapsed_s", h[k].elapsed_s}});
    i = k + 1;
  }
  j["history"] = {{"records", h.size()},
                  {"first_objective", number_or_null(h.empty() ? NAN : h.front().objective)},
                  {"last_objective", number_or_null(h.empty() ? NAN : h.back().objective)},
                  {"phases", std::move(phases)}};
  if (!run.library_guess.is_null()) j["library_guess"] = run.library_guess;
  j["iteration_log"] = iterations_json(h);
  const Vector& v = r.solution;
  j["solution"] = std::vector<double>(v.data(), v.data() + v.size());
  return j;
}

}  // namespace updraft::cli
