#include "sparse_sqp_run.hpp"

#include <cstdio>
#include <stdexcept>

namespace updraft::sqp::internal {

const char* code_name(Code c) {
  switch (c) {
    case Code::kSolved:
      return "SOLVED";
    case Code::kAcceptable:
      return "ACCEPTABLE";
    case Code::kMaxIterations:
      return "MAX_ITERATIONS";
    case Code::kStalled:
      return "STALLED";
    case Code::kLineSearchFailed:
      return "LINE_SEARCH_FAILED";
    case Code::kRestorationFailed:
      return "RESTORATION_FAILED";
    case Code::kRegularizationFailed:
      return "REGULARIZATION_FAILED";
  }
  return "?";
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

SparseSqpRun::SparseSqpRun(const SparseSqpOptions& options, NlpSolveContext& context,
                           const NlpProblem& problem, const Vector& guess,
                           const RestorationMode* mode)
    : o_(options),
      context_(context),
      p_(problem),
      mode_(mode),
      n_(p_.num_variables()),
      m_(p_.num_constraints()) {
  const Bounds& xb = p_.variable_bounds();
  const Bounds& cb = p_.constraint_bounds();
  for (int j = 0; j < m_; ++j) {
    slack_of_row_.push_back(cb.lower[j] < cb.upper[j] ? static_cast<int>(slack_row_.size()) : -1);
    if (cb.lower[j] < cb.upper[j]) slack_row_.push_back(j);
  }
  ns_ = static_cast<int>(slack_row_.size());
  nw_ = n_ + ns_;
  lower_.resize(nw_);
  upper_.resize(nw_);
  lower_.head(n_) = xb.lower;
  upper_.head(n_) = xb.upper;
  for (int k = 0; k < ns_; ++k) {
    lower_[n_ + k] = cb.lower[slack_row_[k]];
    upper_[n_ + k] = cb.upper[slack_row_[k]];
  }
  fixed_.assign(nw_, false);
  for (int i = 0; i < nw_; ++i) fixed_[i] = lower_[i] == upper_[i];
  for (int i = 0; i < nw_; ++i) {
    if (fixed_[i]) continue;
    if (std::isfinite(lower_[i]))
      lower_[i] -= options.bound_relax * std::max(1.0, std::abs(lower_[i]));
    if (std::isfinite(upper_[i]))
      upper_[i] += options.bound_relax * std::max(1.0, std::abs(upper_[i]));
  }
  has_lower_.assign(nw_, false);
  has_upper_.assign(nw_, false);
  for (int i = 0; i < nw_; ++i) {
    has_lower_[i] = !fixed_[i] && std::isfinite(lower_[i]);
    has_upper_[i] = !fixed_[i] && std::isfinite(upper_[i]);
  }

  const int nj = static_cast<int>(p_.jacobian_rows().size());
  w_.resize(nw_);
  grad_.resize(nw_);
  g_.resize(m_);
  c_.resize(m_);
  jac_raw_.resize(nj);
  jac_.resize(nj);
  hess_.resize(static_cast<int>(p_.hessian_rows().size()));
  lambda_ = Vector::Zero(m_);
  hess_lambda_.resize(m_);
  z_lower_ = Vector::Zero(nw_);
  z_upper_ = Vector::Zero(nw_);
  row_scale_ = Vector::Ones(m_);
  slack_value_.resize(ns_);

  w_.head(n_) = guess;
  push_into_interior(0, n_);
  initialize_scaling();
  p_.constraints(w_.head(n_), g_);
  for (int k = 0; k < ns_; ++k) w_[n_ + k] = g_[slack_row_[k]];
  push_into_interior(n_, nw_);
  for (int i = 0; i < nw_; ++i) {
    if (has_lower_[i]) z_lower_[i] = 1.0;
    if (has_upper_[i]) z_upper_[i] = 1.0;
  }
  kkt_ = std::make_unique<KktMatrix>(p_, n_, slack_row_, fixed_);
  if (!ldl_.analyze(kkt_->matrix())) throw std::runtime_error("CHOLMOD analysis failed");
}

SolverResult SparseSqpRun::run() {
  SolverResult result;
  const bool warm = context_.options().warm_start && mode_ == nullptr;
  const bool screening = context_.options().screening;
  mu_ = mode_ != nullptr ? mode_->initial_barrier
                         : (warm ? o_.warm_start_barrier : o_.initial_barrier);
  const int warm_budget = context_.options().warm_start_max_iterations >= 0
                              ? context_.options().warm_start_max_iterations
                              : o_.warm_start_max_iterations;
  const int own_max_iterations =
      mode_ != nullptr ? mode_->max_iterations
                       : (warm ? std::min(o_.max_iterations, warm_budget) : o_.max_iterations);
  const int cap = context_.options().max_iterations;
  const int max_iterations = mode_ == nullptr && cap >= 0 ? std::min(own_max_iterations, cap)
                                                          : own_max_iterations;
  const int dim = nw_ + m_;
  Vector rhs(dim), sol(dim), sol_soc(dim), dw(nw_), dw_soc(nw_), dzl(nw_), dzu(nw_);
  Vector dual_res(nw_), jt_lambda(nw_), grad_phi(nw_), sigma(nw_), dlambda(m_), dl(m_);
  Vector w_trial(nw_), g_trial(m_), c_trial(m_), g_soc(m_), c_soc(m_);
  std::vector<std::pair<double, double>> filter;  // (theta, phi) corners
  double filter_mu = -1.0;
  Vector w_soc(nw_);
  Vector soft_grad(nw_), soft_jac(jac_raw_.size()), soft_lambda(m_), soft_zl(nw_), soft_zu(nw_),
      pd_work(nw_);
  bool in_soft_phase = false, in_watchdog = false;
  int shortened_steps = 0, watchdog_trials = 0;  // shortened: accepted after backtracking
  double watchdog_mu = -1.0;
  WatchdogPoint wd(nw_, m_);
  int soft_steps = 0;  // iterations in the soft restoration phase
  double last_dw = 0.0, last_alpha = 0.0, last_alpha_z = 0.0;
  int perturbed_in_a_row = 0;  // iterations in a row whose step needed dw > 0
  int acceptable_count = 0;
  double progress_error = kInf;      // the KKT error at the last real progress
  double progress_objective = kInf;  // the objective (unscaled) there
  int progress_iteration = 0;
  Code code = Code::kMaxIterations;
  bool stopped = false;
  int iteration = 0;
  const double mu_min = o_.tolerance / 10.0;

  if (!evaluate_values(w_, f_, g_, c_)) throw std::runtime_error("f or g not finite at the guess");
  const double theta_max = 1e4 * std::max(1.0, c_.lpNorm<1>());
  const double theta_min = 1e-4 * std::max(1.0, c_.lpNorm<1>());
  evaluate_derivatives(false);
  initialize_multipliers();

  for (;; ++iteration) {
    jacobian_transpose_times(lambda_, jt_lambda);
    dual_res = grad_ + jt_lambda - z_lower_ + z_upper_;
    for (int i = 0; i < nw_; ++i)
      if (fixed_[i]) dual_res[i] = 0.0;
    const double error = kkt_error(dual_res, 0.0);
    const double viol = violation(g_);
    if (mode_ != nullptr) {
      const RestorationVerdict verdict = mode_->check(w_.head(n_), iteration);
      if (verdict == RestorationVerdict::kRestored) {
        restored_ = true;
        code = Code::kSolved;
        break;
      }
      if (verdict == RestorationVerdict::kStop) {
        stopped = true;
        break;
      }
    } else if (!context_.report(f_ / objective_scale_, viol, "sqp",
                                dual_res.lpNorm<Eigen::Infinity>() / objective_scale_, last_alpha,
                                last_dw)) {
      stopped = true;
      break;
    }
    if (context_.options().verbosity >= 2) {
      context_.log(2, "sqp " + std::to_string(iteration) + ": f = " + num(f_ / objective_scale_) +
                          ", violation = " + num(viol) + ", error = " + num(error) +
                          ", mu = " + num(mu_) + ", dw = " + num(last_dw) +
                          ", alpha = " + num(last_alpha) + ", alpha_z = " + num(last_alpha_z));
    }
    if (error <= o_.tolerance && viol <= o_.constraint_tolerance) {
      code = Code::kSolved;
      break;
    }
    acceptable_count = error <= o_.acceptable_tolerance && viol <= o_.constraint_tolerance
                           ? acceptable_count + 1
                           : 0;
    if (acceptable_count >= o_.acceptable_iterations) {
      code = Code::kAcceptable;
      break;
    }
    if (iteration >= max_iterations) {
      code = Code::kMaxIterations;
      break;
    }
    const double objective = f_ / objective_scale_;
    const bool objective_progress =
        std::isfinite(progress_objective) &&
        objective <
            progress_objective - kStallObjective * std::max(1.0, std::abs(progress_objective));
    if (error < kStallProgress * progress_error || objective_progress) {
      progress_error = std::min(progress_error, error);
      progress_objective = objective;
      progress_iteration = iteration;
    } else if (iteration - progress_iteration >= o_.stall_iterations) {
      code = Code::kStalled;
      break;
    }
    while (mu_ > mu_min && kkt_error(dual_res, mu_) <= 10.0 * mu_) {
      mu_ = std::max(mu_min, std::min(o_.barrier_decrease * mu_, std::pow(mu_, 1.5)));
    }

    // The Newton step of the barrier problem.
    if (!hessian_current_) {
      set_hessian_multipliers();
      p_.hessian_values(w_.head(n_), objective_scale_, hess_lambda_, hess_);
    }
    barrier_terms(sigma, grad_phi);
    rhs.head(nw_) = -(grad_phi + jt_lambda);
    for (int i = 0; i < nw_; ++i)
      if (fixed_[i]) rhs[i] = 0.0;
    rhs.tail(m_) = -c_;

    if (!newton_step(sigma, rhs, sol, last_dw, perturbed_in_a_row)) {
      code = Code::kRegularizationFailed;
      break;
    }
    dlambda = sol.tail(m_);
    dw = sol.head(nw_);

    // Filter line search on (theta, phi) = (|c|_1, barrier objective).
    const double tau = std::max(0.99, 1.0 - mu_);
    double alpha_max = fraction_to_boundary(dw, tau);
    double theta = c_.lpNorm<1>();
    double phi = barrier_value(w_, f_);
    double dphi = grad_phi.dot(dw);
    if (mu_ != filter_mu) {  // a new barrier problem starts with an empty filter
      filter.clear();
      filter_mu = mu_;
    }
    if (mu_ != watchdog_mu) {  // as in Ipopt, a new barrier problem stops the watchdog
      in_watchdog = false;
      shortened_steps = 0;
      watchdog_mu = mu_;
    }
    // Ipopt's watchdog: after watchdog_trigger shortened steps in a row, up to
    // watchdog_trial_iterations full steps are taken unchecked, and the first that is acceptable
    // against the point where the watchdog started ends it; if none is, the solve returns to that
    // point and backtracks along its step from half its length.
    if (o_.watchdog_trigger > 0 && !in_watchdog && !in_soft_phase &&
        shortened_steps >= o_.watchdog_trigger) {
      in_watchdog = true;
      watchdog_trials = 0;
      wd.transfer(*this, dw, dlambda, theta, phi, dphi, alpha_max, true);
    }
    // The point the acceptance tests compare with: the current one, or the watchdog's.
    double ref_theta = in_watchdog ? wd.theta : theta;
    double ref_phi = in_watchdog ? wd.phi : phi;
    double ref_dphi = in_watchdog ? wd.dphi : dphi;
    const auto switching = [&](double a) {
      return ref_dphi < 0.0 &&
             a * std::pow(-ref_dphi, kSwitchPhi) > kSwitchDelta * std::pow(ref_theta, kSwitchTheta);
    };
    // Returns 0: rejected, 1: accepted by sufficient decrease of theta or phi (the filter grows),
    // 2: accepted by the Armijo rule on phi (an f-type step: the filter stays).
    const auto acceptable = [&](double theta_t, double phi_t, double a) {
      if (!(theta_t <= theta_max)) return 0;
      for (const auto& [ft, fp] : filter)
        if (theta_t >= ft && phi_t >= fp) return 0;
      if (ref_theta <= theta_min && switching(a))
        return phi_t <= ref_phi + o_.armijo * a * ref_dphi ? 2 : 0;
      return theta_t <= (1.0 - kFilterTheta) * ref_theta ||
                     phi_t <= ref_phi - kFilterPhi * ref_theta
                 ? 1
                 : 0;
    };

    double alpha = alpha_max, f_trial = 0.0;
    int verdict = 0;
    bool used_soc = false, watchdog_step = false, skip_full_step = false;
    if (in_watchdog) {
      w_trial = w_ + alpha * dw;
      const bool finite = evaluate_values(w_trial, f_trial, g_trial, c_trial);
      if (finite)
        verdict = acceptable(c_trial.lpNorm<1>(), barrier_value(w_trial, f_trial), wd.alpha_max);
      if (verdict != 0) {
        in_watchdog = false;  // the watchdog succeeded
      } else if (finite && ++watchdog_trials <= o_.watchdog_trial_iterations) {
        verdict = 2;  // taken unchecked; the filter stays
        watchdog_step = true;
      } else {  // back to the watchdog's point, whose step is searched from half its length
        in_watchdog = false;
        wd.transfer(*this, dw, dlambda, theta, phi, dphi, alpha_max, false);
        ref_theta = theta;
        ref_phi = phi;
        ref_dphi = dphi;
        evaluate_derivatives(false);
        alpha = 0.5 * alpha_max;
        skip_full_step = true;
      }
    }
    double alpha_min = kFilterTheta;
    if (dphi < 0.0) {
      alpha_min = std::min(alpha_min, kFilterPhi * theta / -dphi);
      if (theta <= theta_min)
        alpha_min = std::min(
            alpha_min, kSwitchDelta * std::pow(theta, kSwitchTheta) / std::pow(-dphi, kSwitchPhi));
    }
    alpha_min *= kAlphaMinFactor;

    // In the soft restoration phase the line search is replaced by the soft step below.
    const int backtracks = in_soft_phase || verdict != 0 ? 0 : o_.max_backtracks;
    int backtracks_taken = 0;
    for (int k = 0; k < backtracks && alpha >= alpha_min; ++k, alpha *= 0.5) {
      backtracks_taken = k + (skip_full_step ? 1 : 0);
      w_trial = w_ + alpha * dw;
      if (!evaluate_values(w_trial, f_trial, g_trial, c_trial)) continue;
      double theta_t = c_trial.lpNorm<1>();
      verdict = acceptable(theta_t, barrier_value(w_trial, f_trial), alpha);
      if (verdict != 0) break;
      if (k > 0 || skip_full_step || !o_.second_order_correction || m_ == 0 || theta_t < theta)
        continue;
      // Second-order corrections: c_soc <- a_soc c_soc + c(w_soc), at most kMaxSoc of them.
      c_soc = c_;
      double a_soc = alpha, theta_soc_old = theta;
      for (int p = 0; p < kMaxSoc && verdict == 0; ++p) {
        c_soc = a_soc * c_soc + c_trial;
        rhs.tail(m_) = -c_soc;
        if (!solve(rhs, sol_soc)) break;
        dw_soc = sol_soc.head(nw_);
        a_soc = fraction_to_boundary(dw_soc, tau);
        w_soc = w_ + a_soc * dw_soc;
        double f_soc = 0.0;
        if (!evaluate_values(w_soc, f_soc, g_soc, c_trial)) break;
        const double theta_soc = c_trial.lpNorm<1>();
        verdict = acceptable(theta_soc, barrier_value(w_soc, f_soc), alpha);
        if (verdict != 0) {
          w_trial = w_soc;
          f_trial = f_soc;
          g_trial = g_soc;
          dw = dw_soc;
          alpha = a_soc;
          used_soc = true;
        } else if (theta_soc > kSocDecrease * theta_soc_old) {
          break;
        }
        theta_soc_old = theta_soc;
      }
      rhs.tail(m_) = -c_;
      if (verdict != 0) break;
    }
    bool accepted = verdict != 0;
    if (!accepted && !in_soft_phase) {
      // A step that cannot move w any more is taken as it is (Ipopt's tiny-step rule).
      const double step = (alpha_max * dw).lpNorm<Eigen::Infinity>();
      if (step <= 10.0 * std::numeric_limits<double>::epsilon() *
                      std::max(1.0, w_.lpNorm<Eigen::Infinity>())) {
        alpha = alpha_max;
        w_trial = w_ + alpha * dw;
        accepted = evaluate_values(w_trial, f_trial, g_trial, c_trial);
        verdict = 2;
      }
    }
    // Ipopt's soft restoration phase: when the line search fails, the step cut only by the
    // fraction to the boundary (one length for the primal and the dual variables) is taken if
    // the filter accepts it (the phase ends) or if it reduces the primal-dual error (the phase
    // goes on, for at most max_soft_restoration_steps iterations, without line search).
    bool soft = false, filter_has_point = false;
    if (!accepted && mode_ == nullptr && o_.soft_restoration_reduction > 0.0 &&
        (!in_soft_phase || ++soft_steps <= o_.max_soft_restoration_steps)) {
      if (!in_soft_phase) {  // the point joins the filter, as for the restoration phase
        filter.emplace_back((1.0 - kFilterTheta) * theta, phi - kFilterPhi * theta);
        filter_has_point = true;
      }
      dual_steps(dw, dzl, dzu);
      const double a = std::min(alpha_max, dual_fraction(dzl, dzu, tau));
      w_trial = w_ + a * dw;
      if (evaluate_values(w_trial, f_trial, g_trial, c_trial)) {
        bool original = acceptable(c_trial.lpNorm<1>(), barrier_value(w_trial, f_trial), 0.0) != 0;
        if (!original) {
          p_.objective_gradient(w_trial.head(n_), soft_grad.head(n_));
          soft_grad.head(n_) *= objective_scale_;
          soft_grad.tail(ns_).setZero();
          p_.jacobian_values(w_trial.head(n_), soft_jac);
          const auto& jr = p_.jacobian_rows();
          for (int k = 0; k < soft_jac.size(); ++k) soft_jac[k] *= row_scale_[jr[k]];
          soft_lambda = lambda_ + a * dlambda;
          soft_zl = z_lower_ + a * dzl;
          soft_zu = z_upper_ + a * dzu;
          const double error_now =
              primal_dual_error(w_, grad_, jac_, c_, lambda_, z_lower_, z_upper_, pd_work);
          const double error_trial = primal_dual_error(w_trial, soft_grad, soft_jac, c_trial,
                                                       soft_lambda, soft_zl, soft_zu, pd_work);
          soft = std::isfinite(error_trial) &&
                 error_trial <= o_.soft_restoration_reduction * error_now;
        }
        if (original || soft) {
          accepted = soft = true;
          alpha = a;
          verdict = 3;
          in_soft_phase = !original;
          if (original) soft_steps = 0;
        }
      }
    }
    if (!accepted && mode_ == nullptr && !warm && !screening && o_.max_restoration_iterations > 0 &&
        iteration + 1 < max_iterations) {
      // The point joins the filter, so that restoration has to leave it (Ipopt's rule).
      if (!filter_has_point && !in_soft_phase)
        filter.emplace_back((1.0 - kFilterTheta) * theta, phi - kFilterPhi * theta);
      in_soft_phase = in_watchdog = false;
      soft_steps = shortened_steps = 0;
      const int budget = std::min(o_.max_restoration_iterations, max_iterations - iteration - 1);
      int steps = 0;
      const bool restored = restore(filter, budget, steps);
      iteration += steps;
      if (stopped_in_restoration_) {
        stopped = true;
        break;
      }
      if (!restored) {
        code = Code::kRestorationFailed;
        break;
      }
      last_alpha = last_alpha_z = 0.0;
      continue;
    }
    if (!accepted) {
      code = Code::kLineSearchFailed;
      break;
    }
    if (verdict == 1) filter.emplace_back((1.0 - kFilterTheta) * theta, phi - kFilterPhi * theta);
    if (used_soc) {
      dl = sol_soc.tail(m_);
    } else {
      dl = dlambda;
    }
    dual_steps(dw, dzl, dzu);
    const double alpha_z = soft ? alpha : dual_fraction(dzl, dzu, tau);
    if (!soft && !watchdog_step) shortened_steps = backtracks_taken > 0 ? shortened_steps + 1 : 0;
    last_alpha = alpha;
    last_alpha_z = alpha_z;
    w_ = w_trial;
    f_ = f_trial;
    g_ = g_trial;
    c_ = c_trial;
    lambda_ += alpha * dl;
    z_lower_ += alpha_z * dzl;
    z_upper_ += alpha_z * dzu;
    // A slack lost to rounding (w within eps of a bound) moves the bound a little (Ipopt's
    // slack correction), so that the barrier stays finite.
    for (int i = 0; i < nw_; ++i) {
      const double tiny = kTinySlack * std::max(1.0, std::abs(w_[i]));
      if (has_lower_[i] && w_[i] - lower_[i] < tiny)
        lower_[i] = w_[i] - kSlackMove * std::max(1.0, std::abs(lower_[i]));
      if (has_upper_[i] && upper_[i] - w_[i] < tiny)
        upper_[i] = w_[i] + kSlackMove * std::max(1.0, std::abs(upper_[i]));
    }
    for (int i = 0; i < nw_; ++i) {
      if (has_lower_[i]) {
        const double s = w_[i] - lower_[i];
        z_lower_[i] = std::clamp(z_lower_[i], mu_ / (kMultiplierSafeguard * s),
                                 kMultiplierSafeguard * mu_ / s);
      }
      if (has_upper_[i]) {
        const double s = upper_[i] - w_[i];
        z_upper_[i] = std::clamp(z_upper_[i], mu_ / (kMultiplierSafeguard * s),
                                 kMultiplierSafeguard * mu_ / s);
      }
    }
    // The next iteration needs the Hessian at the new iterate unless it stops on the budget.
    evaluate_derivatives(iteration + 1 < max_iterations);
  }

  result.solution = w_.head(n_);
  result.iterations = iteration;
  result.constraint_multipliers.resize(m_);
  for (int j = 0; j < m_; ++j)
    result.constraint_multipliers[j] = row_scale_[j] * lambda_[j] / objective_scale_;
  if (stopped) {
    result.status = context_.stop_status();
    result.message = context_.stop_message();
    result.backend_status = -1;
    result.backend_status_name = "STOPPED";
    return result;
  }
  result.backend_status = static_cast<int>(code);
  result.backend_status_name = code_name(code);
  switch (code) {
    case Code::kSolved:
    case Code::kAcceptable:
      result.status = SolverStatus::kConverged;
      break;
    case Code::kMaxIterations:
      result.status = SolverStatus::kBudgetExhausted;
      break;
    case Code::kStalled:
      result.status = SolverStatus::kStalled;
      break;
    case Code::kLineSearchFailed:
    case Code::kRestorationFailed:
      result.status = SolverStatus::kLineSearchFailed;
      break;
    case Code::kRegularizationFailed:
      result.status = SolverStatus::kBackendError;
      break;
  }
  result.message = std::string("sqp: ") + code_name(code) + " after " + std::to_string(iteration) +
                   " iterations (" + std::to_string(factorizations_) + " LDL' factorizations, " +
                   std::to_string(lu_factorizations_) + " LU, final mu " + num(mu_) +
                   (restorations_ > 0 ? "; " + std::to_string(restorations_) + " restorations, " +
                                            std::to_string(restoration_iterations_) + " iterations"
                                      : std::string()) +
                   ")";
  return result;
}

}  // namespace updraft::sqp::internal
