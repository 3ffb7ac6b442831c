#include "updraft/solvers/ipopt_solver.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "updraft/solvers/internal.hpp"

namespace updraft {

void IpoptOptions::validate() const {
  internal::require(tolerance > 0.0, "IpoptOptions.tolerance", "> 0", tolerance);
  internal::require(constraint_tolerance > 0.0, "IpoptOptions.constraint_tolerance", "> 0",
                    constraint_tolerance);
  internal::require(max_iterations >= 0, "IpoptOptions.max_iterations", ">= 0", max_iterations);
  internal::require(!linear_solver.empty(), "IpoptOptions.linear_solver", "non-empty", "\"\"");
  internal::require(print_level >= 0 && print_level <= 12, "IpoptOptions.print_level", "in [0, 12]",
                    print_level);
  auto names = [](const auto& map, const char* field) {
    for (const auto& [key, value] : map) {
      internal::require(!key.empty(), field, "keyed by non-empty option names", "\"\"");
    }
  };
  names(string_options, "IpoptOptions.string_options");
  names(numeric_options, "IpoptOptions.numeric_options");
  names(integer_options, "IpoptOptions.integer_options");
  for (const auto& [key, value] : numeric_options) {
    internal::require(!std::isnan(value), ("IpoptOptions.numeric_options[" + key + "]").c_str(),
                      "a number", value);
  }
}

IpoptHessian parse_ipopt_hessian(const std::string& name) {
  if (name == "auto") return IpoptHessian::kAuto;
  if (name == "exact") return IpoptHessian::kExact;
  if (name == "limited-memory") return IpoptHessian::kLimitedMemory;
  throw std::invalid_argument("unknown Ipopt Hessian '" + name +
                              "' (expected auto, exact, limited-memory)");
}

namespace {

std::mutex& ipopt_mutex();

bool parse_number(const std::string& text, double& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && errno == 0 && std::isfinite(value);
}

bool parse_integer(const std::string& text, int& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (end != text.c_str() + text.size() || errno != 0 || v < INT_MIN || v > INT_MAX) return false;
  value = static_cast<int>(v);
  return true;
}

std::string bound_text(const Ipopt::RegisteredOption& o) {
  std::ostringstream os;
  os.precision(6);
  const bool number = o.Type() == Ipopt::OT_Number;
  const bool lower = o.HasLower();
  const bool upper = o.HasUpper();
  if (number) {
    if (lower) os << (o.LowerStrict() ? " > " : " >= ") << o.LowerNumber();
    if (lower && upper) os << " and";
    if (upper) os << (o.UpperStrict() ? " < " : " <= ") << o.UpperNumber();
  } else {
    if (lower) os << " >= " << o.LowerInteger();
    if (lower && upper) os << " and";
    if (upper) os << " <= " << o.UpperInteger();
  }
  return os.str();
}

}  // namespace

void set_ipopt_option(IpoptOptions& options, const std::string& name, const std::string& value) {
  Ipopt::SmartPtr<const Ipopt::RegisteredOption> option;
  {
    std::lock_guard<std::mutex> lock(ipopt_mutex());
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication(false);
    option = app->RegOptions()->GetOption(name);
  }
  if (!IsValid(option)) throw std::invalid_argument("unknown ipopt option '" + name + "'");
  auto bad = [&](const std::string& expected) {
    throw std::invalid_argument("ipopt option " + name + ": bad value '" + value + "' (expected " +
                                expected + ")");
  };
  switch (option->Type()) {
    case Ipopt::OT_Number: {
      double v = 0.0;
      if (!parse_number(value, v) || !option->IsValidNumberSetting(v))
        bad("a number" + bound_text(*option));
      if (name == "tol") {
        options.tolerance = v;
      } else if (name == "constr_viol_tol") {
        options.constraint_tolerance = v;
      } else {
        options.numeric_options[name] = v;
      }
      return;
    }
    case Ipopt::OT_Integer: {
      int v = 0;
      if (!parse_integer(value, v) || !option->IsValidIntegerSetting(v))
        bad("an integer" + bound_text(*option));
      if (name == "max_iter") {
        options.max_iterations = v;
      } else if (name == "print_level") {
        options.print_level = v;
      } else {
        options.integer_options[name] = v;
      }
      return;
    }
    case Ipopt::OT_String: {
      if (!option->IsValidStringSetting(value)) {
        std::string valid;
        for (const auto& e : option->GetValidStrings())
          valid += (valid.empty() ? "" : ", ") + e.value_;
        bad("one of " + valid);
      }
      if (name == "linear_solver") {
        options.linear_solver = value;
      } else if (name == "hessian_approximation") {
        options.hessian = value == "exact" ? IpoptHessian::kExact : IpoptHessian::kLimitedMemory;
      } else {
        options.string_options[name] = value;
      }
      return;
    }
    default:
      throw std::invalid_argument("ipopt option " + name + " has no known type");
  }
}

const char* ipopt_status_name(int code) {
  switch (code) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
  }
  return "Unknown_Ipopt_Status";
}

namespace {

// Ipopt with MUMPS is not thread-safe: one solve at a time per process.
std::mutex& ipopt_mutex() {
  static std::mutex mutex;
  return mutex;
}

constexpr double kIpoptInfinity = 1e20;  // beyond nlp_{lower,upper}_bound_inf = -/+1e19

double to_ipopt(double bound) {
  if (bound == std::numeric_limits<double>::infinity()) return kIpoptInfinity;
  if (bound == -std::numeric_limits<double>::infinity()) return -kIpoptInfinity;
  return bound;
}

// The TNLP adapter: forwards to the NlpProblem, records exceptions, reports iterations.
class Tnlp : public Ipopt::TNLP {
 public:
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;

  Tnlp(const NlpProblem& p, const Vector& guess, bool exact_hessian, NlpSolveContext& context)
      : p_(p), guess_(guess), exact_(exact_hessian), context_(context) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = p_.num_variables();
    m = p_.num_constraints();
    nnz_jac = static_cast<Index>(p_.jacobian_rows().size());
    nnz_h = exact_ ? static_cast<Index>(p_.hessian_rows().size()) : 0;
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    const Bounds& vb = p_.variable_bounds();
    const Bounds& cb = p_.constraint_bounds();
    for (Index i = 0; i < n; ++i) {
      xl[i] = to_ipopt(vb.lower(i));
      xu[i] = to_ipopt(vb.upper(i));
    }
    for (Index i = 0; i < m; ++i) {
      gl[i] = to_ipopt(cb.lower(i));
      gu[i] = to_ipopt(cb.upper(i));
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*, Index, bool,
                          Number*) override {
    if (init_x) Eigen::Map<Vector>(x, n) = guess_;
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    return guarded([&] { f = p_.objective(map(x, n)); });
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* g) override {
    return guarded([&] {
      Eigen::Map<Vector> gm(g, n);
      p_.objective_gradient(map(x, n), gm);
    });
  }

  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    return guarded([&] {
      Eigen::Map<Vector> gm(g, m);
      p_.constraints(map(x, n), gm);
    });
  }

  bool eval_jac_g(Index n, const Number* x, bool, Index, Index nele, Index* rows, Index* cols,
                  Number* values) override {
    if (values == nullptr) {
      for (Index k = 0; k < nele; ++k) {
        rows[k] = p_.jacobian_rows()[k];
        cols[k] = p_.jacobian_cols()[k];
      }
      return true;
    }
    return guarded([&] {
      Eigen::Map<Vector> v(values, nele);
      p_.jacobian_values(map(x, n), v);
    });
  }

  bool eval_h(Index n, const Number* x, bool, Number sigma, Index m, const Number* lambda, bool,
              Index nele, Index* rows, Index* cols, Number* values) override {
    if (!exact_) return false;
    if (values == nullptr) {
      for (Index k = 0; k < nele; ++k) {
        rows[k] = p_.hessian_rows()[k];
        cols[k] = p_.hessian_cols()[k];
      }
      return true;
    }
    return guarded([&] {
      Eigen::Map<Vector> v(values, nele);
      const Eigen::Map<const Vector> lam(lambda, m);
      p_.hessian_values(map(x, n), sigma, lam, v);
    });
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*,
                         const Number*, Index m, const Number*, const Number* lambda,
                         Number objective, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    solution_ = Eigen::Map<const Vector>(x, n);
    multipliers_ = lambda != nullptr ? Vector(Eigen::Map<const Vector>(lambda, m)) : Vector();
    final_objective_ = objective;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number objective, Number inf_pr,
                             Number inf_du, Number /*mu*/, Number /*d_norm*/,
                             Number regularization_size, Number /*alpha_du*/, Number alpha_pr,
                             Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = iter;
    if (!error_.empty()) return false;
    return context_.report(objective, inf_pr,
                           mode == Ipopt::RestorationPhaseMode ? "ipopt/restoration" : "ipopt",
                           inf_du, iter == 0 ? 0.0 : alpha_pr, regularization_size);
  }

  const std::string& error() const { return error_; }
  const Vector& solution() const { return solution_; }
  const Vector& multipliers() const { return multipliers_; }
  int iterations() const { return iterations_; }

 private:
  static Eigen::Map<const Vector> map(const Number* x, Index n) {
    return Eigen::Map<const Vector>(x, n);
  }

  template <class F>
  bool guarded(F&& f) {
    try {
      f();
      return true;
    } catch (const std::exception& e) {
      if (error_.empty()) error_ = e.what();
    } catch (...) {
      if (error_.empty()) error_ = "unknown exception";
    }
    return false;
  }

  const NlpProblem& p_;
  Vector guess_;
  bool exact_;
  NlpSolveContext& context_;
  std::string error_;
  Vector solution_;
  Vector multipliers_;
  double final_objective_ = std::numeric_limits<double>::quiet_NaN();
  int iterations_ = 0;
};

SolverStatus map_status(Ipopt::ApplicationReturnStatus s, const NlpSolveContext& context) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
    case Ipopt::Solved_To_Acceptable_Level:
    case Ipopt::Feasible_Point_Found:
      return SolverStatus::kConverged;
    case Ipopt::Maximum_Iterations_Exceeded:
      return SolverStatus::kBudgetExhausted;
    case Ipopt::Maximum_CpuTime_Exceeded:
      return SolverStatus::kTimeLimitReached;
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return SolverStatus::kStalled;
    case Ipopt::Restoration_Failed:
    case Ipopt::Error_In_Step_Computation:
      return SolverStatus::kLineSearchFailed;
    case Ipopt::User_Requested_Stop:
      return context.stopped() ? context.stop_status() : SolverStatus::kUserStopped;
    case Ipopt::Infeasible_Problem_Detected:
      return SolverStatus::kInfeasible;
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
    case Ipopt::Invalid_Problem_Definition:
      return SolverStatus::kInvalidProblem;
    case Ipopt::Invalid_Option:
      return SolverStatus::kInvalidOptions;
    case Ipopt::Invalid_Number_Detected:
    case Ipopt::NonIpopt_Exception_Thrown:
      return SolverStatus::kEvaluationError;
    case Ipopt::Diverging_Iterates:
    case Ipopt::Unrecoverable_Exception:
    case Ipopt::Insufficient_Memory:
    case Ipopt::Internal_Error:
      return SolverStatus::kBackendError;
  }
  return SolverStatus::kBackendError;
}

}  // namespace

std::string IpoptSolver::check_nlp_problem(const NlpProblem& problem) const {
  if (options_.hessian == IpoptHessian::kExact && !problem.has_hessian())
    return "IpoptOptions.hessian is exact but the problem has no Hessian (use limited-memory "
           "or auto)";
  return {};
}

SolverResult IpoptSolver::do_solve_nlp(const NlpProblem& problem, const Vector& guess,
                                       NlpSolveContext& context) const {
  const bool exact = options_.hessian == IpoptHessian::kExact ||
                     (options_.hessian == IpoptHessian::kAuto && problem.has_hessian());
  SolverResult result;
  result.solution = guess;

  std::lock_guard<std::mutex> lock(ipopt_mutex());
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app =
      new Ipopt::IpoptApplication(/*create_console_out=*/options_.print_level > 0);
  Ipopt::SmartPtr<Ipopt::OptionsList> o = app->Options();
  std::string bad;
  auto set_s = [&](const std::string& k, const std::string& v) {
    if (!o->SetStringValue(k, v) && bad.empty()) bad = k + " = \"" + v + "\"";
  };
  auto set_n = [&](const std::string& k, double v) {
    if (!o->SetNumericValue(k, v) && bad.empty()) bad = k + " = " + std::to_string(v);
  };
  auto set_i = [&](const std::string& k, int v) {
    if (!o->SetIntegerValue(k, v) && bad.empty()) bad = k + " = " + std::to_string(v);
  };
  set_i("print_level", options_.print_level);
  if (options_.print_level == 0) set_s("sb", "yes");
  set_n("tol", options_.tolerance);
  set_n("constr_viol_tol", options_.constraint_tolerance);
  set_n("acceptable_constr_viol_tol", options_.constraint_tolerance);
  set_i("max_iter", context.options().max_iterations >= 0
                        ? std::min(options_.max_iterations, context.options().max_iterations)
                        : options_.max_iterations);
  // The time limit, also inside the restoration phase: the progress callback's check stops Ipopt
  // between iterations, Ipopt's own max_cpu_time (one process, one thread: CPU ~ wall time)
  // stops it in any phase.
  if (std::isfinite(context.options().max_wall_time_s)) {
    set_n("max_cpu_time", context.options().max_wall_time_s);
  }
  set_s("hessian_approximation", exact ? "exact" : "limited-memory");
  set_s("linear_solver", options_.linear_solver);
  // No fixed_variable_treatment: NlpSolver eliminates fixed variables (see IpoptOptions).
  for (const auto& [k, v] : options_.string_options) set_s(k, v);
  for (const auto& [k, v] : options_.numeric_options) set_n(k, v);
  for (const auto& [k, v] : options_.integer_options) set_i(k, v);
  if (!bad.empty()) {
    result.status = SolverStatus::kInvalidOptions;
    result.message = "Ipopt rejected the option " + bad;
    return result;
  }
  // An empty file name: no stray ipopt.opt in the working directory is read.
  Ipopt::ApplicationReturnStatus status = app->Initialize("");
  if (status != Ipopt::Solve_Succeeded) {
    result.status = SolverStatus::kInvalidOptions;
    result.backend_status = status;
    result.backend_status_name = ipopt_status_name(status);
    result.message = "Ipopt initialization failed";
    return result;
  }
  // Ipopt's intermediate callback reports its iteration 0 (the starting point) as record 0, so
  // record k is Ipopt's iteration k.
  Ipopt::SmartPtr<Tnlp> tnlp = new Tnlp(problem, guess, exact, context);
  status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(tnlp)));

  result.backend_status = status;
  result.backend_status_name = ipopt_status_name(status);
  result.status = map_status(status, context);
  result.message = std::string("Ipopt: ") + result.backend_status_name;
  if (!tnlp->error().empty()) {
    result.status = SolverStatus::kEvaluationError;
    result.message =
        "evaluation failed: " + tnlp->error() + " (Ipopt: " + result.backend_status_name + ")";
  } else if (status == Ipopt::User_Requested_Stop && context.stopped()) {
    result.message = context.stop_message();
  }
  if (tnlp->solution().size() == guess.size() && tnlp->solution().allFinite())
    result.solution = tnlp->solution();
  result.constraint_multipliers = tnlp->multipliers();
  result.iterations = tnlp->iterations();
  if (IsValid(app->Statistics())) result.iterations = app->Statistics()->IterationCount();
  return result;
}

}  // namespace updraft
