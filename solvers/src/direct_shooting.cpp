#include "updraft/solvers/direct_shooting.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "updraft/solvers/internal.hpp"

namespace updraft {

using internal::require;

void DsOptions::validate() const {
  require(max_iterations >= 0, "DsOptions.max_iterations", ">= 0", max_iterations);
  require(direction == DsDirection::kConjugateGradient || direction == DsDirection::kLbfgs,
          "DsOptions.direction", "kConjugateGradient or kLbfgs", static_cast<int>(direction));
  require(lbfgs_memory >= 1, "DsOptions.lbfgs_memory", ">= 1", lbfgs_memory);
  require(active_set_tolerance >= 0.0, "DsOptions.active_set_tolerance", ">= 0",
          active_set_tolerance);
  require(sigma1 > 0.0 && sigma1 <= 1.0, "DsOptions.sigma1", "in (0, 1]", sigma1);
  require(sigma2 >= 1.0, "DsOptions.sigma2", ">= 1", sigma2);
  require(restart_interval >= 0, "DsOptions.restart_interval", ">= 0", restart_interval);
  require(armijo_eta > 0.0 && armijo_eta < 1.0, "DsOptions.armijo_eta", "in (0, 1)", armijo_eta);
  require(backtrack_beta > 0.0 && backtrack_beta < 1.0, "DsOptions.backtrack_beta", "in (0, 1)",
          backtrack_beta);
  require(initial_step > 0.0 && std::isfinite(initial_step), "DsOptions.initial_step",
          "finite and > 0", initial_step);
  require(max_step >= initial_step, "DsOptions.max_step", ">= initial_step", max_step);
  require(max_backtracks >= 1, "DsOptions.max_backtracks", ">= 1", max_backtracks);
  require(gradient_tolerance >= 0.0, "DsOptions.gradient_tolerance", ">= 0", gradient_tolerance);
  require(function_tolerance >= 0.0, "DsOptions.function_tolerance", ">= 0", function_tolerance);
  if (scaling == DsScaling::kCustom) {
    for (int i = 0; i < custom_scaling.size(); ++i) {
      if (!(custom_scaling[i] > 0.0 && std::isfinite(custom_scaling[i]))) {
        std::ostringstream field;
        field << "DsOptions.custom_scaling[" << i << "]";
        require(false, field.str().c_str(), "finite and > 0", custom_scaling[i]);
      }
    }
  }
}

std::string DirectShootingSolver::check_problem(const BoxProblem& problem) const {
  if (!problem.has_gradient()) {
    return "direct shooting needs the gradient (has_gradient() is false; wrap the problem in "
           "NumericDiffProblem)";
  }
  if (options_.scaling == DsScaling::kCustom &&
      options_.custom_scaling.size() != problem.num_variables()) {
    return "DsOptions.custom_scaling has size " + std::to_string(options_.custom_scaling.size()) +
           ", expected " + std::to_string(problem.num_variables());
  }
  return {};
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Vector compute_scaling(const DsOptions& o, const Bounds& b) {
  const int n = b.size();
  if (o.scaling == DsScaling::kIdentity) return Vector::Ones(n);
  if (o.scaling == DsScaling::kCustom) return o.custom_scaling;
  Vector s = Vector::Ones(n);
  double s_max = 0.0;
  for (int i = 0; i < n; ++i) {
    const double w = b.upper[i] - b.lower[i];
    if (std::isfinite(w) && w > 0.0) {
      s[i] = w;
      s_max = std::max(s_max, w);
    }
  }
  if (s_max > 0.0) {
    for (int i = 0; i < n; ++i) {
      const double w = b.upper[i] - b.lower[i];
      s[i] = (std::isfinite(w) && w > 0.0) ? w / s_max : 1.0;
    }
  }
  return s.cwiseProduct(s);
}

enum : char { kInactive = 0, kAtLower = 1, kAtUpper = 2 };

}  // namespace

DsDescentResult DirectShootingSolver::descend(const BoxProblem& problem, const Vector& start,
                                              int max_iterations, const std::string& phase,
                                              SolveContext& context) const {
  const DsOptions& o = options_;
  const int n = problem.num_variables();
  const Vector& lb = problem.bounds().lower;
  const Vector& ub = problem.bounds().upper;
  const Vector dscale = compute_scaling(o, problem.bounds());
  const Vector sqrt_d = dscale.cwiseSqrt();
  Vector tol_scale(n);
  for (int i = 0; i < n; ++i) {
    const double w = ub[i] - lb[i];
    tol_scale[i] = std::isfinite(w) ? w : 1.0;
  }

  Vector v = start, g(n), d(n), d_prev(n), g_prev(n), trial(n), g_trial(n), cubic(n), g_cubic(n);
  std::vector<char> active(n, kInactive), active_prev(n, kInactive);
  double J = problem.value_and_gradient(v, g);

  DsDescentResult result;
  int iterations = 0;
  double pg_inf = 0.0;  // unscaled inf-norm of v - [v - D g]_#
  auto projected_gradient_norm = [&] {
    double scaled = 0.0;
    pg_inf = 0.0;
    for (int i = 0; i < n; ++i) {
      const double p = v[i] - std::clamp(v[i] - dscale[i] * g[i], lb[i], ub[i]);
      pg_inf = std::max(pg_inf, std::abs(p));
      scaled = std::max(scaled, std::abs(p) / sqrt_d[i]);
    }
    return scaled;
  };
  auto finish = [&](SolverStatus status, std::string message, double pg) {
    result.status = status;
    result.message = std::move(message);
    result.solution = v;
    result.objective = J;
    result.projected_gradient_norm = pg;
    result.iterations = iterations;
    return result;
  };

  if (!std::isfinite(J) || !g.allFinite()) {
    // Fall back to the starting point; J may still be usable if only the gradient is bad.
    J = problem.value(start);
    return finish(SolverStatus::kEvaluationError,
                  "non-finite objective or gradient at the starting point", kNaN);
  }
  double pg = projected_gradient_norm();
  if (!context.report(J, pg, phase))
    return finish(context.stop_status(), context.stop_message(), pg);

  const bool lbfgs = o.direction == DsDirection::kLbfgs;
  std::vector<Vector> mem_s, mem_y;  // L-BFGS pairs, oldest first
  std::vector<double> mem_rho;
  Vector q(n), alpha_two(lbfgs ? o.lbfgs_memory : 0);
  bool have_prev = false;
  int since_restart = 0;
  double alpha_prev = o.initial_step;
  for (;;) {
    if (pg <= o.gradient_tolerance) {
      std::ostringstream os;
      os << "projected gradient norm " << pg << " <= " << o.gradient_tolerance;
      return finish(SolverStatus::kConverged, os.str(), pg);
    }
    if (iterations >= max_iterations) {
      return finish(SolverStatus::kBudgetExhausted,
                    "iteration budget of " + std::to_string(max_iterations) + " exhausted", pg);
    }

    // Step 1: epsilon-active sets (eq 86 identification).
    int num_inactive = 0;
    for (int i = 0; i < n; ++i) {
      const double eps = std::min(o.active_set_tolerance * tol_scale[i], pg_inf);
      if (v[i] <= lb[i] + eps && g[i] > 0.0) {
        active[i] = kAtLower;
      } else if (v[i] >= ub[i] - eps && g[i] < 0.0) {
        active[i] = kAtUpper;
      } else {
        active[i] = kInactive;
        ++num_inactive;
      }
    }
    const int restart_period =
        o.restart_interval > 0 ? o.restart_interval : std::max(1, num_inactive);
    bool restart = !have_prev || active != active_prev || since_restart >= restart_period;

    // Step 2: direction. Steepest descent -D g everywhere, CG (eqs 87-89) on I if allowed.
    d = -dscale.cwiseProduct(g);
    bool quasi_newton = false;
    if (lbfgs) {
      if (!have_prev) {
        mem_s.clear();
        mem_y.clear();
        mem_rho.clear();
      }
      restart = mem_s.empty();
      if (!restart) {
        // Two-loop recursion on the inactive set.
        for (int i = 0; i < n; ++i) q[i] = active[i] == kInactive ? g[i] : 0.0;
        const int m = static_cast<int>(mem_s.size());
        for (int j = m - 1; j >= 0; --j) {
          alpha_two[j] = mem_rho[j] * mem_s[j].dot(q);
          q -= alpha_two[j] * mem_y[j];
        }
        const Vector& sl = mem_s.back();
        const Vector& yl = mem_y.back();
        const double gamma = sl.dot(yl) / yl.dot(dscale.cwiseProduct(yl));
        q = gamma * dscale.cwiseProduct(q);
        for (int j = 0; j < m; ++j) {
          const double beta = mem_rho[j] * mem_y[j].dot(q);
          q += (alpha_two[j] - beta) * mem_s[j];
        }
        double dg = 0.0, dd = 0.0, gg = 0.0;
        for (int i = 0; i < n; ++i) {
          if (active[i] != kInactive) continue;
          dg -= q[i] * g[i];
          dd += q[i] * q[i];
          gg += g[i] * g[i];
        }
        if (std::isfinite(dg) && -dg >= o.sigma1 * std::sqrt(dd * gg) && dd > 0.0) {
          for (int i = 0; i < n; ++i)
            if (active[i] == kInactive) d[i] = -q[i];
          quasi_newton = true;
        } else {
          restart = true;
          mem_s.clear();
          mem_y.clear();
          mem_rho.clear();
        }
      }
    } else if (!restart) {
      double num = 0.0, den = 0.0;
      for (int i = 0; i < n; ++i) {
        if (active[i] != kInactive) continue;
        num += g[i] * dscale[i] * (g[i] - g_prev[i]);
        den += g_prev[i] * dscale[i] * g_prev[i];
      }
      const double mu = den > 0.0 ? std::max(0.0, num / den) : 0.0;
      double dg = 0.0, gdg = 0.0, dd = 0.0, dgdg = 0.0;
      for (int i = 0; i < n; ++i) {
        if (active[i] != kInactive) continue;
        const double di = -dscale[i] * g[i] + mu * d_prev[i];
        dg += di * g[i];
        gdg += g[i] * dscale[i] * g[i];
        dd += di * di;
        dgdg += dscale[i] * g[i] * dscale[i] * g[i];
      }
      if (mu > 0.0 && dg <= -o.sigma1 * gdg && std::sqrt(dd) <= o.sigma2 * std::sqrt(dgdg)) {
        for (int i = 0; i < n; ++i)
          if (active[i] == kInactive) d[i] = -dscale[i] * g[i] + mu * d_prev[i];
      } else {
        restart = true;
      }
    }

    // Step 3: modified Armijo rule (eq 90) along the projection arc, then cubic refinement.
    double alpha = 0.0, J_new = J;
    bool accepted = false;
    for (int attempt = 0; attempt < 2 && !accepted; ++attempt) {
      if (attempt == 1) {
        if (restart) break;  // steepest descent already failed
        restart = true;
        d = -dscale.cwiseProduct(g);
      }
      double gd_inactive = 0.0;
      for (int i = 0; i < n; ++i)
        if (active[i] == kInactive) gd_inactive += g[i] * d[i];
      double a = restart ? o.initial_step
                         : (quasi_newton ? std::min(o.max_step, 1.0)
                                         : std::min(o.max_step, alpha_prev / o.backtrack_beta));
      for (int m = 0; m < o.max_backtracks; ++m, a *= o.backtrack_beta) {
        trial = (v + a * d).cwiseMax(lb).cwiseMin(ub);
        if (trial == v) break;  // the arc no longer moves
        double active_term = 0.0;
        for (int i = 0; i < n; ++i)
          if (active[i] != kInactive) active_term += g[i] * (v[i] - trial[i]);
        const double rhs = o.armijo_eta * (a * gd_inactive - active_term);
        // First trial of a quasi-Newton step: usually accepted, so evaluate the gradient with the
        // value (one simulation instead of two); otherwise value first, gradient on acceptance.
        const bool with_gradient = o.gradient_on_first_trial && quasi_newton && m == 0;
        const double J_trial =
            with_gradient ? problem.value_and_gradient(trial, g_trial) : problem.value(trial);
        if (!(std::isfinite(J_trial) && J_trial - J <= rhs)) continue;
        const double J_check = with_gradient ? J_trial : problem.value_and_gradient(trial, g_trial);
        if (!std::isfinite(J_check) || !g_trial.allFinite()) continue;
        alpha = a;
        J_new = J_check;
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      return finish(SolverStatus::kLineSearchFailed,
                    "no step satisfied the sufficient-decrease rule (eq 90)", pg);
    }

    if (o.cubic_interpolation && (!quasi_newton || restart || o.lbfgs_cubic)) {
      // Arc derivatives of J(a) at 0+ and at alpha- (clipped components do not move).
      double dphi0 = 0.0, dphi1 = 0.0;
      for (int i = 0; i < n; ++i) {
        const bool blocked0 = (v[i] <= lb[i] && d[i] < 0.0) || (v[i] >= ub[i] && d[i] > 0.0);
        if (!blocked0) dphi0 += g[i] * d[i];
        const double z = v[i] + alpha * d[i];
        if (z > lb[i] && z < ub[i]) dphi1 += g_trial[i] * d[i];
      }
      const double d1 = dphi0 + dphi1 + 3.0 * (J - J_new) / alpha;
      const double disc = d1 * d1 - dphi0 * dphi1;
      if (dphi0 < 0.0 && dphi1 > 0.0 && disc >= 0.0) {
        const double d2 = std::sqrt(disc);
        const double denom = dphi1 - dphi0 + 2.0 * d2;
        const double a_c = alpha - alpha * (dphi1 + d2 - d1) / denom;
        if (denom != 0.0 && a_c > 1e-6 * alpha && a_c < (1.0 - 1e-6) * alpha) {
          cubic = (v + a_c * d).cwiseMax(lb).cwiseMin(ub);
          const double J_c = problem.value_and_gradient(cubic, g_cubic);
          if (std::isfinite(J_c) && J_c < J_new && g_cubic.allFinite()) {
            trial = cubic;
            g_trial = g_cubic;
            J_new = J_c;
            alpha = a_c;
          }
        }
      }
    }

    if (lbfgs) {
      if (restart && quasi_newton) {  // the L-BFGS direction failed; steepest descent was used
        mem_s.clear();
        mem_y.clear();
        mem_rho.clear();
      }
      Vector sk = trial - v, yk = g_trial - g;
      for (int i = 0; i < n; ++i)
        if (active[i] != kInactive) sk[i] = yk[i] = 0.0;
      const double sy = sk.dot(yk);
      if (sy > 1e-10 * sk.norm() * yk.norm() && sy > 0.0) {
        if (static_cast<int>(mem_s.size()) == o.lbfgs_memory) {
          mem_s.erase(mem_s.begin());
          mem_y.erase(mem_y.begin());
          mem_rho.erase(mem_rho.begin());
        }
        mem_s.push_back(std::move(sk));
        mem_y.push_back(std::move(yk));
        mem_rho.push_back(1.0 / sy);
      }
    }

    // Update (eq 85).
    g_prev = g;
    d_prev = d;
    active_prev = active;
    have_prev = true;
    since_restart = restart ? 1 : since_restart + 1;
    alpha_prev = alpha;
    const double J_old = J;
    v = trial;
    g = g_trial;
    J = J_new;
    ++iterations;
    pg = projected_gradient_norm();
    if (!context.report(J, pg, phase)) {
      return finish(context.stop_status(), context.stop_message(), pg);
    }
    if (std::abs(J_old - J) <= o.function_tolerance * std::max(std::abs(J_old), std::abs(J)) &&
        pg > o.gradient_tolerance) {
      std::ostringstream os;
      os << "relative objective change " << std::abs(J_old - J) << " <= " << o.function_tolerance
         << " * |J|";
      return finish(SolverStatus::kConverged, os.str(), pg);
    }
  }
}

SolverResult DirectShootingSolver::do_solve(const BoxProblem& problem, const Vector& guess,
                                            SolveContext& context) const {
  DsDescentResult s = descend(problem, guess, options_.max_iterations, "ds", context);
  SolverResult result;
  result.status = s.status;
  result.message = std::move(s.message);
  result.solution = std::move(s.solution);
  result.objective = s.objective;
  result.iterations = s.iterations;
  return result;
}

}  // namespace updraft
