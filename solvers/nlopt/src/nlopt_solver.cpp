#include "updraft/solvers/nlopt_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <sstream>
#include <stdexcept>

#include "updraft/solvers/internal.hpp"

namespace updraft {

namespace {

struct AlgorithmInfo {
  const char* name;
  nlopt::algorithm algorithm;
  bool equality;
  bool inequality;
  bool finite_bounds;
  bool gradient;
};

const AlgorithmInfo kAlgorithms[] = {
    {"slsqp", nlopt::LD_SLSQP, true, true, false, true},
    {"mma", nlopt::LD_MMA, false, true, false, true},
    {"ccsaq", nlopt::LD_CCSAQ, false, true, false, true},
    {"lbfgs", nlopt::LD_LBFGS, false, false, false, true},
    {"cobyla", nlopt::LN_COBYLA, true, true, false, false},
    {"bobyqa", nlopt::LN_BOBYQA, false, false, false, false},
    {"isres", nlopt::GN_ISRES, true, true, true, false},
    {"crs2", nlopt::GN_CRS2_LM, false, false, true, false},
    {"direct", nlopt::GN_DIRECT_L, false, false, true, false},
    {"mlsl", nlopt::G_MLSL_LDS, false, false, true, true},
};

const AlgorithmInfo* find_algorithm(const std::string& name) {
  for (const auto& a : kAlgorithms)
    if (name == a.name) return &a;
  return nullptr;
}

std::string joined_names() {
  std::string s;
  for (const auto& a : kAlgorithms) s += (s.empty() ? "" : ", ") + std::string(a.name);
  return s;
}

const char* result_name(int r) {
  switch (r) {
    case NLOPT_SUCCESS:
      return "NLOPT_SUCCESS";
    case NLOPT_STOPVAL_REACHED:
      return "NLOPT_STOPVAL_REACHED";
    case NLOPT_FTOL_REACHED:
      return "NLOPT_FTOL_REACHED";
    case NLOPT_XTOL_REACHED:
      return "NLOPT_XTOL_REACHED";
    case NLOPT_MAXEVAL_REACHED:
      return "NLOPT_MAXEVAL_REACHED";
    case NLOPT_MAXTIME_REACHED:
      return "NLOPT_MAXTIME_REACHED";
    case NLOPT_FAILURE:
      return "NLOPT_FAILURE";
    case NLOPT_INVALID_ARGS:
      return "NLOPT_INVALID_ARGS";
    case NLOPT_OUT_OF_MEMORY:
      return "NLOPT_OUT_OF_MEMORY";
    case NLOPT_ROUNDOFF_LIMITED:
      return "NLOPT_ROUNDOFF_LIMITED";
    case NLOPT_FORCED_STOP:
      return "NLOPT_FORCED_STOP";
  }
  return "NLOPT_UNKNOWN";
}

// One NLopt inequality (sign (g_row - bound) <= 0) or equality (g_row - bound = 0) row.
struct Row {
  int row;
  double sign;
  double bound;
};

// Callback data: the problem, the row lists, a cache of g and its dense Jacobian at the last x.
struct Callbacks {
  const NlpProblem* problem = nullptr;
  NlpSolveContext* context = nullptr;
  std::vector<Row> inequalities, equalities;
  std::string error;
  bool user_stop = false;
  int evaluations = 0;
  Vector cache_x, cache_g;
  Matrix cache_jac;
  bool cache_has_jac = false;

  void refresh(const double* x, int n, bool need_jac) {
    Eigen::Map<const Vector> xm(x, n);
    const bool same = cache_x.size() == n && cache_x == xm;
    if (same && (cache_has_jac || !need_jac)) return;
    cache_x = xm;
    cache_g.resize(problem->num_constraints());
    problem->constraints(cache_x, cache_g);
    cache_has_jac = need_jac;
    if (need_jac) cache_jac = dense_jacobian(*problem, cache_x);
  }

  template <class F>
  auto guarded(F&& f) {
    try {
      return f();
    } catch (const nlopt::forced_stop&) {
      throw;
    } catch (const std::exception& e) {
      if (error.empty()) error = e.what();
    } catch (...) {
      if (error.empty()) error = "unknown exception";
    }
    throw nlopt::forced_stop();
  }
};

double objective_cb(unsigned n, const double* x, double* grad, void* data) {
  auto* cb = static_cast<Callbacks*>(data);
  return cb->guarded([&] {
    Eigen::Map<const Vector> xm(x, n);
    double f;
    if (grad != nullptr) {
      Eigen::Map<Vector> g(grad, n);
      f = cb->problem->objective_gradient(xm, g);
    } else {
      f = cb->problem->objective(xm);
    }
    ++cb->evaluations;
    if (!cb->context->report(f, std::numeric_limits<double>::quiet_NaN(), "nlopt")) {
      cb->user_stop = true;
      throw nlopt::forced_stop();
    }
    return f;
  });
}

void rows_cb(const std::vector<Row>& rows, Callbacks* cb, unsigned m, double* result, unsigned n,
             const double* x, double* grad) {
  cb->guarded([&] {
    cb->refresh(x, static_cast<int>(n), grad != nullptr);
    for (unsigned i = 0; i < m; ++i) {
      const Row& r = rows[i];
      result[i] = r.sign * (cb->cache_g(r.row) - r.bound);
      if (grad != nullptr) {
        for (unsigned j = 0; j < n; ++j) grad[i * n + j] = r.sign * cb->cache_jac(r.row, j);
      }
    }
    return 0;
  });
}

void inequality_cb(unsigned m, double* result, unsigned n, const double* x, double* grad,
                   void* data) {
  auto* cb = static_cast<Callbacks*>(data);
  rows_cb(cb->inequalities, cb, m, result, n, x, grad);
}

void equality_cb(unsigned m, double* result, unsigned n, const double* x, double* grad,
                 void* data) {
  auto* cb = static_cast<Callbacks*>(data);
  rows_cb(cb->equalities, cb, m, result, n, x, grad);
}

}  // namespace

const std::vector<std::string>& nlopt_algorithm_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& a : kAlgorithms) v.emplace_back(a.name);
    return v;
  }();
  return names;
}

void NloptOptions::validate() const {
  const std::string expected = "one of " + joined_names();
  internal::require(find_algorithm(algorithm) != nullptr, "NloptOptions.algorithm",
                    expected.c_str(), "'" + algorithm + "'");
  const AlgorithmInfo* local = find_algorithm(local_algorithm);
  internal::require(
      local != nullptr && !local->finite_bounds && !local->equality && !local->inequality,
      "NloptOptions.local_algorithm", "one of lbfgs, bobyqa", "'" + local_algorithm + "'");
  internal::require(relative_tolerance >= 0.0, "NloptOptions.relative_tolerance", ">= 0",
                    relative_tolerance);
  internal::require(absolute_tolerance >= 0.0, "NloptOptions.absolute_tolerance", ">= 0",
                    absolute_tolerance);
  internal::require(x_relative_tolerance >= 0.0, "NloptOptions.x_relative_tolerance", ">= 0",
                    x_relative_tolerance);
  internal::require(constraint_tolerance > 0.0, "NloptOptions.constraint_tolerance", "> 0",
                    constraint_tolerance);
  internal::require(max_evaluations >= 1, "NloptOptions.max_evaluations", ">= 1", max_evaluations);
  internal::require(population >= 0, "NloptOptions.population", ">= 0", population);
  internal::require(local_max_evaluations >= 1, "NloptOptions.local_max_evaluations", ">= 1",
                    local_max_evaluations);
}

std::string NloptSolver::check_nlp_problem(const NlpProblem& problem) const {
  const AlgorithmInfo* a = find_algorithm(options_.algorithm);
  if (a == nullptr) return "unknown NLopt algorithm '" + options_.algorithm + "'";
  const Bounds& cb = problem.constraint_bounds();
  int eq = 0, ineq = 0;
  for (int i = 0; i < problem.num_constraints(); ++i) {
    if (cb.lower(i) == cb.upper(i)) {
      ++eq;
    } else {
      ineq += std::isfinite(cb.lower(i)) + std::isfinite(cb.upper(i));
    }
  }
  std::ostringstream os;
  if (eq > 0 && !a->equality) {
    os << name() << " handles no equality constraints, the problem has " << eq
       << (a->inequality ? " (use slsqp, cobyla or isres)"
                         : " (penalize them, e.g. with PenaltyOcp, or use slsqp)");
    return os.str();
  }
  if (ineq > 0 && !a->inequality) {
    os << name() << " handles no inequality constraints, the problem has " << ineq
       << " (penalize them, e.g. with PenaltyOcp, or use slsqp)";
    return os.str();
  }
  if (a->finite_bounds) {
    const Bounds& vb = problem.variable_bounds();
    for (int i = 0; i < problem.num_variables(); ++i) {
      if (!std::isfinite(vb.lower(i)) || !std::isfinite(vb.upper(i))) {
        return name() + " needs finite variable bounds; " + problem.variable_name(i) +
               " is unbounded";
      }
    }
  }
  return {};
}

SolverResult NloptSolver::do_solve_nlp(const NlpProblem& problem, const Vector& guess,
                                       NlpSolveContext& context) const {
  const AlgorithmInfo* a = find_algorithm(options_.algorithm);
  const int n = problem.num_variables();
  SolverResult result;
  result.solution = guess;

  Callbacks cb;
  cb.problem = &problem;
  cb.context = &context;
  const Bounds& cbounds = problem.constraint_bounds();
  for (int i = 0; i < problem.num_constraints(); ++i) {
    const double lo = cbounds.lower(i), hi = cbounds.upper(i);
    if (lo == hi) {
      cb.equalities.push_back({i, 1.0, hi});
    } else {
      if (std::isfinite(hi)) cb.inequalities.push_back({i, 1.0, hi});
      if (std::isfinite(lo)) cb.inequalities.push_back({i, -1.0, lo});
    }
  }

  nlopt::opt opt(a->algorithm, static_cast<unsigned>(n));
  const Bounds& vb = problem.variable_bounds();
  opt.set_lower_bounds(std::vector<double>(vb.lower.data(), vb.lower.data() + n));
  opt.set_upper_bounds(std::vector<double>(vb.upper.data(), vb.upper.data() + n));
  opt.set_min_objective(objective_cb, &cb);
  if (!cb.inequalities.empty()) {
    opt.add_inequality_mconstraint(
        inequality_cb, &cb,
        std::vector<double>(cb.inequalities.size(), options_.constraint_tolerance));
  }
  if (!cb.equalities.empty()) {
    opt.add_equality_mconstraint(
        equality_cb, &cb, std::vector<double>(cb.equalities.size(), options_.constraint_tolerance));
  }
  opt.set_ftol_rel(options_.relative_tolerance);
  opt.set_ftol_abs(options_.absolute_tolerance);
  opt.set_xtol_rel(options_.x_relative_tolerance);
  opt.set_maxeval(context.options().max_iterations >= 0  // NLopt's 0 would mean no limit
                      ? std::max(1, std::min(options_.max_evaluations,
                                             context.options().max_iterations))
                      : options_.max_evaluations);
  if (std::isfinite(context.options().max_wall_time_s))
    opt.set_maxtime(context.options().max_wall_time_s);
  if (options_.population > 0) opt.set_population(static_cast<unsigned>(options_.population));
  if (a->algorithm == nlopt::G_MLSL_LDS) {
    nlopt::opt local(find_algorithm(options_.local_algorithm)->algorithm, static_cast<unsigned>(n));
    local.set_ftol_rel(options_.relative_tolerance);
    local.set_xtol_rel(options_.x_relative_tolerance);
    local.set_maxeval(options_.local_max_evaluations);
    opt.set_local_optimizer(local);
  }
  nlopt::srand(options_.seed);

  std::vector<double> x(guess.data(), guess.data() + n);
  double f = std::numeric_limits<double>::quiet_NaN();
  nlopt::result r = nlopt::FAILURE;
  std::string what;
  try {
    r = opt.optimize(x, f);
  } catch (const nlopt::forced_stop&) {
    r = nlopt::FORCED_STOP;
  } catch (const nlopt::roundoff_limited&) {
    r = nlopt::ROUNDOFF_LIMITED;
  } catch (const std::invalid_argument& e) {
    r = nlopt::INVALID_ARGS;
    what = e.what();
  } catch (const std::bad_alloc&) {
    r = nlopt::OUT_OF_MEMORY;
  } catch (const std::runtime_error& e) {
    r = nlopt::FAILURE;
    what = e.what();
  }

  result.backend_status = static_cast<int>(r);
  result.backend_status_name = result_name(static_cast<int>(r));
  result.iterations = cb.evaluations;
  result.message = "NLopt: " + result.backend_status_name;
  if (!what.empty()) result.message += " (" + what + ")";
  switch (r) {
    case nlopt::SUCCESS:
    case nlopt::STOPVAL_REACHED:
    case nlopt::FTOL_REACHED:
    case nlopt::XTOL_REACHED:
      result.status = SolverStatus::kConverged;
      break;
    case nlopt::MAXEVAL_REACHED:
      result.status = SolverStatus::kBudgetExhausted;
      break;
    case nlopt::MAXTIME_REACHED:
      result.status = SolverStatus::kTimeLimitReached;
      break;
    case nlopt::ROUNDOFF_LIMITED:
      result.status = SolverStatus::kStalled;
      break;
    case nlopt::FORCED_STOP:
      if (!cb.error.empty()) {
        result.status = SolverStatus::kEvaluationError;
        result.message = "evaluation failed: " + cb.error + " (NLopt: forced stop)";
      } else {
        result.status = context.stopped() ? context.stop_status() : SolverStatus::kUserStopped;
        result.message = context.stopped() ? context.stop_message() : result.message;
      }
      break;
    case nlopt::INVALID_ARGS:
      result.status = SolverStatus::kInvalidProblem;
      break;
    case nlopt::FAILURE:
    case nlopt::OUT_OF_MEMORY:
    default:
      result.status = SolverStatus::kBackendError;
      break;
  }
  if (r != nlopt::INVALID_ARGS) {
    Vector xs = Eigen::Map<const Vector>(x.data(), n);
    if (xs.allFinite()) result.solution = xs;
  }
  return result;
}

}  // namespace updraft
