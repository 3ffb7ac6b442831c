#include "updraft/cycles/closed_cycle_nlp.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "cycle_internal.hpp"
#include "updraft/solvers/internal.hpp"
#include "updraft/core/multiple_shooting.hpp"
#include "updraft/core/penalty.hpp"
#include "updraft/solvers/nlp_adapters.hpp"

namespace updraft {

using internal::require;

CycleTranscription parse_cycle_transcription(const std::string& name) {
  if (name == "multiple-shooting") return CycleTranscription::kMultipleShooting;
  if (name == "single-shooting") return CycleTranscription::kSingleShooting;
  throw std::invalid_argument("unknown transcription '" + name +
                              "' (expected multiple-shooting, single-shooting)");
}

std::string to_string(CycleTranscription transcription) {
  return transcription == CycleTranscription::kSingleShooting ? "single-shooting"
                                                              : "multiple-shooting";
}

std::optional<double> invalid_presmoothing_width(const std::vector<double>& presmoothing_m,
                                                 double smoothing_m) {
  for (std::size_t k = 0; k < presmoothing_m.size(); ++k) {
    const double w = presmoothing_m[k];
    const double next = k + 1 < presmoothing_m.size() ? presmoothing_m[k + 1] : smoothing_m;
    if (!(std::isfinite(w) && w > next)) return w;
  }
  return std::nullopt;
}

void ClosedCycleNlpOptions::validate() const {
  require(transcription == CycleTranscription::kMultipleShooting ||
              transcription == CycleTranscription::kSingleShooting,
          "ClosedCycleNlpOptions.transcription", "multiple- or single-shooting",
          static_cast<int>(transcription));
  require(guess == CycleGuessKind::kDefault || guess == CycleGuessKind::kRandom ||
              guess == CycleGuessKind::kManoeuvre,
          "ClosedCycleNlpOptions.guess", "default, random or manoeuvre", static_cast<int>(guess));
  require(std::isfinite(smoothing_m) && smoothing_m >= 0.0, "ClosedCycleNlpOptions.smoothing_m",
          "finite and >= 0", smoothing_m);
  const std::optional<double> bad_width = invalid_presmoothing_width(presmoothing_m, smoothing_m);
  require(!bad_width, "ClosedCycleNlpOptions.presmoothing_m",
          "finite, strictly decreasing and > smoothing_m", bad_width.value_or(0.0));
  require(std::isfinite(airspeed_weight) && airspeed_weight >= 0.0,
          "ClosedCycleNlpOptions.airspeed_weight", "finite and >= 0", airspeed_weight);
  require(std::isfinite(airspeed_margin_mps) && airspeed_margin_mps >= 0.0,
          "ClosedCycleNlpOptions.airspeed_margin_mps", "finite and >= 0", airspeed_margin_mps);
  require(std::isfinite(node_airspeed_margin_mps) && node_airspeed_margin_mps >= 0.0 &&
              node_airspeed_margin_mps <= 0.1,
          "ClosedCycleNlpOptions.node_airspeed_margin_mps", "in [0, 0.1]",
          node_airspeed_margin_mps);
  require(std::isfinite(penalty_scale) && penalty_scale > 0.0,
          "ClosedCycleNlpOptions.penalty_scale", "finite and > 0", penalty_scale);
  require(screening_starts >= 0, "ClosedCycleNlpOptions.screening_starts", ">= 0",
          screening_starts);
  require(screening_starts == 0 || !presmoothing_m.empty(),
          "ClosedCycleNlpOptions.screening_starts", "0 when presmoothing_m is empty",
          screening_starts);
  require(screening_steps >= 0, "ClosedCycleNlpOptions.screening_steps", ">= 0", screening_steps);
  require(screening_max_iterations >= -1, "ClosedCycleNlpOptions.screening_max_iterations",
          ">= -1", screening_max_iterations);
  require(screening_prune_iteration == -1 || screening_prune_iteration >= 1,
          "ClosedCycleNlpOptions.screening_prune_iteration", "-1 or >= 1",
          screening_prune_iteration);
  require(std::isfinite(screening_prune_fraction) && screening_prune_fraction > 0.0 &&
              screening_prune_fraction <= 1.0,
          "ClosedCycleNlpOptions.screening_prune_fraction", "in (0, 1]", screening_prune_fraction);
  require(basin_hops >= 0, "ClosedCycleNlpOptions.basin_hops", ">= 0", basin_hops);
  require(std::isfinite(hop_size) && hop_size > 0.0 && hop_size <= 1.0,
          "ClosedCycleNlpOptions.hop_size", "in (0, 1]", hop_size);
  require(std::isfinite(hop_min_gain_m) && hop_min_gain_m >= 0.0,
          "ClosedCycleNlpOptions.hop_min_gain_m", "finite and >= 0", hop_min_gain_m);
  require(!std::isnan(max_wall_time_s) && max_wall_time_s > 0.0,
          "ClosedCycleNlpOptions.max_wall_time_s", "> 0", max_wall_time_s);
  require(warm_continuation_iterations >= 1, "ClosedCycleNlpOptions.warm_continuation_iterations",
          ">= 1", warm_continuation_iterations);
  require(hop_batch >= 1, "ClosedCycleNlpOptions.hop_batch", ">= 1", hop_batch);
  require(num_threads >= 0, "ClosedCycleNlpOptions.num_threads", ">= 0", num_threads);
  tolerances.validate();
}

namespace {

using Clock = std::chrono::steady_clock;

// One NLP stage on the model smoothed over `smoothing_m`, from the shooting vector `start`.
// Returns the backend result with its solution mapped back to a shooting vector.
SolverResult solve_stage(const ClosedCycleOcp& ocp, const ControlParameterization& controls,
                         int steps, double smoothing_m, const Vector& start, NlpSolver& solver,
                         const ClosedCycleNlpOptions& o) {
  const auto model_ocp = with_wind_smoothing(ocp, smoothing_m);
  const SingleShooting shooting(model_ocp, controls, steps);
  if (o.transcription == CycleTranscription::kMultipleShooting) {
    // The V box on every node, tightened by the node margin.
    OcpInfo node_info = model_ocp->info();
    node_info.state_bounds.lower(kV) += o.node_airspeed_margin_mps;
    node_info.state_bounds.upper(kV) -= o.node_airspeed_margin_mps;
    auto node_ocp = std::make_shared<ClosedCycleOcp>(model_ocp->model(), node_info);
    // MODELS.md section 4: the airspeed bound at every RK4 stage point.
    const MultipleShooting ms(node_ocp, controls, steps, StagePathBounds::kNodesAndStages);
    const MultipleShootingNlp nlp(ms, o.num_threads);
    SolverResult r = solver.solve(nlp, ms.from_single_shooting(shooting, start));
    if (r.solution.size() == ms.num_variables()) {
      r.solution = ms.to_single_shooting(shooting, r.solution);
    }
    return r;
  }
  // Single shooting: the V box as an integrated penalty (tightened by the margin).
  OcpInfo info = model_ocp->info();
  info.state_bounds.lower(kV) += o.airspeed_margin_mps;
  info.state_bounds.upper(kV) -= o.airspeed_margin_mps;
  auto tightened = std::make_shared<ClosedCycleOcp>(model_ocp->model(), info);
  const int nb = info.boundary_bounds.size();
  PenaltyWeights weights;
  weights.boundary = Vector::Zero(nb);
  weights.state = Vector::Zero(tightened->dimensions().nx);
  weights.state[kV] = o.airspeed_weight;
  weights.path = Vector::Zero(0);
  auto constrained =
      std::make_shared<PenaltyOcp>(tightened, weights, PenaltyBoundary::kKeepConstraints);
  const SingleShooting constrained_ss(constrained, controls, steps);
  const SingleShootingNlp constrained_nlp(constrained_ss);
  if (solver.check_nlp_problem(constrained_nlp).empty()) {
    return solver.solve(constrained_nlp, start);
  }
  // The backend takes no constraints: the fully penalized form of solve_closed_cycle.
  for (int i = 0; i < nb; ++i) {
    const double tol = o.tolerances.of(i);
    weights.boundary[i] = o.penalty_scale / (tol * tol);
  }
  weights.state[kV] = o.penalty_scale * o.airspeed_weight;
  auto penalized = std::make_shared<PenaltyOcp>(tightened, weights);
  const SingleShooting penalized_ss(penalized, controls, steps);
  const SingleShootingNlp penalized_nlp(penalized_ss);
  return solver.solve(penalized_nlp, start);
}

// Is analysis b a better outcome than a? Feasible first, then altitude gain; among infeasible
// points, the smaller closure ratio.
bool better_cycle(const CycleAnalysis& b, const CycleAnalysis& a) {
  if (!std::isfinite(b.altitude_gain_m)) return false;
  if (b.feasible != a.feasible) return b.feasible;
  if (b.feasible) return b.altitude_gain_m > a.altitude_gain_m;
  return b.max_closure_ratio < a.max_closure_ratio;
}

// The outcome of stages 1-3 from one starting point.
struct LocalOutcome {
  bool have_cycle = false;
  bool user_stopped = false;
  Vector solution;
  CycleAnalysis cycle;
  SolverStatus status = SolverStatus::kConverged;
  std::string message;
  double objective = std::numeric_limits<double>::quiet_NaN();
};

// Which of stages 1-2 a local solve runs: both, stage 1 only, or stage 2 only (a basin hop runs
// stage 1, and stage 2 only if stage 1 improved on the incumbent).
enum class LocalStages { kAll, kFirst, kExactResolve };

bool has_exact_resolve(const ClosedCycleNlpOptions& options) {
  return options.smoothing_m > 0.0 && options.exact_resolve;
}

std::string presmoothing_stage_name(double width_m) {
  std::ostringstream name;
  name << "smooth" << width_m << "m";
  return name.str();
}

// The stages `which` from `from`, stage names prefixed by `prefix`; appends them to `out`. The
// exact-wind stage is warm-started (CommonOptions::warm_start) when it starts from a converged
// smoothed-wind cycle that is feasible on the exact model too (so the stage only polishes it):
// the one before it, or `from` if `from_converged`. Otherwise it starts cold, as a repair. With
// warm_continuation, every other stage whose start is the point of a stage that converged starts
// warm too, with warm_continuation_iterations iterations at most; if it does not converge, it is
// repeated cold from the same start (stage "<name>-cold"), and the better point stays. With
// kAll, the presmoothing stages before `first_presmoothing` are skipped (a screened start has run
// them).
LocalOutcome solve_locally(const ClosedCycleOcp& ocp, const ControlParameterization& controls,
                           int steps, const Vector& from, const std::string& prefix,
                           LocalStages which, NlpSolver& solver,
                           const ClosedCycleNlpOptions& options,
                           const std::function<double()>& elapsed, ClosedCycleSolveResult& out,
                           bool from_converged = false, std::size_t first_presmoothing = 0) {
  struct Stage {
    std::string name;
    double smoothing_m;
    bool retry = false;  // the cold repeat of a warm-continued stage that did not converge
  };
  std::vector<Stage> stages;
  if (which == LocalStages::kAll)
    for (std::size_t k = first_presmoothing; k < options.presmoothing_m.size(); ++k)
      stages.push_back(
          {presmoothing_stage_name(options.presmoothing_m[k]), options.presmoothing_m[k]});
  if (which != LocalStages::kExactResolve)
    stages.push_back({options.smoothing_m == 0.0 ? "exact" : "smooth", options.smoothing_m});
  if (which != LocalStages::kFirst && has_exact_resolve(options)) stages.push_back({"exact", 0.0});
  LocalOutcome lo;
  lo.solution = from;
  // lo.solution is a converged smoothed-wind cycle, feasible on the exact model too.
  bool start_converged = from_converged;
  // lo.solution is the point of a stage that converged (warm_continuation).
  bool stage_converged = false;
  std::string kept_name;  // the stage whose point lo holds
  Vector retry_from;      // the start of a warm-continued stage that did not converge
  for (std::size_t k = 0; k < stages.size(); ++k) {
    const Stage stage = stages[k];
    if (lo.have_cycle && elapsed() >= options.max_wall_time_s) break;
    const std::string name = prefix + stage.name;
    const double t0 = elapsed();
    CommonOptions common =
        internal::cycle_stage_options(out, name, options.callback, t0, options.max_wall_time_s);
    common.warm_start = start_converged && stage.smoothing_m == 0.0 && options.smoothing_m > 0.0;
    // Warm only by the warm continuation: a budget of its own, and a cold repeat if it fails.
    const bool continued =
        options.warm_continuation && !common.warm_start && !stage.retry && stage_converged;
    if (continued) {
      common.warm_start = true;
      common.warm_start_max_iterations = options.warm_continuation_iterations;
    }
    common.feasibility_tolerance = solver.common_options().feasibility_tolerance;
    solver.set_common_options(std::move(common));
    const Vector& stage_from = stage.retry ? retry_from : lo.solution;
    if (continued) retry_from = lo.solution;
    const SolverResult r =
        solve_stage(ocp, controls, steps, stage.smoothing_m, stage_from, solver, options);
    if (continued && r.status != SolverStatus::kConverged &&
        r.status != SolverStatus::kUserStopped && r.status != SolverStatus::kTimeLimitReached)
      stages.insert(stages.begin() + static_cast<std::ptrdiff_t>(k) + 1,
                    Stage{stage.name + "-cold", stage.smoothing_m, true});
    internal::append_cycle_stage(out, name, 0.0, stage.smoothing_m, r, t0);
    lo.user_stopped = r.status == SolverStatus::kUserStopped;
    if (r.solution.size() != from.size() || !r.solution.allFinite()) {
      if (lo.have_cycle) {  // keep the previous stage's point and status
        lo.message += "; " + stage.name + " failed: " + r.message;
      } else {
        lo.status = r.status;
        lo.message = name + ": " + r.message;
      }
      break;
    }
    const CycleAnalysis cycle = analyze_cycle(ocp, controls, steps, r.solution, options.tolerances);
    SolverStatus status = r.status;
    std::string message = name + ": " + r.message;
    if (r.status == SolverStatus::kInfeasible && cycle.feasible) {
      // The backend stopped short of its own (much tighter) constraint tolerance, but the cycle
      // closes within MODELS.md section 4: usable, reported as stalled.
      status = SolverStatus::kStalled;
      message += "; the cycle meets the MODELS.md section 4 tolerances";
    }
    if (!lo.have_cycle || better_cycle(cycle, lo.cycle)) {
      kept_name = stage.name;
      start_converged = r.status == SolverStatus::kConverged && cycle.feasible;
      stage_converged = r.status == SolverStatus::kConverged;
      lo.cycle = cycle;
      lo.solution = r.solution;
      lo.objective = r.objective;
      lo.status = status;
      lo.message = message;
      lo.have_cycle = true;
    } else {
      lo.message += "; " + stage.name + " kept the " + kept_name + " point (" + r.message + ")";
    }
    if (lo.user_stopped) break;
  }
  if (!lo.have_cycle)
    lo.cycle = analyze_cycle(ocp, controls, steps, lo.solution, options.tolerances);
  return lo;
}

// The incumbent perturbed for a basin hop: each control parameter (variables [first, first + n)) by
// up to hop_size x its bound width.
Vector perturbed(const Vector& x, const Bounds& bounds, int first, int n, double hop_size,
                 internal::Random& rng) {
  Vector y = x;
  for (int i = first; i < first + n; ++i) {
    const double lo = bounds.lower[i], hi = bounds.upper[i];
    const double u = 2.0 * rng.uniform() - 1.0;  // drawn for every variable: fixed draw order
    if (!(std::isfinite(lo) && std::isfinite(hi) && hi > lo)) continue;
    y[i] = std::clamp(y[i] + hop_size * (hi - lo) * u, lo, hi);
  }
  return y;
}

// Runs the candidates of one basin-hopping round. With one candidate, or a backend without a
// concurrent copy, or one thread, they run one after another on the caller's solver; otherwise
// each on its own copy, on up to num_threads threads, each copy's derivatives on the threads
// left over. Either way, candidate k's stages are appended to `out` in the order k = 0, 1, ...
// (records of concurrent candidates overlap in time), so the result does not depend on the
// thread count. The progress callback is called under a lock; once it asks to stop, every
// candidate stops.
class HopWorkers {
 public:
  using Task =
      std::function<void(int, NlpSolver&, const ClosedCycleNlpOptions&, ClosedCycleSolveResult&)>;

  HopWorkers(NlpSolver& solver, int batch, const ClosedCycleNlpOptions& options)
      : solver_(solver), options_(options) {
    if (batch == 1) return;
    const int threads =
        internal::resolve_threads(options.num_threads, std::numeric_limits<int>::max());
    const int concurrent = std::min(batch, threads);
    if (concurrent > 1) {
      for (int k = 0; k < batch; ++k) {
        std::unique_ptr<NlpSolver> copy = solver.concurrent_copy();
        if (!copy) {
          copies_.clear();
          break;
        }
        copies_.push_back(std::move(copy));
      }
    }
    if (!copies_.empty()) {
      pool_ = std::make_unique<internal::ParallelFor>(concurrent);
      candidate_options_.num_threads = std::max(1, threads / concurrent);
    }
    if (options.callback) {
      candidate_options_.callback = [this](const IterationRecord& r) {
        const std::lock_guard<std::mutex> lock(callback_mutex_);
        if (!go_on_) return false;
        go_on_ = options_.callback(r);
        return go_on_;
      };
    }
  }

  void run(const std::vector<Vector>& from, const Task& task, ClosedCycleSolveResult& out) {
    const int batch = static_cast<int>(from.size());
    if (batch == 1) {
      task(0, solver_, options_, out);
      return;
    }
    std::vector<ClosedCycleSolveResult> records(batch);
    if (pool_) {
      pool_->run(batch, [&](int k) { task(k, *copies_[k], candidate_options_, records[k]); });
    } else {
      for (int k = 0; k < batch; ++k) task(k, solver_, candidate_options_, records[k]);
    }
    for (ClosedCycleSolveResult& r : records) {
      for (CycleSolveStage& st : r.stages) out.stages.push_back(std::move(st));
      internal::append_history(out, "", r.solve.history, 0.0);
      out.solve.cost_evals += r.solve.cost_evals;
      out.solve.grad_evals += r.solve.grad_evals;
      out.solve.iterations += r.solve.iterations;
    }
  }

 private:
  NlpSolver& solver_;
  const ClosedCycleNlpOptions& options_;
  ClosedCycleNlpOptions candidate_options_ = options_;
  std::vector<std::unique_ptr<NlpSolver>> copies_;
  std::unique_ptr<internal::ParallelFor> pool_;
  std::mutex callback_mutex_;
  bool go_on_ = true;
};

// One screened start: the backend's point after the first presmoothing stage and its objective
// there (the NLP's own: a multiple-shooting point re-simulated by single shooting drifts by up to
// its defects, which on this unstable flight path can exceed the closure tolerances).
// The screened start's candidate 0 when it is computed alongside the screens (the composition's
// global phase): its start, or nothing (it drops out).
using ScreenZero = std::function<std::optional<Vector>()>;

struct ScreenedStart {
  bool usable = false;
  bool converged = false;
  double objective = std::numeric_limits<double>::infinity();
  Vector solution;
};

// Which screens have ended, for the pruning rule (ClosedCycleNlpOptions::screening_prune_iteration):
// screen k, about to be judged, waits until every screen it is judged against has ended.
class ScreenBoard {
 public:
  explicit ScreenBoard(int n) : ended_(n, false) {}

  void mark_ended(int k) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      ended_[k] = true;
    }
    ended_cv_.notify_all();
  }
  // Blocks until screens first..last have ended (the caller reads their results afterwards).
  void wait_for(int first, int last) {
    std::unique_lock<std::mutex> lock(mutex_);
    ended_cv_.wait(lock, [&] {
      return std::all_of(ended_.begin() + first, ended_.begin() + last + 1,
                         [](bool e) { return e; });
    });
  }

 private:
  std::mutex mutex_;
  std::condition_variable ended_cv_;
  std::vector<bool> ended_;
};

// The screening of ClosedCycleNlpOptions::screening_starts on `screen_steps` RK4 steps:
// candidate 0 is `start`, candidates 1..n random manoeuvres (drawn on the problem's `steps`).
// With `zero`, candidate 0 is what `zero` returns instead (written to `start`; none: candidate 0
// drops out), computed in candidate 0's task, concurrently with the other screens; the pruning
// rule then judges against screens 1.. only, so that no screen waits for it.
// Returns the best screened point (nothing if none is usable): converged before merely usable,
// then the lowest objective, the lowest index on a tie.
std::optional<Vector> screen_starts(const ClosedCycleOcp& ocp,
                                    const ControlParameterization& controls, int steps,
                                    int screen_steps, Vector& start, const ScreenZero& zero,
                                    NlpSolver& solver, const ClosedCycleNlpOptions& options,
                                    const std::function<double()>& elapsed,
                                    ClosedCycleSolveResult& out) {
  const int n = options.screening_starts + 1;
  const double width = options.presmoothing_m.front();
  std::vector<Vector> from(n);
  from[0] = start;
  const int first_judge = zero ? 1 : 0;
  std::uint64_t seed_state = options.seed ^ 0x5c3ee7ab1e5eed5ULL;  // not the hops' stream
  for (int k = 1; k < n; ++k)
    from[k] = draw_manoeuvre_guess(ocp, controls, steps, internal::splitmix64(seed_state));
  std::vector<ScreenedStart> screened(n);
  ScreenBoard board(n);
  HopWorkers workers(solver, n, options);
  workers.run(
      from,
      [&](int k, NlpSolver& s, const ClosedCycleNlpOptions& o, ClosedCycleSolveResult& record) {
        struct EndGuard {
          ScreenBoard& board;
          int k;
          ~EndGuard() { board.mark_ended(k); }
        } end_guard{board, k};
        if (k == 0 && zero) {
          std::optional<Vector> z = zero();
          if (!z) return;
          from[0] = std::move(*z);
        }
        const std::string name =
            "screen" + std::to_string(k) + ":" + presmoothing_stage_name(width);
        const double t0 = elapsed();
        CommonOptions common =
            internal::cycle_stage_options(record, name, o.callback, t0, o.max_wall_time_s);
        common.screening = !o.screening_restoration;
        common.max_iterations = o.screening_max_iterations;
        common.feasibility_tolerance = s.common_options().feasibility_tolerance;
        // The pruning rule: judged once, at the record screening_prune_iteration (record 0 is
        // the start), against the converged screens 0..k - kScreeningPruneLag.
        std::string pruned;  // why the screen was pruned; empty if it was not
        const int judged_against = k - kScreeningPruneLag;
        if (o.screening_prune_iteration >= 1 && judged_against >= first_judge) {
          common.callback = [&, records = 0,
                             inner = std::move(common.callback)](const IterationRecord& r) mutable {
            if (records++ == o.screening_prune_iteration) {
              board.wait_for(first_judge, judged_against);
              int best = -1;
              for (int j = first_judge; j <= judged_against; ++j)
                if (screened[j].converged &&
                    (best < 0 || screened[j].objective < screened[best].objective))
                  best = j;
              if (best >= 0) {
                const double f_best = screened[best].objective;
                const double limit = f_best + (1.0 - o.screening_prune_fraction) * std::abs(f_best);
                if (r.objective > limit) {
                  std::ostringstream why;
                  why << "pruned at iteration " << o.screening_prune_iteration << ": objective "
                      << r.objective << " above " << limit << " (screen " << best << "'s "
                      << f_best << ")";
                  pruned = why.str();
                  return false;
                }
              }
            }
            return inner ? inner(r) : true;
          };
        }
        s.set_common_options(std::move(common));
        SolverResult r = solve_stage(ocp, controls, screen_steps, width, from[k], s, o);
        if (!pruned.empty()) {
          // Like a capped screen: stopped by the screening's budget, usable, not converged.
          if (r.status == SolverStatus::kUserStopped) r.status = SolverStatus::kBudgetExhausted;
          r.message = pruned + "; " + r.message;
        }
        internal::append_cycle_stage(record, name, 0.0, width, r, t0);
        if (!is_usable(r.status) || r.status == SolverStatus::kUserStopped ||
            r.solution.size() != from[k].size() || !r.solution.allFinite())
          return;
        screened[k].usable = std::isfinite(r.objective);
        screened[k].converged = r.status == SolverStatus::kConverged;
        screened[k].objective = r.objective;
        screened[k].solution = r.solution;
      },
      out);
  int best = -1;
  for (int k = 0; k < n; ++k) {
    const ScreenedStart& c = screened[k];
    if (!c.usable) continue;
    if (best < 0 || (c.converged && !screened[best].converged) ||
        (c.converged == screened[best].converged && c.objective < screened[best].objective))
      best = k;
  }
  start = from[0];
  if (best < 0) return std::nullopt;
  return std::move(screened[best].solution);
}

}  // namespace

namespace {

// solve_closed_cycle_nlp, with the screened start's candidate 0 from `zero` if set (see
// screen_starts; options.screening_starts > 0): `default_guess` then only stands in for it until
// it is known, and the result reads as started from it.
ClosedCycleSolveResult solve_closed_cycle_nlp_screening(
    const std::shared_ptr<const ClosedCycleOcp>& ocp, const ControlParameterization& controls,
    int steps, const Vector& default_guess, NlpSolver& solver,
    const ClosedCycleNlpOptions& options, const ScreenZero& zero) {
  const auto start = Clock::now();
  const std::function<double()> elapsed = [start] {
    return std::chrono::duration<double>(Clock::now() - start).count();
  };
  ClosedCycleSolveResult out;
  SolverResult& agg = out.solve;
  agg.solver_name = solver.name();
  out.guess = default_guess;
  agg.solution = default_guess;
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    agg.status = SolverStatus::kInvalidOptions;
    agg.message = e.what();
    return out;
  }
  if (!ocp) {
    agg.status = SolverStatus::kInvalidProblem;
    agg.message = "solve_closed_cycle_nlp: null OCP";
    return out;
  }
  try {
    if (options.guess == CycleGuessKind::kRandom) {
      out.guess = draw_cycle_guess(*ocp, controls, steps, options.seed);
      agg.solution = out.guess;
    } else if (options.guess == CycleGuessKind::kManoeuvre) {
      out.guess = draw_manoeuvre_guess(*ocp, controls, steps, options.seed);
      agg.solution = out.guess;
    }
    Vector first_start = out.guess;
    std::size_t first_presmoothing = 0;
    if (options.screening_starts > 0) {
      const int screen_steps = options.screening_steps > 0 ? options.screening_steps : steps;
      std::optional<Vector> screened = screen_starts(*ocp, controls, steps, screen_steps,
                                                     out.guess, zero, solver, options, elapsed, out);
      agg.solution = out.guess;  // candidate 0's start, from `zero` if set
      first_start = out.guess;
      if (screened) {
        first_start = std::move(*screened);
        // On the problem's own grid the winner has run the first presmoothing stage already.
        if (screen_steps == steps) first_presmoothing = 1;
      }
    }
    LocalOutcome best = solve_locally(*ocp, controls, steps, first_start, "", LocalStages::kAll,
                                      solver, options, elapsed, out, false, first_presmoothing);
    if (options.basin_hops > 0 && !best.user_stopped) {
      // The incumbent is the best feasible cycle known: the start itself if the local solve did
      // not improve on it (e.g. it failed from a converged point).
      const CycleAnalysis start_cycle =
          analyze_cycle(*ocp, controls, steps, out.guess, options.tolerances);
      const bool local_ok = best.have_cycle && is_usable(best.status) && best.cycle.feasible;
      if (start_cycle.feasible &&
          (!local_ok || start_cycle.altitude_gain_m > best.cycle.altitude_gain_m)) {
        best.message =
            "kept the start, a better cycle than the local solve's (" + best.message + ")";
        best.have_cycle = true;
        best.solution = out.guess;
        best.cycle = start_cycle;
        best.status = SolverStatus::kStalled;
        best.objective = cycle_objective(*ocp, start_cycle);
      }
    }
    if (options.basin_hops > 0 && best.have_cycle && !best.user_stopped && is_usable(best.status)) {
      const SingleShooting shooting(ocp, controls, steps);
      std::uint64_t seed_state = options.seed;
      internal::Random rng(internal::splitmix64(seed_state));
      const int batch = options.hop_batch;
      HopWorkers workers(solver, batch, options);
      int hops = 0, improved = 0, misses = 0;
      std::vector<Vector> from(batch);
      std::vector<LocalOutcome> hop(batch);
      while (misses < options.basin_hops && elapsed() < options.max_wall_time_s) {
        const int first = hops + 1;
        for (Vector& f : from)
          f = perturbed(best.solution, shooting.variable_bounds(), shooting.layout().theta_offset(),
                        shooting.layout().num_theta(), options.hop_size, rng);
        hops += batch;
        workers.run(
            from,
            [&](int k, NlpSolver& s, const ClosedCycleNlpOptions& o,
                ClosedCycleSolveResult& record) {
              hop[k] = solve_locally(*ocp, controls, steps, from[k],
                                     "hop" + std::to_string(first + k) + ":", LocalStages::kFirst,
                                     s, o, elapsed, record);
            },
            out);
        bool stopped = false;
        int chosen = -1;
        for (int k = 0; k < batch; ++k) {
          stopped = stopped || hop[k].user_stopped;
          const bool better =
              hop[k].have_cycle && is_usable(hop[k].status) && hop[k].cycle.feasible &&
              (!best.cycle.feasible ||
               hop[k].cycle.altitude_gain_m > best.cycle.altitude_gain_m + options.hop_min_gain_m);
          if (better &&
              (chosen < 0 || hop[k].cycle.altitude_gain_m > hop[chosen].cycle.altitude_gain_m))
            chosen = k;
        }
        if (chosen >= 0 && has_exact_resolve(options) && !stopped &&
            elapsed() < options.max_wall_time_s) {
          LocalOutcome& h = hop[chosen];
          LocalOutcome exact = solve_locally(
              *ocp, controls, steps, h.solution, "hop" + std::to_string(first + chosen) + ":",
              LocalStages::kExactResolve, solver, options, elapsed, out,
              h.status == SolverStatus::kConverged && h.cycle.feasible);
          stopped = exact.user_stopped;
          if (exact.have_cycle && better_cycle(exact.cycle, h.cycle)) {
            h = std::move(exact);
          } else {
            h.message += "; exact kept the smooth point (" + exact.message + ")";
          }
        }
        if (chosen >= 0) {
          best = std::move(hop[chosen]);
          ++improved;
          misses = 0;
        } else {
          misses += batch;
        }
        if (stopped) break;
      }
      best.message += "; basin hopping: " + std::to_string(hops) + " hops, " +
                      std::to_string(improved) + " improved";
    }
    agg.solution = best.solution;
    agg.status = best.status;
    agg.message = best.message;
    agg.objective = best.objective;
    out.cycle = best.cycle;
  } catch (const std::exception& e) {
    agg.status = SolverStatus::kEvaluationError;
    agg.message = e.what();
  }
  agg.wall_time_s = elapsed();
  return out;
}

}  // namespace

ClosedCycleSolveResult solve_closed_cycle_nlp(std::shared_ptr<const ClosedCycleOcp> ocp,
                                              const ControlParameterization& controls, int steps,
                                              const Vector& default_guess, NlpSolver& solver,
                                              const ClosedCycleNlpOptions& options) {
  return solve_closed_cycle_nlp_screening(ocp, controls, steps, default_guess, solver, options, {});
}

ClosedCycleSolveResult solve_closed_cycle_composed(std::shared_ptr<const ClosedCycleOcp> ocp,
                                                   const ControlParameterization& controls,
                                                   int steps, const Vector& default_guess,
                                                   const ClosedCycleSolveOptions& global_options,
                                                   NlpSolver& local,
                                                   const ClosedCycleNlpOptions& local_options) {
  const auto start = Clock::now();
  ClosedCycleNlpOptions o = local_options;
  o.guess = CycleGuessKind::kDefault;
  ClosedCycleSolveResult out;
  bool global_ran = false;
  // With a screened start, the random manoeuvres' screens do not depend on the global phase: the
  // first local phase starts at once, and its candidate 0 (the global phase's cycle) is computed
  // in candidate 0's task, alongside the other screens. The progress callbacks of the two phases
  // are then serialized by one lock.
  std::optional<ClosedCycleSolveResult> first_local;
  if (o.screening_starts > 0) {
    ClosedCycleSolveOptions g = global_options;
    const auto mutex = std::make_shared<std::mutex>();
    const auto locked = [&mutex](ProgressCallback cb) -> ProgressCallback {
      if (!cb) return {};
      return [mutex, cb = std::move(cb)](const IterationRecord& r) {
        const std::lock_guard<std::mutex> lock(*mutex);
        return cb(r);
      };
    };
    g.callback = locked(std::move(g.callback));
    g.num_threads = 1;  // the other threads screen
    o.callback = locked(std::move(o.callback));
    const ScreenZero zero = [&]() -> std::optional<Vector> {
      out = solve_closed_cycle(ocp, controls, steps, default_guess, g);
      global_ran = true;
      if (!is_usable(out.solve.status) || out.solve.status == SolverStatus::kUserStopped)
        return std::nullopt;
      return out.solve.solution;
    };
    first_local =
        solve_closed_cycle_nlp_screening(ocp, controls, steps, default_guess, local, o, zero);
    o.callback = local_options.callback;
  }
  if (!global_ran) out = solve_closed_cycle(ocp, controls, steps, default_guess, global_options);
  SolverResult& agg = out.solve;
  const std::string global_name = agg.solver_name.empty() ? global_options.solver : agg.solver_name;
  agg.solver_name = global_name + "+" + local.name();
  if (!is_usable(agg.status) || agg.status == SolverStatus::kUserStopped) {
    agg.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
    return out;
  }
  bool improved = false;  // some local phase replaced the global cycle
  // Appends local phase `l` (begun at t_local s), its stages and records under `prefix`; false if
  // the local options were rejected (the result then says so) or the callback stopped it.
  auto merge_local = [&](const ClosedCycleSolveResult& l, const std::string& prefix,
                         double t_local) {
    if (l.solve.status == SolverStatus::kInvalidOptions) {
      agg.status = l.solve.status;
      agg.message = prefix + " " + l.solve.message;
      return false;
    }
    for (CycleSolveStage st : l.stages) {
      st.name = prefix + st.name;
      out.stages.push_back(std::move(st));
    }
    internal::append_history(out, prefix, l.solve.history, t_local);
    agg.cost_evals += l.solve.cost_evals;
    agg.grad_evals += l.solve.grad_evals;
    agg.iterations += l.solve.iterations;
    if (is_usable(l.solve.status) && better_cycle(l.cycle, out.cycle)) {
      agg.status = l.solve.status;
      agg.message = global_name + " then " + prefix + " " + l.solve.message;
      agg.objective = l.solve.objective;
      agg.solution = l.solve.solution;
      out.cycle = l.cycle;
      improved = true;
    } else {
      agg.message += "; " + prefix + " kept the previous point (" + l.solve.message + ")";
    }
    return l.solve.status != SolverStatus::kUserStopped;
  };
  // One local phase from `from`.
  auto run_local = [&](const Vector& from, const std::string& prefix) {
    const double t_local = std::chrono::duration<double>(Clock::now() - start).count();
    return merge_local(solve_closed_cycle_nlp(ocp, controls, steps, from, local, o), prefix,
                       t_local);
  };
  bool go_on = first_local && global_ran ? merge_local(*first_local, "local:", 0.0)
                                         : run_local(agg.solution, "local:");
  // The local solve could not improve the global cycle (or close it, when the global phase ended
  // far from a closed cycle): the local solver also starts from the global phase's own start.
  if (go_on && (!improved || !out.cycle.feasible) && out.guess.size() == agg.solution.size() &&
      out.guess != agg.solution) {
    o.screening_starts = 0;  // the first local phase screened the same manoeuvres already
    run_local(out.guess, "local-from-guess:");
  }
  agg.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  return out;
}

}  // namespace updraft
