#include "updraft/solvers/nlp.hpp"

#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "internal.hpp"

namespace updraft {

const std::vector<int>& NlpProblem::hessian_rows() const {
  static const std::vector<int> kEmpty;
  return kEmpty;
}

const std::vector<int>& NlpProblem::hessian_cols() const {
  static const std::vector<int> kEmpty;
  return kEmpty;
}

void NlpProblem::hessian_values(const ConstVectorRef&, double, const ConstVectorRef&,
                                VectorRef) const {
  throw std::logic_error("NlpProblem::hessian_values is not implemented (has_hessian() is false)");
}

void NlpProblem::jacobian_and_hessian_values(const ConstVectorRef& x, double sigma,
                                             const ConstVectorRef& lambda, VectorRef jacobian,
                                             VectorRef hessian) const {
  jacobian_values(x, jacobian);
  hessian_values(x, sigma, lambda, hessian);
}

std::string NlpProblem::variable_name(int i) const { return "x[" + std::to_string(i) + "]"; }
std::string NlpProblem::constraint_name(int i) const { return "g[" + std::to_string(i) + "]"; }

double constraint_violation(const Bounds& bounds, const ConstVectorRef& g) {
  double worst = 0.0;
  for (int i = 0; i < g.size(); ++i) {
    if (std::isnan(g(i))) return std::numeric_limits<double>::infinity();
    worst = std::max(worst, std::max(bounds.lower(i) - g(i), g(i) - bounds.upper(i)));
  }
  return worst;
}

Matrix dense_jacobian(const NlpProblem& problem, const ConstVectorRef& x) {
  const auto& rows = problem.jacobian_rows();
  const auto& cols = problem.jacobian_cols();
  Vector values(static_cast<int>(rows.size()));
  problem.jacobian_values(x, values);
  Matrix jac = Matrix::Zero(problem.num_constraints(), problem.num_variables());
  for (size_t k = 0; k < rows.size(); ++k) jac(rows[k], cols[k]) += values(static_cast<int>(k));
  return jac;
}

// ---------------------------------------------------------------------------------------------
// Counting view.

class NlpSolveContext::CountingNlp : public NlpProblem {
 public:
  explicit CountingNlp(const NlpProblem& inner) : inner_(inner) {}
  int num_variables() const override { return inner_.num_variables(); }
  int num_constraints() const override { return inner_.num_constraints(); }
  const Bounds& variable_bounds() const override { return inner_.variable_bounds(); }
  const Bounds& constraint_bounds() const override { return inner_.constraint_bounds(); }
  double objective(const ConstVectorRef& x) const override {
    ++cost_evals_;
    return inner_.objective(x);
  }
  double objective_gradient(const ConstVectorRef& x, VectorRef g) const override {
    ++grad_evals_;
    return inner_.objective_gradient(x, g);
  }
  void constraints(const ConstVectorRef& x, VectorRef g) const override {
    inner_.constraints(x, g);
  }
  const std::vector<int>& jacobian_rows() const override { return inner_.jacobian_rows(); }
  const std::vector<int>& jacobian_cols() const override { return inner_.jacobian_cols(); }
  void jacobian_values(const ConstVectorRef& x, VectorRef v) const override {
    inner_.jacobian_values(x, v);
  }
  bool has_hessian() const override { return inner_.has_hessian(); }
  const std::vector<int>& hessian_rows() const override { return inner_.hessian_rows(); }
  const std::vector<int>& hessian_cols() const override { return inner_.hessian_cols(); }
  void hessian_values(const ConstVectorRef& x, double sigma, const ConstVectorRef& lambda,
                      VectorRef v) const override {
    inner_.hessian_values(x, sigma, lambda, v);
  }
  void jacobian_and_hessian_values(const ConstVectorRef& x, double sigma,
                                   const ConstVectorRef& lambda, VectorRef jacobian,
                                   VectorRef hessian) const override {
    inner_.jacobian_and_hessian_values(x, sigma, lambda, jacobian, hessian);
  }
  std::string variable_name(int i) const override { return inner_.variable_name(i); }
  std::string constraint_name(int i) const override { return inner_.constraint_name(i); }

  mutable long cost_evals_ = 0;
  mutable long grad_evals_ = 0;

 private:
  const NlpProblem& inner_;
};

NlpSolveContext::NlpSolveContext(const NlpProblem& problem, const CommonOptions& options,
                                 SolveContext* forward)
    : counting_(std::make_unique<CountingNlp>(problem)),
      options_(options),
      forward_(forward),
      start_(std::chrono::steady_clock::now()) {}

NlpSolveContext::~NlpSolveContext() = default;

const NlpProblem& NlpSolveContext::problem() const { return *counting_; }

double NlpSolveContext::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void NlpSolveContext::log(int level, const std::string& line) const {
  internal::write_log(options_, level, line);
}

bool NlpSolveContext::report(double objective, double violation, const std::string& phase) {
  if (forward_ != nullptr) {
    const bool go_on = forward_->report(objective, std::numeric_limits<double>::quiet_NaN(), phase);
    if (!go_on) {
      stopped_ = true;
      stop_status_ = forward_->stop_status();
    }
    return go_on;
  }
  IterationRecord record;
  record.iteration = static_cast<int>(history_.size());
  record.objective = objective;
  record.constraint_violation = violation;
  record.cost_evals = counting_->cost_evals_;
  record.grad_evals = counting_->grad_evals_;
  record.elapsed_s = elapsed_s();
  record.phase = phase;
  std::string detail;
  if (options_.verbosity >= 2) {
    std::ostringstream os;
    os.precision(12);
    os << "f = " << objective << " viol = " << violation;
    detail = os.str();
  }
  return internal::record_progress(options_, record, detail, history_, stopped_, stop_status_);
}

std::string NlpSolveContext::stop_message() const {
  return internal::stop_message(stopped_, stop_status_);
}

// ---------------------------------------------------------------------------------------------
// NlpSolver.

namespace {

std::string check_structure(const std::vector<int>& rows, const std::vector<int>& cols,
                            int num_rows, int num_cols, bool lower, const char* what) {
  std::ostringstream os;
  if (rows.size() != cols.size()) {
    os << what << " structure has " << rows.size() << " rows but " << cols.size() << " columns";
    return os.str();
  }
  for (size_t k = 0; k < rows.size(); ++k) {
    if (rows[k] < 0 || rows[k] >= num_rows || cols[k] < 0 || cols[k] >= num_cols ||
        (lower && cols[k] > rows[k])) {
      os << what << " entry " << k << " (" << rows[k] << ", " << cols[k] << ") is out of range"
         << (lower ? " or above the diagonal" : "");
      return os.str();
    }
  }
  return {};
}

std::string check_nlp(const NlpProblem& p, const Vector& guess) {
  std::ostringstream os;
  const int n = p.num_variables();
  const int m = p.num_constraints();
  if (n < 1 || m < 0) {
    os << "sizes must be n >= 1 and m >= 0, got n = " << n << ", m = " << m;
    return os.str();
  }
  std::string e = internal::check_bounds(p.variable_bounds(), n, "variable",
                                         [&](int i) { return p.variable_name(i); });
  if (e.empty())
    e = internal::check_bounds(p.constraint_bounds(), m, "constraint",
                               [&](int i) { return p.constraint_name(i); });
  if (e.empty()) e = check_structure(p.jacobian_rows(), p.jacobian_cols(), m, n, false, "Jacobian");
  if (e.empty() && p.has_hessian())
    e = check_structure(p.hessian_rows(), p.hessian_cols(), n, n, true, "Hessian");
  if (!e.empty()) return e;
  if (guess.size() != n) {
    os << "initial guess has size " << guess.size() << ", expected " << n;
    return os.str();
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(guess(i))) {
      os << "initial guess component " << p.variable_name(i) << " is not finite (" << guess(i)
         << ")";
      return os.str();
    }
  }
  return {};
}

// A box problem with a gradient as an NLP with m = 0.
class BoxAsNlp : public NlpProblem {
 public:
  explicit BoxAsNlp(const BoxProblem& box) : box_(box) {}
  int num_variables() const override { return box_.num_variables(); }
  int num_constraints() const override { return 0; }
  const Bounds& variable_bounds() const override { return box_.bounds(); }
  const Bounds& constraint_bounds() const override { return empty_; }
  double objective(const ConstVectorRef& x) const override { return box_.value(x); }
  double objective_gradient(const ConstVectorRef& x, VectorRef g) const override {
    return box_.value_and_gradient(x, g);
  }
  void constraints(const ConstVectorRef&, VectorRef) const override {}
  const std::vector<int>& jacobian_rows() const override { return none_; }
  const std::vector<int>& jacobian_cols() const override { return none_; }
  void jacobian_values(const ConstVectorRef&, VectorRef) const override {}
  std::string variable_name(int i) const override { return box_.variable_name(i); }

 private:
  const BoxProblem& box_;
  Bounds empty_ = Bounds::unbounded(0);
  std::vector<int> none_;
};

}  // namespace

std::string NlpSolver::check_problem(const BoxProblem& problem) const {
  if (!problem.has_gradient())
    return name() + " needs an exact gradient (wrap the problem in NumericDiffProblem)";
  return check_nlp_problem(BoxAsNlp(problem));
}

SolverResult NlpSolver::do_solve(const BoxProblem& problem, const Vector& guess,
                                 SolveContext& context) const {
  BoxAsNlp nlp(problem);
  return run(nlp, guess, &context);
}

SolverResult NlpSolver::solve(const NlpProblem& problem, const Vector& initial_guess) const {
  SolverResult result;
  result.solver_name = name();
  result.solution = initial_guess;
  const auto start = std::chrono::steady_clock::now();
  auto finish = [&](SolverResult r) {
    r.solver_name = name();
    r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  };
  try {
    common_options().validate();
    validate_options();
  } catch (const std::invalid_argument& e) {
    result.status = SolverStatus::kInvalidOptions;
    result.message = e.what();
    return finish(std::move(result));
  }
  std::string error = check_nlp(problem, initial_guess);
  if (error.empty()) error = check_nlp_problem(problem);
  if (!error.empty()) {
    result.status = SolverStatus::kInvalidProblem;
    result.message = error;
    return finish(std::move(result));
  }
  const Vector guess = project_onto_bounds(problem.variable_bounds(), initial_guess);
  result.solution = guess;
  try {
    result.objective = problem.objective(guess);
    Vector g(problem.num_constraints());
    problem.constraints(guess, g);
    if (!std::isfinite(result.objective) || !g.allFinite()) {
      result.status = SolverStatus::kInvalidProblem;
      result.message = "objective or constraints at the initial guess are not finite";
      return finish(std::move(result));
    }
  } catch (const std::exception& e) {
    result.status = SolverStatus::kEvaluationError;
    result.message = std::string("evaluation failed at the initial guess: ") + e.what();
    return finish(std::move(result));
  }
  SolverResult r = run(problem, guess, nullptr);
  if (guess != initial_guess) {
    const std::string note = "initial guess projected onto the bounds";
    r.message = r.message.empty() ? note : r.message + "; " + note;
  }
  r = finish(std::move(r));
  if (common_options().verbosity >= 1) {
    if (common_options().log_sink) {
      common_options().log_sink(r.brief_report());
    } else {
      std::cerr << r.brief_report() << '\n';
    }
  }
  return r;
}

SolverResult NlpSolver::run(const NlpProblem& problem, const Vector& guess,
                            SolveContext* forward) const {
  NlpSolveContext context(problem, common_options(), forward);
  SolverResult result;
  std::string failure;
  try {
    result = do_solve_nlp(context.problem(), guess, context);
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
  }
  if (result.solution.size() != guess.size()) result.solution = guess;
  result.solution = project_onto_bounds(problem.variable_bounds(), result.solution);
  // Final objective and violation at the returned point (not counted as solver evaluations).
  try {
    result.objective = problem.objective(result.solution);
    Vector g(problem.num_constraints());
    problem.constraints(result.solution, g);
    result.constraint_violation = constraint_violation(problem.constraint_bounds(), g);
  } catch (const std::exception& e) {
    if (is_usable(result.status)) {
      result.status = SolverStatus::kEvaluationError;
      result.message = std::string("evaluation failed at the solution: ") + e.what();
    }
  }
  if (is_usable(result.status) && !(std::isfinite(result.objective) &&
                                    result.constraint_violation <= feasibility_tolerance())) {
    std::ostringstream os;
    os.precision(6);
    os << "not feasible: constraint violation " << result.constraint_violation << " > "
       << feasibility_tolerance() << " (backend: " << result.message << ")";
    result.status = SolverStatus::kInfeasible;
    result.message = os.str();
  }
  result.cost_evals = context.counting_->cost_evals_;
  result.grad_evals = context.counting_->grad_evals_;
  result.history = std::move(context.history_);
  internal::close_history(result.history, result.objective, result.constraint_violation,
                          result.cost_evals, result.grad_evals, context.elapsed_s());
  return result;
}

}  // namespace updraft
