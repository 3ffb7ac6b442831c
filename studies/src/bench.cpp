#include "updraft/studies/bench.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "text.hpp"

namespace updraft::studies {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using internal::joined;
using internal::num;

// Is a better than b under `sense`?
bool better(ObjectiveSense sense, double a, double b) {
  return sense == ObjectiveSense::kMaximize ? a > b : a < b;
}

std::string unit_suffix(const BenchObjective& o) { return o.unit.empty() ? "" : "_" + o.unit; }
std::string unit_text(const BenchObjective& o) { return o.unit.empty() ? "" : " " + o.unit; }

const BenchProblem& problem_named(const BenchReport& report, const std::string& name) {
  for (const auto& p : report.problems) {
    if (p->name() == name) return *p;
  }
  throw std::invalid_argument("bench report: no problem named '" + name + "'");
}

}  // namespace

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

nlohmann::ordered_json number_or_null(double value) {
  return std::isfinite(value) ? nlohmann::ordered_json(value) : nlohmann::ordered_json(nullptr);
}

std::string BenchOptions::validate() const {
  const auto unique = [](const auto& items) {
    return std::set<typename std::decay_t<decltype(items)>::value_type>(items.begin(), items.end())
               .size() == items.size();
  };
  if (solvers.empty()) return "solvers: at least one is needed";
  if (seeds.empty()) return "seeds: at least one is needed";
  if (guesses.empty()) return "guesses: at least one is needed";
  for (const std::string& s : solvers) {
    if (s.empty()) return "solvers: a name is empty";
  }
  if (!unique(solvers)) return "solvers: a name is listed twice";
  if (!unique(seeds)) return "seeds: a seed is listed twice";
  if (!unique(guesses)) return "guesses: a name is listed twice";
  return "";
}

void Bench::add_problem(std::shared_ptr<const BenchProblem> problem) {
  if (!problem) throw std::invalid_argument("Bench::add_problem: null problem");
  for (const auto& p : problems_) {
    if (p->name() == problem->name()) {
      throw std::invalid_argument("Bench::add_problem: a problem named '" + problem->name() +
                                  "' is already added");
    }
  }
  problems_.push_back(std::move(problem));
}

BenchReport Bench::run(const BenchOptions& options) const {
  if (const std::string why = options.validate(); !why.empty()) {
    throw std::invalid_argument("BenchOptions: " + why);
  }
  if (problems_.empty()) throw std::invalid_argument("Bench::run: no problem added");
  const int total = static_cast<int>(problems_.size() * options.solvers.size() *
                                     options.guesses.size() * options.seeds.size());
  std::vector<BenchRecord> records;
  records.reserve(total);
  for (const auto& problem : problems_) {
    for (const std::string& solver : options.solvers) {
      for (const std::string& guess : options.guesses) {
        for (const std::uint64_t seed : options.seeds) {
          const BenchCase c{solver, seed, guess};
          if (options.on_start) {
            options.on_start(c, problem->name(), static_cast<int>(records.size()), total);
          }
          BenchRecord r = problem->run(c);
          r.problem = problem->name();
          r.solver = solver;
          r.seed = seed;
          r.guess = guess;
          records.push_back(std::move(r));
          if (options.on_record) options.on_record(records, total);
        }
      }
    }
  }
  return summarize(problems_, options, std::move(records));
}

BenchReport summarize(const std::vector<std::shared_ptr<const BenchProblem>>& problems,
                      const BenchOptions& options, std::vector<BenchRecord> records) {
  BenchReport out;
  out.problems = problems;
  out.solvers = options.solvers;
  out.seeds = options.seeds;
  out.guesses = options.guesses;
  out.baseline_solver = options.baseline_solver;
  out.records = std::move(records);
  for (const auto& problem : problems) {
    const std::string name = problem->name();
    const ObjectiveSense sense = problem->objective().sense;
    BenchBest best;
    best.problem = name;
    for (const BenchRecord& r : out.records) {
      if (r.problem != name || !r.feasible) continue;
      if (!best.found || better(sense, r.objective, best.objective)) {
        best.found = true;
        best.objective = r.objective;
        best.solver = r.solver;
        best.seed = r.seed;
        best.guess = r.guess;
      }
    }
    if (const auto known = problem->known_best()) {
      best.best_known = known->first;
      best.best_known_source = known->second;
    }
    if (best.found &&
        (!std::isfinite(best.best_known) || better(sense, best.objective, best.best_known))) {
      best.best_known = best.objective;
      best.best_known_source = fmt::format("this run ({}, seed {})", best.solver, best.seed);
    }
    out.best.push_back(best);
    const std::size_t first_stat = out.stats.size();
    for (const std::string& solver : options.solvers) {
      for (const std::string& guess : options.guesses) {
        BenchStats s;
        s.problem = name;
        s.solver = solver;
        s.guess = guess;
        std::vector<double> times, objectives, costs, grads;
        for (const BenchRecord& r : out.records) {
          if (r.problem != name || r.solver != solver || r.guess != guess) continue;
          ++s.runs;
          s.usable += r.usable ? 1 : 0;
          times.push_back(r.wall_time_s);
          costs.push_back(static_cast<double>(r.cost_evals));
          grads.push_back(static_cast<double>(r.grad_evals));
          if (r.feasible) {
            ++s.feasible;
            objectives.push_back(r.objective);
          }
        }
        s.success_rate = s.runs > 0 ? static_cast<double>(s.feasible) / s.runs : kNaN;
        s.time_median_s = median(times);
        s.time_min_s = times.empty() ? kNaN : *std::min_element(times.begin(), times.end());
        s.time_max_s = times.empty() ? kNaN : *std::max_element(times.begin(), times.end());
        s.objective_median = median(objectives);
        s.objective_best = objectives.empty() ? kNaN
                           : sense == ObjectiveSense::kMaximize
                               ? *std::max_element(objectives.begin(), objectives.end())
                               : *std::min_element(objectives.begin(), objectives.end());
        s.cost_evals_median = median(costs);
        s.grad_evals_median = median(grads);
        const double known = best.best_known;
        const bool gap = std::isfinite(known) && known != 0.0 && !objectives.empty();
        const double sign = sense == ObjectiveSense::kMaximize ? 1.0 : -1.0;
        // (+ 0.0 turns a -0 of a minimized objective into 0.)
        s.gap_to_best_pct =
            gap ? sign * (known - s.objective_best) / std::abs(known) * 100.0 + 0.0 : kNaN;
        s.gap_median_pct =
            gap ? sign * (known - s.objective_median) / std::abs(known) * 100.0 + 0.0 : kNaN;
        s.time_ratio_to_baseline = kNaN;
        out.stats.push_back(s);
      }
    }
    for (std::size_t i = first_stat; i < out.stats.size(); ++i) {
      if (options.baseline_solver.empty() || out.stats[i].solver != options.baseline_solver) {
        continue;
      }
      for (std::size_t k = first_stat; k < out.stats.size(); ++k) {
        if (out.stats[k].guess != out.stats[i].guess) continue;
        out.stats[k].time_ratio_to_baseline = out.stats[k].time_median_s / out.stats[i].time_median_s;
      }
    }
  }
  return out;
}

nlohmann::ordered_json bench_json(const BenchReport& report, const nlohmann::ordered_json& config) {
  const bool several_guesses = report.guesses.size() > 1;
  nlohmann::ordered_json j;
  if (config.is_null()) {
    std::vector<std::string> names;
    for (const auto& p : report.problems) names.push_back(p->name());
    j["config"] = {{"problems", names},
                   {"solvers", report.solvers},
                   {"seeds", report.seeds},
                   {"guesses", report.guesses},
                   {"baseline_solver", report.baseline_solver}};
  } else {
    j["config"] = config;
  }
  nlohmann::ordered_json rs = nlohmann::ordered_json::array();
  for (const BenchRecord& r : report.records) {
    const BenchObjective o = problem_named(report, r.problem).objective();
    nlohmann::ordered_json e = {{"scenario", r.problem},
                                {"solver", r.solver},
                                {"seed", r.seed}};
    if (several_guesses) e["guess"] = r.guess;
    e["status"] = r.status;
    e["usable"] = r.usable;
    e["feasible"] = r.feasible;
    e[o.key] = number_or_null(r.objective);
    for (const auto& [name, value] : r.figures) e[name] = number_or_null(value);
    e["wall_time_s"] = r.wall_time_s;
    e["cost_evals"] = r.cost_evals;
    e["grad_evals"] = r.grad_evals;
    e["iterations"] = r.iterations;
    rs.push_back(std::move(e));
  }
  j["runs"] = std::move(rs);
  nlohmann::ordered_json ss = nlohmann::ordered_json::array();
  for (const BenchStats& s : report.stats) {
    const BenchProblem& problem = problem_named(report, s.problem);
    const BenchObjective o = problem.objective();
    const std::string u = unit_suffix(o);
    nlohmann::ordered_json e = {{"scenario", s.problem}, {"solver", s.solver}};
    if (several_guesses) e["guess"] = s.guess;
    e.update(nlohmann::ordered_json{{"runs", s.runs},
                                    {"usable", s.usable},
                                    {"feasible", s.feasible},
                                    {"success_rate", number_or_null(s.success_rate)},
                                    {"time_median_s", number_or_null(s.time_median_s)},
                                    {"time_min_s", number_or_null(s.time_min_s)},
                                    {"time_max_s", number_or_null(s.time_max_s)},
                                    {o.stem + "_median" + u, number_or_null(s.objective_median)},
                                    {o.stem + "_best" + u, number_or_null(s.objective_best)},
                                    {"gap_to_best_pct", number_or_null(s.gap_to_best_pct)},
                                    {"gap_median_pct", number_or_null(s.gap_median_pct)}});
    if (!report.baseline_solver.empty()) {
      e["time_ratio_to_" + report.baseline_solver] = number_or_null(s.time_ratio_to_baseline);
    }
    e["cost_evals_median"] = number_or_null(s.cost_evals_median);
    e["grad_evals_median"] = number_or_null(s.grad_evals_median);
    problem.annotate(s, e);
    ss.push_back(std::move(e));
  }
  j["summary"] = std::move(ss);
  nlohmann::ordered_json bs = nlohmann::ordered_json::array();
  for (const BenchBest& b : report.best) {
    const BenchObjective o = problem_named(report, b.problem).objective();
    nlohmann::ordered_json e = {
        {"scenario", b.problem},
        {"found", b.found},
        {o.key, b.found ? number_or_null(b.objective) : nlohmann::ordered_json(nullptr)},
        {"solver", b.found ? nlohmann::ordered_json(b.solver) : nullptr},
        {"seed", b.found ? nlohmann::ordered_json(b.seed) : nullptr}};
    if (several_guesses) e["guess"] = b.found ? nlohmann::ordered_json(b.guess) : nullptr;
    e["best_known" + unit_suffix(o)] = number_or_null(b.best_known);
    e["best_known_source"] = b.best_known_source;
    bs.push_back(std::move(e));
  }
  j["best_feasible"] = std::move(bs);
  return j;
}

std::string bench_csv(const BenchReport& report) {
  const bool several_guesses = report.guesses.size() > 1;
  // One header per problem whose objective or figures name other columns: a file of one problem
  // kind (the usual case) has a single header line.
  std::string s, header;
  for (const BenchRecord& r : report.records) {
    const BenchObjective o = problem_named(report, r.problem).objective();
    std::string h = std::string("scenario,solver,seed,") + (several_guesses ? "guess," : "") +
                    "status,usable,feasible," + o.key;
    for (const auto& f : r.figures) h += "," + f.first;
    h += ",wall_time_s,cost_evals,grad_evals,iterations\n";
    if (h != header) {
      s += h;
      header = h;
    }
    s += fmt::format("{},{},{},", r.problem, r.solver, r.seed);
    if (several_guesses) s += r.guess + ",";
    s += fmt::format("{},{},{},{:.17g}", r.status, r.usable ? 1 : 0, r.feasible ? 1 : 0,
                     r.objective);
    for (const auto& f : r.figures) s += fmt::format(",{:.17g}", f.second);
    s += fmt::format(",{:.17g},{},{},{}\n", r.wall_time_s, r.cost_evals, r.grad_evals,
                     r.iterations);
  }
  if (s.empty()) {
    s = std::string("scenario,solver,seed,") + (several_guesses ? "guess," : "") +
        "status,usable,feasible,objective,wall_time_s,cost_evals,grad_evals,iterations\n";
  }
  return s;
}

std::string bench_markdown(const BenchReport& report, const std::string& preamble) {
  const bool several_guesses = report.guesses.size() > 1;
  const bool ratios = !report.baseline_solver.empty();
  std::string s = "# updraft bench\n\n";
  if (!preamble.empty()) {
    s += preamble;
  } else {
    std::vector<std::string> names, seeds;
    for (const auto& p : report.problems) names.push_back(p->name());
    for (const std::uint64_t seed : report.seeds) seeds.push_back(std::to_string(seed));
    s += fmt::format(
        "Problems {}; solvers {}; seeds {}; guesses {}. Runs are sequential in one process. "
        "Times are wall-clock seconds; objectives are over feasible runs only (each problem's own "
        "check); success = feasible fraction; gaps are to the best known value{}.\n",
        joined(names), joined(report.solvers), joined(seeds), joined(report.guesses),
        ratios ? fmt::format("; time ratio = median time / {}'s median time in this run",
                             report.baseline_solver)
               : std::string());
  }
  for (const BenchBest& b : report.best) {
    const BenchProblem& problem = problem_named(report, b.problem);
    const BenchObjective o = problem.objective();
    s += fmt::format("\n## {}\n\n", b.problem);
    if (b.found) {
      s += fmt::format("Best feasible {} in this run: {}{} ({}, seed {}{}).\n\n", o.description,
                       num(b.objective, 3), unit_text(o), b.solver, b.seed,
                       several_guesses ? ", guess " + b.guess : std::string());
    } else {
      s += "No feasible run in this bench.\n\n";
    }
    if (std::isfinite(b.best_known)) {
      s += fmt::format("Best known optimum: {}{} ({}).\n\n", num(b.best_known, 3), unit_text(o),
                       b.best_known_source);
    }
    const std::string reference = problem.reference_column();
    s += "| method | runs | success | time median s | time min..max s | ";
    if (ratios) s += fmt::format("time / {} | ", report.baseline_solver);
    s += fmt::format(
        "{0} median{1} | {0} best{1} | gap median % | gap best % | cost evals median | "
        "grad evals median |",
        o.stem, unit_text(o));
    s += reference.empty() ? "\n" : fmt::format(" {} |\n", reference);
    s += std::string("|---|---:|---:|---:|---:|") + (ratios ? "---:|" : "") +
         "---:|---:|---:|---:|---:|---:|" + (reference.empty() ? "\n" : "---|\n");
    std::vector<BenchStats> stats;
    for (const BenchStats& st : report.stats) {
      if (st.problem != b.problem) continue;
      stats.push_back(st);
      s += fmt::format("| {} | {} | {}/{} ({}%) | {} | {}..{} | ",
                       several_guesses ? st.solver + " (" + st.guess + ")" : st.solver, st.runs,
                       st.feasible, st.runs, num(100.0 * st.success_rate, 0),
                       num(st.time_median_s, 2), num(st.time_min_s, 2), num(st.time_max_s, 2));
      if (ratios) s += num(st.time_ratio_to_baseline, 3) + " | ";
      s += fmt::format("{} | {} | {} | {} | {} | {} |", num(st.objective_median, 3),
                       num(st.objective_best, 3), num(st.gap_median_pct, 2),
                       num(st.gap_to_best_pct, 2), num(st.cost_evals_median, 0),
                       num(st.grad_evals_median, 0));
      s += reference.empty() ? "\n" : fmt::format(" {} |\n", problem.reference_cell(st));
    }
    s += problem.markdown_appendix(stats);
  }
  return s;
}

}  // namespace updraft::studies
