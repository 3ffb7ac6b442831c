#include "bench_summary.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "solve_common.hpp"

namespace updraft::cli {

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
    {"S1", 19.6468, "docs/best_cycles.md"},
    {"S2", 30.6359, "docs/best_cycles.md"},
};

std::string num(double v, int decimals) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, decimals) : std::string("-");
}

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

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

BenchSummary summarize(const BenchConfig& config, const std::vector<BenchRun>& runs) {
  BenchSummary out;
  for (const std::string& scenario : config.scenarios) {
    BenchScenarioBest best;
    best.scenario = scenario;
    for (const BenchRun& r : runs) {
      if (r.scenario != scenario || !r.feasible) continue;
      if (!best.found || r.altitude_gain_m > best.gain_m) {
        best = {scenario, true, r.altitude_gain_m, r.solver, r.seed, 0.0, {}};
      }
    }
    best.best_known_m = kNaN;
    if (const auto known = known_optimum(scenario)) {
      best.best_known_m = known->gain_m;
      best.best_known_source = known->source;
    }
    if (best.found && !(best.gain_m <= best.best_known_m)) {
      best.best_known_m = best.gain_m;
      best.best_known_source = fmt::format("this run ({}, seed {})", best.solver, best.seed);
    }
    out.best.push_back(best);
    const std::size_t first_stat = out.stats.size();
    for (const std::string& solver : config.solvers) {
      BenchStats s;
      s.scenario = scenario;
      s.solver = solver;
      std::vector<double> times, gains, costs, grads;
      for (const BenchRun& r : runs) {
        if (r.scenario != scenario || r.solver != solver) continue;
        ++s.runs;
        s.usable += r.usable ? 1 : 0;
        times.push_back(r.wall_time_s);
        costs.push_back(static_cast<double>(r.cost_evals));
        grads.push_back(static_cast<double>(r.grad_evals));
        if (r.feasible) {
          ++s.feasible;
          gains.push_back(r.altitude_gain_m);
        }
      }
      s.success_rate = s.runs > 0 ? static_cast<double>(s.feasible) / s.runs : kNaN;
      s.time_median_s = median(times);
      s.time_min_s = times.empty() ? kNaN : *std::min_element(times.begin(), times.end());
      s.time_max_s = times.empty() ? kNaN : *std::max_element(times.begin(), times.end());
      s.gain_median_m = median(gains);
      s.gain_best_m = gains.empty() ? kNaN : *std::max_element(gains.begin(), gains.end());
      s.cost_evals_median = median(costs);
      s.grad_evals_median = median(grads);
      const double known = best.best_known_m;
      const bool gap = std::isfinite(known) && known != 0.0 && !gains.empty();
      s.gap_to_best_pct = gap ? (known - s.gain_best_m) / std::abs(known) * 100.0 : kNaN;
      s.gap_median_pct = gap ? (known - s.gain_median_m) / std::abs(known) * 100.0 : kNaN;
      s.time_ratio_to_ipopt = kNaN;
      out.stats.push_back(s);
    }
    for (std::size_t i = first_stat; i < out.stats.size(); ++i) {
      if (out.stats[i].solver != "ipopt") continue;
      const double ipopt_time = out.stats[i].time_median_s;
      for (std::size_t k = first_stat; k < out.stats.size(); ++k) {
        out.stats[k].time_ratio_to_ipopt = out.stats[k].time_median_s / ipopt_time;
      }
    }
  }
  return out;
}

nlohmann::ordered_json bench_json(const BenchConfig& config, const std::vector<BenchRun>& runs,
                                  const BenchSummary& summary) {
  nlohmann::ordered_json j;
  j["config"] = {{"scenarios", config.scenarios},
                 {"solvers", config.solvers},
                 {"seeds", config.seeds},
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
                 {"composition_screening_restoration", config.composition_screening_restoration}};
  nlohmann::ordered_json rs = nlohmann::ordered_json::array();
  for (const BenchRun& r : runs) {
    rs.push_back({{"scenario", r.scenario},
                  {"solver", r.solver},
                  {"seed", r.seed},
                  {"status", r.status},
                  {"usable", r.usable},
                  {"feasible", r.feasible},
                  {"altitude_gain_m", number_or_null(r.altitude_gain_m)},
                  {"tf_s", number_or_null(r.tf_s)},
                  {"max_closure_ratio", number_or_null(r.max_closure_ratio)},
                  {"wall_time_s", r.wall_time_s},
                  {"cost_evals", r.cost_evals},
                  {"grad_evals", r.grad_evals},
                  {"iterations", r.iterations}});
  }
  j["runs"] = std::move(rs);
  nlohmann::ordered_json ss = nlohmann::ordered_json::array();
  for (const BenchStats& s : summary.stats) {
    nlohmann::ordered_json e = {{"scenario", s.scenario},
                                {"solver", s.solver},
                                {"runs", s.runs},
                                {"usable", s.usable},
                                {"feasible", s.feasible},
                                {"success_rate", number_or_null(s.success_rate)},
                                {"time_median_s", number_or_null(s.time_median_s)},
                                {"time_min_s", number_or_null(s.time_min_s)},
                                {"time_max_s", number_or_null(s.time_max_s)},
                                {"gain_median_m", number_or_null(s.gain_median_m)},
                                {"gain_best_m", number_or_null(s.gain_best_m)},
                                {"gap_to_best_pct", number_or_null(s.gap_to_best_pct)},
                                {"gap_median_pct", number_or_null(s.gap_median_pct)},
                                {"time_ratio_to_ipopt", number_or_null(s.time_ratio_to_ipopt)},
                                {"cost_evals_median", number_or_null(s.cost_evals_median)},
                                {"grad_evals_median", number_or_null(s.grad_evals_median)}};
    const SeedCounterpart c = seed_counterpart(s.solver);
    e["seed_method"] =
        c.method.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(c.method);
    e["seed_faithful"] = c.faithful;
    const auto f = seed_figure(s.scenario, s.solver);
    e["seed_paper"] = f ? nlohmann::ordered_json{{"method", f->method},
                                                 {"table", f->table},
                                                 {"time_s", number_or_null(f->time_s)},
                                                 {"altitude_gain_m", number_or_null(f->gain_m)},
                                                 {"failed", f->failed}}
                        : nlohmann::ordered_json(nullptr);
    ss.push_back(std::move(e));
  }
  j["summary"] = std::move(ss);
  nlohmann::ordered_json bs = nlohmann::ordered_json::array();
  for (const BenchScenarioBest& b : summary.best) {
    bs.push_back(
        {{"scenario", b.scenario},
         {"found", b.found},
         {"altitude_gain_m", b.found ? number_or_null(b.gain_m) : nlohmann::ordered_json(nullptr)},
         {"solver", b.found ? nlohmann::ordered_json(b.solver) : nullptr},
         {"seed", b.found ? nlohmann::ordered_json(b.seed) : nullptr},
         {"best_known_m", number_or_null(b.best_known_m)},
         {"best_known_source", b.best_known_source}});
  }
  j["best_feasible"] = std::move(bs);
  return j;
}

std::string bench_csv(const std::vector<BenchRun>& runs) {
  std::string s =
      "scenario,solver,seed,status,usable,feasible,altitude_gain_m,tf_s,max_closure_ratio,"
      "wall_time_s,cost_evals,grad_evals,iterations\n";
  for (const BenchRun& r : runs) {
    s += fmt::format("{},{},{},{},{},{},{:.17g},{:.17g},{:.17g},{:.17g},{},{},{}\n", r.scenario,
                     r.solver, r.seed, r.status, r.usable ? 1 : 0, r.feasible ? 1 : 0,
                     r.altitude_gain_m, r.tf_s, r.max_closure_ratio, r.wall_time_s, r.cost_evals,
                     r.grad_evals, r.iterations);
  }
  return s;
}

namespace {

// The bench.md header's note on the screened start ("" without one): the compositions' (--budget
// screened) if they take one, else the one of --screen.
std::string screening_note(const BenchConfig& c) {
  const bool compositions = c.composition_screening_starts > 0;
  const int starts = compositions ? c.composition_screening_starts : c.screening_starts;
  const int steps = compositions ? c.composition_screening_steps : c.screening_steps;
  const bool restoration = !compositions || c.composition_screening_restoration;
  if (starts <= 0) return "";
  return fmt::format(
      "; screened start{}: {} random manoeuvres besides the start, each solved on the first "
      "smoothing width on {} RK4 steps{}",
      compositions ? " (compositions)" : "", starts,
      steps > 0 ? std::to_string(steps) : std::string("the scenario's"),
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

// The "Seed paper vs this run" table of one scenario: the seed-faithful methods first, then the
// project's, each next to the seed figure of its counterpart (seed_counterpart).
std::string seed_comparison(const std::string& scenario, const BenchSummary& summary) {
  std::string s = fmt::format(
      "\n### {}: seed paper vs this run\n\n"
      "| method | reproduces | seed paper | success | gain median m | gain best m | "
      "gain median - seed m | time median s | time / seed |\n"
      "|---|---|---|---:|---:|---:|---:|---:|---:|\n",
      scenario);
  for (const bool faithful : {true, false}) {
    for (const BenchStats& st : summary.stats) {
      if (st.scenario != scenario || seed_counterpart(st.solver).faithful != faithful) continue;
      const auto f = seed_figure(scenario, st.solver);
      const bool figure = f && !f->failed;
      s += fmt::format("| {} | {} | {} | {}/{} | {} | {} | {} | {} | {} |\n", st.solver,
                       reproduces_text(st.solver),
                       f ? fmt::format("{} ({})", seed_text(scenario, st.solver), f->table)
                         : seed_text(scenario, st.solver),
                       st.feasible, st.runs, num(st.gain_median_m, 3), num(st.gain_best_m, 3),
                       figure ? num(st.gain_median_m - f->gain_m, 2) : std::string("-"),
                       num(st.time_median_s, 2),
                       figure ? num(st.time_median_s / f->time_s, 3) : std::string("-"));
    }
  }
  return s;
}

}  // namespace

std::string bench_markdown(const BenchConfig& config, const BenchSummary& summary) {
  std::string s = "# updraft bench\n\n";
  std::string scen, solv;
  for (const auto& x : config.scenarios) scen += (scen.empty() ? "" : ", ") + x;
  for (const auto& x : config.solvers) solv += (solv.empty() ? "" : ", ") + x;
  s += fmt::format(
      "Scenarios {}; solvers {}; seeds 1..{}; {} guess; {} budget; {} thread(s); {} start(s) "
      "per run{}. Runs are sequential in one process. Times are wall-clock seconds of the whole "
      "solve pipeline (all starts); gains (m) are over feasible runs only (exact model, "
      "MODELS.md section 4 tolerances); success = feasible fraction; gaps are to the best known "
      "optimum; time ratio = median time / Ipopt's median time in this run. Seed paper: Tables "
      "2-9 (S1) and 2-12 (S2) of paper 2, on other hardware (2006) and with other budgets; "
      "pso, ds and hybrid are the seed's methods as it describes them (Tables 2-4, 2-5, 2-6 with "
      "the parameters of Tables 2-10 and 2-13), ds-lbfgs, hybrid-lbfgs and the compositions "
      "(global+local, whose global phase is the -lbfgs variant) the project's; each is set "
      "beside the seed figure of the method it reproduces or builds on (HS, DS, PSO).\n",
      scen, solv, config.seeds, config.guess,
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
  for (const BenchScenarioBest& b : summary.best) {
    s += fmt::format("\n## {}\n\n", b.scenario);
    if (b.found) {
      s += fmt::format("Best feasible altitude gain in this run: {} m ({}, seed {}).\n\n",
                       num(b.gain_m, 3), b.solver, b.seed);
    } else {
      s += "No feasible run in this bench.\n\n";
    }
    if (std::isfinite(b.best_known_m)) {
      s += fmt::format("Best known optimum: {} m ({}).\n\n", num(b.best_known_m, 3),
                       b.best_known_source);
    }
    s += "| method | runs | success | time median s | time min..max s | time / ipopt | "
         "gain median m | gain best m | gap median % | gap best % | cost evals median | "
         "grad evals median | seed paper |\n";
    s += "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n";
    for (const BenchStats& st : summary.stats) {
      if (st.scenario != b.scenario) continue;
      s += fmt::format(
          "| {} | {} | {}/{} ({}%) | {} | {}..{} | {} | {} | {} | {} | {} | {} | {} | "
          "{} |\n",
          st.solver, st.runs, st.feasible, st.runs, num(100.0 * st.success_rate, 0),
          num(st.time_median_s, 2), num(st.time_min_s, 2), num(st.time_max_s, 2),
          num(st.time_ratio_to_ipopt, 3), num(st.gain_median_m, 3), num(st.gain_best_m, 3),
          num(st.gap_median_pct, 2), num(st.gap_to_best_pct, 2), num(st.cost_evals_median, 0),
          num(st.grad_evals_median, 0), seed_text(st.scenario, st.solver));
    }
    s += seed_comparison(b.scenario, summary);
  }
  return s;
}

}  // namespace updraft::cli
