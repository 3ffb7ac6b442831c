#include "solve_workers.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <system_error>

#include "command.hpp"
#include "interrupt.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "updraft/core/stop_request.hpp"
#include "updraft/parallel/task_farm.hpp"

namespace updraft::cli {

namespace fs = std::filesystem;

namespace {

// The farm's backstop past a start's own --max-time: the start should stop at its cap by itself
// (every backend checks it between iterations, Ipopt also in its restoration phase), so a start
// still running at 2 x the cap + this is stuck and is stopped.
constexpr double kBackstopSlackS = 30.0;
// Between the farm's SIGTERM and SIGKILL: a start stopped by SIGTERM writes its best cycle so far.
constexpr double kKillGraceS = 5.0;

// Removes the folder of the starts' outputs when the run is over, whatever happens.
class ScratchFolder {
 public:
  ScratchFolder(fs::path path, bool owner) : path_(std::move(path)), owner_(owner) {
    if (owner_) remove();
  }
  ~ScratchFolder() {
    if (owner_) remove();
  }
  const fs::path& path() const { return path_; }

 private:
  void remove() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  fs::path path_;
  bool owner_;
};

std::string read_file_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// A start's result.json, if it wrote one that says how it ended.
std::optional<nlohmann::ordered_json> read_start_result(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_regular_file(dir / "result.json", ec)) return std::nullopt;
  try {
    auto j = nlohmann::ordered_json::parse(read_file_text(dir / "result.json"));
    if (!j.contains("start_outcomes") || j["start_outcomes"].size() != 1) return std::nullopt;
    return j;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

double number(const nlohmann::ordered_json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : std::nan("");
}

// solve_scenario_cycle's better_start on two starts' result.json: usable and feasible first,
// then gain; else usable first, then closer to closure.
bool better_start(const nlohmann::ordered_json& b, const nlohmann::ordered_json& a) {
  const bool bu = b.value("usable", false), au = a.value("usable", false);
  const bool bf = bu && b.value("feasible", false), af = au && a.value("feasible", false);
  if (bf != af) return bf;
  if (bf) return number(b, "altitude_gain_m") > number(a, "altitude_gain_m");
  if (bu != au) return bu;
  return number(b, "max_closure_ratio") < number(a, "max_closure_ratio");
}

std::string start_guess_label(const SolveSettings& s, int k) {
  if (k == 0) return guess_label(s);
  return to_string(s.guess == CycleGuessKind::kManoeuvre ? CycleGuessKind::kManoeuvre
                                                         : CycleGuessKind::kRandom);
}

}  // namespace

std::vector<std::string> start_arguments(const CLI::App& cmd, const std::string& scenario) {
  static const std::set<std::string> kDropped = {"--out",   "--workers", "--start-index", "--plot",
                                                 "--quiet", "--verbose", "--help"};
  std::vector<std::string> args = {"solve", scenario};
  for (const CLI::Option* o : cmd.get_options()) {
    if (!o->nonpositional() || o->count() == 0) continue;
    const std::string name = o->get_name();
    if (kDropped.count(name) > 0) continue;
    if (o->get_type_size_min() == 0) {  // a flag
      for (std::size_t i = 0; i < o->count(); ++i) args.push_back(name);
      continue;
    }
    for (const std::string& v : o->results()) {
      args.push_back(name);
      args.push_back(v);
    }
  }
  return args;
}

WorkerSolve solve_starts_in_workers(const SolveSettings& settings,
                                    const std::vector<std::string>& arguments,
                                    const std::string& out, int workers, const std::string& label) {
  fs::path out_path = fs::absolute(fs::path(out)).lexically_normal();
  if (out_path.filename().empty()) out_path = out_path.parent_path();  // "out/"
  const bool coordinator = parallel::is_coordinator();
  // Beside the output folder, so that under mpirun on a shared file system every rank sees it.
  ScratchFolder scratch(out_path.parent_path() / ("." + out_path.filename().string() + ".starts"),
                        coordinator);
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw NumericalError("cannot find this program's path (/proc/self/exe): " + ec.message());

  std::vector<parallel::Task> tasks;
  for (int k = 0; k < settings.starts; ++k) {
    parallel::Task t;
    t.id = fmt::format("start-{}", k + 1);
    t.argv.push_back(self.string());
    t.argv.insert(t.argv.end(), arguments.begin(), arguments.end());
    const fs::path dir = scratch.path() / t.id;
    for (const std::string a : {std::string("--start-index"), std::to_string(k),
                                std::string("--out"), dir.string(), std::string("--quiet")}) {
      t.argv.push_back(a);
    }
    t.log_file = scratch.path() / (t.id + ".log");
    tasks.push_back(std::move(t));
  }
  parallel::FarmOptions options;
  options.workers = workers;
  if (std::isfinite(settings.max_time_s)) {
    options.task_timeout_s = 2.0 * settings.max_time_s + kBackstopSlackS;
  }
  options.kill_grace_s = kKillGraceS;
  options.stop_requested = [] { return stop_requested(); };

  std::optional<ProgressLine> progress;
  if (coordinator) progress.emplace(label);
  int done = 0, capped = 0;
  double best = -std::numeric_limits<double>::infinity();
  const auto t0 = std::chrono::steady_clock::now();
  const auto on_result = [&](const parallel::TaskResult& r) {
    ++done;
    bool stopped = r.status == parallel::TaskStatus::kTimedOut;
    if (const auto j = read_start_result(scratch.path() / r.id)) {
      const auto& o = (*j)["start_outcomes"][0];
      stopped = stopped || o.value("stopped_by_cap", false);
      if (o.value("feasible", false)) best = std::max(best, number(o, "altitude_gain_m"));
    }
    if (stopped) ++capped;
    progress->set_detail(fmt::format(
        "{}/{} starts done, best {}, {} stopped by a cap", done, settings.starts,
        std::isfinite(best) ? fmt::format("{:.4f} m", best) : std::string("none feasible"),
        capped));
  };
  const std::vector<parallel::TaskResult> results = parallel::run_tasks(tasks, options, on_result);
  if (!coordinator) return {};
  progress.reset();
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // The reduction of solve_scenario_cycle, on the starts' result.json.
  std::vector<std::optional<nlohmann::ordered_json>> starts(results.size());
  nlohmann::ordered_json outcomes = nlohmann::ordered_json::array();
  std::optional<std::size_t> best_k;
  long iterations = 0, cost_evals = 0, grad_evals = 0;
  double wall_time_s = 0.0;
  WorkerSolve solve;
  std::string failures;
  for (std::size_t k = 0; k < results.size(); ++k) {
    const parallel::TaskResult& r = results[k];
    starts[k] = read_start_result(scratch.path() / r.id);
    nlohmann::ordered_json o;
    if (starts[k]) {
      const auto& j = *starts[k];
      o = j["start_outcomes"][0];
      iterations += j.value("iterations", 0L);
      cost_evals += j.value("cost_evals", 0L);
      grad_evals += j.value("grad_evals", 0L);
      wall_time_s += number(j, "wall_time_s");
      if (!best_k || better_start(j, *starts[*best_k])) best_k = k;
    } else {
      o["seed"] = settings.seed + k;
      o["guess"] = start_guess_label(settings, static_cast<int>(k));
      o["status"] = r.status == parallel::TaskStatus::kTimedOut ? "TIME_LIMIT_REACHED" : "ERROR";
      o["feasible"] = false;
      o["altitude_gain_m"] = nullptr;
      o["max_closure_ratio"] = nullptr;
      o["wall_time_s"] = r.wall_s;
      o["stopped_by_cap"] = false;
      const std::string why =
          r.status == parallel::TaskStatus::kSucceeded ? std::string("wrote no result") : r.reason;
      failures += fmt::format("{}start {}: {} (log {})", failures.empty() ? "" : "; ", k + 1, why,
                              tasks[k].log_file.string());
    }
    if (r.status == parallel::TaskStatus::kTimedOut) o["stopped_by_cap"] = true;
    if (r.status == parallel::TaskStatus::kCancelled) solve.interrupted = true;
    o["worker_status"] = parallel::to_string(r.status);
    o["worker"] = fmt::format("{}:{}", r.host, r.worker);
    if (o.value("stopped_by_cap", false)) ++solve.stopped_by_cap;
    outcomes.push_back(std::move(o));
  }
  if (!best_k) {
    if (solve.interrupted || interrupt_signal() != 0) {
      throw Interrupted("the solve stopped before any start finished; wrote nothing");
    }
    throw NumericalError("no start of the multi-start produced a result: " + failures);
  }
  nlohmann::ordered_json result = *starts[*best_k];
  result.erase("interrupted");  // a start the farm stopped; the run's own is set by the caller
  result["iterations"] = iterations;
  result["cost_evals"] = cost_evals;
  result["grad_evals"] = grad_evals;
  result["wall_time_s"] = wall_time_s;
  result["best_start"] = *best_k + 1;
  result["start_outcomes"] = std::move(outcomes);
  result["starts_stopped_by_cap"] = solve.stopped_by_cap;
  result["workers"] = parallel::launched_by_mpi() && parallel::built_with_mpi()
                          ? nlohmann::ordered_json("mpi")
                          : nlohmann::ordered_json(workers);
  result["elapsed_s"] = elapsed_s;
  if (const int signal = interrupt_signal()) result["interrupted"] = signal_name(signal);
  if (result.value("trajectory_finite", false)) {
    solve.trajectory_csv = read_file_text(scratch.path() / tasks[*best_k].id / "trajectory.csv");
  }
  solve.result = std::move(result);
  return solve;
}

}  // namespace updraft::cli
