#include "updraft/solvers/nlp.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "solve_entry.hpp"
#include "updraft/solvers/internal.hpp"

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

double scaled_constraint_violation(const Bounds& bounds, const ConstVectorRef& g) {
  double worst = 0.0;
  for (int i = 0; i < g.size(); ++i) {
    if (std::isnan(g(i))) return std::numeric_limits<double>::infinity();
    const double below = bounds.lower(i) - g(i);
    const double above = g(i) - bounds.upper(i);
    if (below > 0.0) worst = std::max(worst, below / std::max(1.0, std::abs(bounds.lower(i))));
    if (above > 0.0) worst = std::max(worst, above / std::max(1.0, std::abs(bounds.upper(i))));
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

bool NlpSolveContext::report(double objective, double violation, const std::string& phase,
                             double dual_infeasibility, double step_size, double regularization) {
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
  record.dual_infeasibility = dual_infeasibility;
  record.step_size = step_size;
  record.regularization = regularization;
  return internal::record_progress(options_, record, "f", nullptr, violation, history_, stopped_,
                                   stop_status_);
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

// The problem in its free variables (lower < upper) only, the fixed ones (lower == upper) held at
// their value: what NlpSolver::run hands the backend when some, not all, variables are fixed.
// Derivative structures are the full problem's restricted to free columns (and rows), in their
// order, renumbered. Evaluations use one mutable workspace, as the solving thread is the only one.
class ReducedNlp : public NlpProblem {
 public:
  explicit ReducedNlp(const NlpProblem& full)
      : full_(full), x_(full.variable_bounds().lower), gradient_(full.num_variables()) {
    const Bounds& vb = full.variable_bounds();
    const int n = full.num_variables();
    std::vector<int> reduced_index(n, -1);
    for (int i = 0; i < n; ++i) {
      if (vb.lower(i) == vb.upper(i)) continue;
      reduced_index[i] = static_cast<int>(free_.size());
      free_.push_back(i);
    }
    const int nr = num_variables();
    bounds_ = Bounds{Vector(nr), Vector(nr)};
    for (int k = 0; k < nr; ++k) {
      bounds_.lower(k) = vb.lower(free_[k]);
      bounds_.upper(k) = vb.upper(free_[k]);
    }
    const auto& jr = full.jacobian_rows();
    const auto& jc = full.jacobian_cols();
    for (std::size_t k = 0; k < jr.size(); ++k) {
      if (reduced_index[jc[k]] < 0) continue;
      jacobian_kept_.push_back(static_cast<int>(k));
      jacobian_rows_.push_back(jr[k]);
      jacobian_cols_.push_back(reduced_index[jc[k]]);
    }
    jacobian_full_.resize(static_cast<int>(jr.size()));
    if (full.has_hessian()) {
      const auto& hr = full.hessian_rows();
      const auto& hc = full.hessian_cols();
      for (std::size_t k = 0; k < hr.size(); ++k) {
        if (reduced_index[hr[k]] < 0 || reduced_index[hc[k]] < 0) continue;
        hessian_kept_.push_back(static_cast<int>(k));
        hessian_rows_.push_back(reduced_index[hr[k]]);  // monotone: stays in the lower triangle
        hessian_cols_.push_back(reduced_index[hc[k]]);
      }
      hessian_full_.resize(static_cast<int>(hr.size()));
    }
  }

  // The full point: the fixed values with `x` (size num_variables()) in the free places.
  Vector expand(const ConstVectorRef& x) const {
    Vector full = full_.variable_bounds().lower;
    for (int k = 0; k < num_variables(); ++k) full(free_[k]) = x(k);
    return full;
  }
  // The free components of a full point.
  Vector reduce(const ConstVectorRef& full) const {
    Vector x(num_variables());
    for (int k = 0; k < num_variables(); ++k) x(k) = full(free_[k]);
    return x;
  }

  int num_variables() const override { return static_cast<int>(free_.size()); }
  int num_constraints() const override { return full_.num_constraints(); }
  const Bounds& variable_bounds() const override { return bounds_; }
  const Bounds& constraint_bounds() const override { return full_.constraint_bounds(); }
  double objective(const ConstVectorRef& x) const override { return full_.objective(at(x)); }
  double objective_gradient(const ConstVectorRef& x, VectorRef gradient) const override {
    const double f = full_.objective_gradient(at(x), gradient_);
    for (int k = 0; k < num_variables(); ++k) gradient(k) = gradient_(free_[k]);
    return f;
  }
  void constraints(const ConstVectorRef& x, VectorRef g) const override {
    full_.constraints(at(x), g);
  }
  const std::vector<int>& jacobian_rows() const override { return jacobian_rows_; }
  const std::vector<int>& jacobian_cols() const override { return jacobian_cols_; }
  void jacobian_values(const ConstVectorRef& x, VectorRef values) const override {
    full_.jacobian_values(at(x), jacobian_full_);
    gather(jacobian_full_, jacobian_kept_, values);
  }
  bool has_hessian() const override { return full_.has_hessian(); }
  const std::vector<int>& hessian_rows() const override { return hessian_rows_; }
  const std::vector<int>& hessian_cols() const override { return hessian_cols_; }
  void hessian_values(const ConstVectorRef& x, double sigma, const ConstVectorRef& lambda,
                      VectorRef values) const override {
    full_.hessian_values(at(x), sigma, lambda, hessian_full_);
    gather(hessian_full_, hessian_kept_, values);
  }
  void jacobian_and_hessian_values(const ConstVectorRef& x, double sigma,
                                   const ConstVectorRef& lambda, VectorRef jacobian,
                                   VectorRef hessian) const override {
    full_.jacobian_and_hessian_values(at(x), sigma, lambda, jacobian_full_, hessian_full_);
    gather(jacobian_full_, jacobian_kept_, jacobian);
    gather(hessian_full_, hessian_kept_, hessian);
  }
  std::string variable_name(int i) const override { return full_.variable_name(free_[i]); }
  std::string constraint_name(int i) const override { return full_.constraint_name(i); }

 private:
  // The workspace full point at `x`.
  const Vector& at(const ConstVectorRef& x) const {
    for (int k = 0; k < num_variables(); ++k) x_(free_[k]) = x(k);
    return x_;
  }
  static void gather(const Vector& full, const std::vector<int>& kept, VectorRef values) {
    for (std::size_t k = 0; k < kept.size(); ++k) values(static_cast<int>(k)) = full(kept[k]);
  }

  const NlpProblem& full_;
  std::vector<int> free_;  // full index of each free variable, increasing
  Bounds bounds_;
  std::vector<int> jacobian_rows_, jacobian_cols_, jacobian_kept_;
  std::vector<int> hessian_rows_, hessian_cols_, hessian_kept_;
  mutable Vector x_;  // fixed components at their value; free ones overwritten per evaluation
  mutable Vector gradient_;
  mutable Vector jacobian_full_;
  mutable Vector hessian_full_;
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
  const auto start = internal::SolveClock::now();
  auto finish = [&](SolverResult r) { return internal::finished_result(std::move(r), name(), start); };
  const auto problem_error = [&] {
    std::string error = check_nlp(problem, initial_guess);
    return error.empty() ? check_nlp_problem(problem) : error;
  };
  if (auto refused =
          internal::refused_result(name(), options_error(), problem_error, initial_guess, start)) {
    return *refused;
  }
  SolverResult result;
  result.solver_name = name();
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
  // Step 4 of solve(): the backend sees the free variables only.
  const Bounds& vb = problem.variable_bounds();
  const int num_fixed = static_cast<int>((vb.lower.array() == vb.upper.array()).count());
  std::unique_ptr<ReducedNlp> reduced;
  if (num_fixed > 0 && num_fixed < problem.num_variables())
    reduced = std::make_unique<ReducedNlp>(problem);
  const NlpProblem& backend_problem = reduced ? *reduced : problem;
  const Vector backend_guess = reduced ? reduced->reduce(guess) : guess;
  NlpSolveContext context(backend_problem, common_options(), forward);
  SolverResult result;
  std::string failure;
  if (num_fixed == problem.num_variables()) {
    result.status = SolverStatus::kConverged;
    result.message = "every variable is fixed (lower == upper): no backend run";
    result.solution = guess;
  } else {
    try {
      result = do_solve_nlp(context.problem(), backend_guess, context);
    } catch (const std::exception& e) {
      failure = e.what();
    } catch (...) {
      failure = "unknown exception";
    }
  }
  if (!failure.empty()) {
    result = SolverResult{};
    result.status = SolverStatus::kEvaluationError;
    result.message = "evaluation failed: " + failure;
    result.solution = backend_guess;
  }
  if (result.solution.size() != backend_guess.size()) result.solution = backend_guess;
  if (reduced) result.solution = reduced->expand(result.solution);
  result.solution = project_onto_bounds(problem.variable_bounds(), result.solution);
  // Final objective and violation at the returned point (not counted as solver evaluations), and
  // the one feasibility verdict (step 5 of solve()), whatever the backend.
  internal::evaluate_and_judge(problem, feasibility_tolerance(), "the solution", "not feasible",
                               result);
  result.cost_evals = context.counting_->cost_evals_;
  result.grad_evals = context.counting_->grad_evals_;
  result.history = std::move(context.history_);
  internal::close_history(result.history, result.objective, result.constraint_violation,
                          result.cost_evals, result.grad_evals, context.elapsed_s());
  return result;
}

namespace internal {

void evaluate_and_judge(const NlpProblem& problem, double feasibility_tolerance, const char* point,
                        const char* verdict, SolverResult& result) {
  double scaled_violation = std::numeric_limits<double>::quiet_NaN();
  try {
    result.objective = problem.objective(result.solution);
    Vector g(problem.num_constraints());
    problem.constraints(result.solution, g);
    result.constraint_violation = constraint_violation(problem.constraint_bounds(), g);
    scaled_violation = scaled_constraint_violation(problem.constraint_bounds(), g);
  } catch (const std::exception& e) {
    if (is_usable(result.status)) {
      result.status = SolverStatus::kEvaluationError;
      result.message = std::string("evaluation failed at ") + point + ": " + e.what();
    }
    return;
  }
  if (is_usable(result.status) &&
      !(std::isfinite(result.objective) && scaled_violation <= feasibility_tolerance)) {
    std::ostringstream os;
    os.precision(6);
    os << verdict << ": scaled constraint violation " << scaled_violation << " > "
       << "CommonOptions.feasibility_tolerance " << feasibility_tolerance
       << " (absolute violation " << result.constraint_violation << "; backend: " << result.message
       << ")";
    result.status = SolverStatus::kInfeasible;
    result.message = os.str();
  }
}

}  // namespace internal

}  // namespace updraft
