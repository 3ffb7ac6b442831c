#include "updraft/solvers/solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "solve_entry.hpp"
#include "updraft/solvers/internal.hpp"

namespace updraft {

bool is_usable(SolverStatus status) {
  switch (status) {
    case SolverStatus::kConverged:
    case SolverStatus::kBudgetExhausted:
    case SolverStatus::kTimeLimitReached:
    case SolverStatus::kStalled:
    case SolverStatus::kLineSearchFailed:
    case SolverStatus::kUserStopped:
      return true;
    case SolverStatus::kInvalidOptions:
    case SolverStatus::kInvalidProblem:
    case SolverStatus::kEvaluationError:
    case SolverStatus::kInfeasible:
    case SolverStatus::kBackendError:
      return false;
  }
  return false;
}

const char* to_string(SolverStatus status) {
  switch (status) {
    case SolverStatus::kConverged:
      return "CONVERGED";
    case SolverStatus::kBudgetExhausted:
      return "BUDGET_EXHAUSTED";
    case SolverStatus::kTimeLimitReached:
      return "TIME_LIMIT_REACHED";
    case SolverStatus::kStalled:
      return "STALLED";
    case SolverStatus::kLineSearchFailed:
      return "LINE_SEARCH_FAILED";
    case SolverStatus::kUserStopped:
      return "USER_STOPPED";
    case SolverStatus::kInvalidOptions:
      return "INVALID_OPTIONS";
    case SolverStatus::kInvalidProblem:
      return "INVALID_PROBLEM";
    case SolverStatus::kEvaluationError:
      return "EVALUATION_ERROR";
    case SolverStatus::kInfeasible:
      return "INFEASIBLE";
    case SolverStatus::kBackendError:
      return "BACKEND_ERROR";
  }
  return "UNKNOWN";
}

void CommonOptions::validate() const {
  internal::require(verbosity >= 0, "CommonOptions.verbosity", ">= 0", verbosity);
  internal::require(max_wall_time_s > 0.0, "CommonOptions.max_wall_time_s", "> 0", max_wall_time_s);
  internal::require(warm_start_max_iterations >= -1, "CommonOptions.warm_start_max_iterations",
                    ">= -1", warm_start_max_iterations);
  internal::require(max_iterations >= -1, "CommonOptions.max_iterations", ">= -1",
                    max_iterations);
  internal::require(std::isfinite(feasibility_tolerance) && feasibility_tolerance > 0.0,
                    "CommonOptions.feasibility_tolerance", "finite and > 0", feasibility_tolerance);
}

std::string SolverResult::brief_report() const {
  std::ostringstream os;
  os.precision(10);
  os << solver_name << ": " << to_string(status);
  if (!message.empty()) os << " (" << message << ")";
  os << ", objective = " << objective << ", iterations = " << iterations
     << ", cost evals = " << cost_evals << ", gradient evals = " << grad_evals
     << ", time = " << wall_time_s << " s";
  if (!backend_status_name.empty()) {
    os << ", constraint violation = " << constraint_violation
       << ", backend = " << backend_status_name << " (" << backend_status << ")";
  }
  return os.str();
}

// Forwards to the user's problem and counts the calls (atomics: PSO evaluates concurrently).
class SolveContext::CountingProblem : public BoxProblem {
 public:
  explicit CountingProblem(const BoxProblem& inner) : inner_(inner) {}
  int num_variables() const override { return inner_.num_variables(); }
  const Bounds& bounds() const override { return inner_.bounds(); }
  double value(const ConstVectorRef& v) const override {
    cost_evals_.fetch_add(1, std::memory_order_relaxed);
    return inner_.value(v);
  }
  double value_and_gradient(const ConstVectorRef& v, VectorRef g) const override {
    grad_evals_.fetch_add(1, std::memory_order_relaxed);
    return inner_.value_and_gradient(v, g);
  }
  bool has_gradient() const override { return inner_.has_gradient(); }
  std::string variable_name(int i) const override { return inner_.variable_name(i); }

  long cost_evals() const { return cost_evals_.load(); }
  long grad_evals() const { return grad_evals_.load(); }

 private:
  const BoxProblem& inner_;
  mutable std::atomic<long> cost_evals_{0};
  mutable std::atomic<long> grad_evals_{0};
};

SolveContext::SolveContext(const BoxProblem& problem, const CommonOptions& options)
    : counting_(std::make_unique<CountingProblem>(problem)),
      options_(options),
      start_(std::chrono::steady_clock::now()) {}

SolveContext::~SolveContext() = default;

const BoxProblem& SolveContext::problem() const { return *counting_; }

double SolveContext::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

long SolveContext::cost_evals() const { return counting_->cost_evals(); }
long SolveContext::grad_evals() const { return counting_->grad_evals(); }

void SolveContext::log(int level, const std::string& line) const {
  internal::write_log(options_, level, line);
}

bool SolveContext::report(double objective, double projected_gradient_norm,
                          const std::string& phase) {
  IterationRecord record;
  record.iteration = static_cast<int>(history_.size());
  record.objective = objective;
  record.projected_gradient_norm = projected_gradient_norm;
  record.cost_evals = cost_evals();
  record.grad_evals = grad_evals();
  record.elapsed_s = elapsed_s();
  record.phase = phase;
  return internal::record_progress(options_, record, "J", "|pg|", projected_gradient_norm, history_, stopped_,
                                   stop_status_);
}

std::string SolveContext::stop_message() const {
  return internal::stop_message(stopped_, stop_status_);
}

std::string format_iteration(const IterationRecord& r) {
  auto field = [](double v, const char* format) {
    if (std::isnan(v)) return std::string("-");
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), format, v);
    return std::string(buffer);
  };
  char head[96];
  std::snprintf(head, sizeof(head), "[%s] iter %5d  f = ", r.phase.c_str(), r.iteration);
  return head + field(r.objective, "%.8e") + "  inf_pr = " + field(r.constraint_violation, "%.1e") +
         "  inf_du = " + field(r.dual_infeasibility, "%.1e") +
         "  step = " + field(r.step_size, "%.1e") + "  reg = " + field(r.regularization, "%.1e");
}

std::vector<IterationRecord> thin_history(const std::vector<IterationRecord>& history,
                                          int max_records) {
  const std::size_t cap = static_cast<std::size_t>(std::max(2, max_records));
  if (history.size() <= cap) return history;
  const std::size_t k = (history.size() - 1 + cap - 2) / (cap - 1);
  std::vector<IterationRecord> kept;
  for (std::size_t i = 0; i < history.size() - 1; i += k) kept.push_back(history[i]);
  kept.push_back(history.back());
  return kept;
}

namespace internal {

void close_history(std::vector<IterationRecord>& history, double objective, double violation,
                   long cost_evals, long grad_evals, double elapsed_s) {
  if (history.empty()) return;
  const IterationRecord& last = history.back();
  if (last.cost_evals == cost_evals && last.grad_evals == grad_evals) return;
  IterationRecord record;
  record.iteration = static_cast<int>(history.size());
  record.objective = objective;
  record.constraint_violation = violation;
  record.cost_evals = cost_evals;
  record.grad_evals = grad_evals;
  record.elapsed_s = elapsed_s;
  record.phase = last.phase;
  history.push_back(std::move(record));
}

bool record_progress(const CommonOptions& options, const IterationRecord& record,
                     const char* objective_label, const char* measure_label, double measure,
                     std::vector<IterationRecord>& history, bool& stopped,
                     SolverStatus& stop_status) {
  history.push_back(record);
  if (options.verbosity >= 2 && measure_label == nullptr) {
    write_log(options, 2, format_iteration(record));
  } else if (options.verbosity >= 2) {
    std::ostringstream os;
    os.precision(12);
    os << "[" << record.phase << "] record " << record.iteration << " " << objective_label
       << " = " << record.objective << " " << measure_label << " = " << measure
       << " evals = " << record.cost_evals << "/" << record.grad_evals
       << " t = " << record.elapsed_s << " s";
    write_log(options, 2, os.str());
  }
  if (stopped) return false;
  if (options.callback && !options.callback(history.back())) {
    stopped = true;
    stop_status = SolverStatus::kUserStopped;
    return false;
  }
  if (record.elapsed_s > options.max_wall_time_s) {
    stopped = true;
    stop_status = SolverStatus::kTimeLimitReached;
    return false;
  }
  return true;
}

std::string check_bounds(const Bounds& b, int size, const std::string& what,
                         const std::function<std::string(int)>& name) {
  const std::string qualifier = what.empty() ? "" : what + " ";
  std::ostringstream os;
  if (b.lower.size() != size || b.upper.size() != size) {
    os << qualifier << "bounds have sizes " << b.lower.size() << "/" << b.upper.size()
       << ", expected " << size;
    return os.str();
  }
  const double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < size; ++i) {
    if (std::isnan(b.lower(i)) || std::isnan(b.upper(i)) || b.lower(i) > b.upper(i) ||
        b.lower(i) == inf || b.upper(i) == -inf) {
      os << "inconsistent " << qualifier << "bounds for " << name(i) << ": [" << b.lower(i) << ", "
         << b.upper(i) << "]";
      return os.str();
    }
  }
  return {};
}

std::string stop_message(bool stopped, SolverStatus stop_status) {
  if (!stopped) return {};
  return stop_status == SolverStatus::kUserStopped ? "stopped by the progress callback"
                                                   : "wall-time limit reached";
}

void write_log(const CommonOptions& options, int level, const std::string& line) {
  if (options.verbosity < level) return;
  if (options.log_sink) {
    options.log_sink(line);
  } else {
    std::cerr << line << '\n';
  }
}

}  // namespace internal

namespace {

// Empty if the problem and guess are acceptable, else the reason.
std::string check_basic(const BoxProblem& problem, const Vector& guess) {
  std::ostringstream os;
  const int n = problem.num_variables();
  if (n < 1) {
    os << "num_variables must be >= 1, got " << n;
    return os.str();
  }
  const std::string bounds_error = internal::check_bounds(
      problem.bounds(), n, "", [&](int i) { return problem.variable_name(i); });
  if (!bounds_error.empty()) return bounds_error;
  if (guess.size() != n) {
    os << "initial guess has size " << guess.size() << ", expected " << n;
    return os.str();
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(guess[i])) {
      os << "initial guess component " << problem.variable_name(i) << " is not finite (" << guess[i]
         << ")";
      return os.str();
    }
  }
  return {};
}

}  // namespace

std::string Solver::options_error() const {
  try {
    common_.validate();
    validate_options();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return {};
}

SolverResult Solver::solve(const BoxProblem& problem, const Vector& initial_guess) const {
  const auto start = internal::SolveClock::now();
  auto finish = [&](SolverResult r) { return internal::finished_result(std::move(r), name(), start); };
  const auto problem_error = [&] {
    std::string error = check_basic(problem, initial_guess);
    return error.empty() ? check_problem(problem) : error;
  };
  if (auto refused =
          internal::refused_result(name(), options_error(), problem_error, initial_guess, start)) {
    return *refused;
  }
  SolverResult result;
  result.solver_name = name();

  const Bounds& bounds = problem.bounds();
  Vector guess = project_onto_bounds(bounds, initial_guess);
  std::string note;
  if (guess != initial_guess) note = "initial guess projected onto the bounds";
  result.solution = guess;

  SolveContext context(problem, common_);
  try {
    context.initial_objective_ = context.problem().value(guess);
  } catch (const std::exception& e) {
    result.status = SolverStatus::kEvaluationError;
    result.message = std::string("evaluation failed at the initial guess: ") + e.what();
    result.cost_evals = context.cost_evals();
    return finish(std::move(result));
  } catch (...) {
    result.status = SolverStatus::kEvaluationError;
    result.message = "evaluation failed at the initial guess: unknown exception";
    result.cost_evals = context.cost_evals();
    return finish(std::move(result));
  }
  if (!std::isfinite(context.initial_objective_)) {
    std::ostringstream os;
    os << "objective at the initial guess is not finite (" << context.initial_objective_ << ")";
    result.status = SolverStatus::kInvalidProblem;
    result.message = os.str();
    result.objective = context.initial_objective_;
    result.cost_evals = context.cost_evals();
    return finish(std::move(result));
  }

  std::string failure;
  try {
    SolverResult r = do_solve(context.problem(), guess, context);
    result = std::move(r);
  } catch (const std::exception& e) {
    failure = e.what();
  } catch (...) {
    failure = "unknown exception";
  }
  if (!failure.empty()) {
    result = SolverResult{};
    result.status = SolverStatus::kEvaluationError;
    result.message = "evaluation failed: " + failure;
    result.solution = guess;
    result.objective = context.initial_objective_;
  }
  if (!note.empty()) result.message = result.message.empty() ? note : result.message + "; " + note;
  result.cost_evals = context.cost_evals();
  result.grad_evals = context.grad_evals();
  result.history = std::move(context.history_);
  internal::close_history(result.history, result.objective,
                          std::numeric_limits<double>::quiet_NaN(), result.cost_evals,
                          result.grad_evals, context.elapsed_s());
  result = finish(std::move(result));
  context.log(1, result.brief_report());
  return result;
}

}  // namespace updraft
