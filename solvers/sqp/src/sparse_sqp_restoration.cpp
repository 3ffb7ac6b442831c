// The feasibility restoration of the sparse SQP and its least-squares multipliers
// (SparseSqpRun::restore and SparseSqpRun::initialize_multipliers, sparse_sqp_run.hpp).
#include "sparse_sqp_run.hpp"
#include "updraft/sqp/restoration_nlp.hpp"

namespace updraft::sqp::internal {

// Least-squares multipliers: [I J'; J 0] [d; lambda] = [-(grad f - z_L + z_U); 0]; kept only if
// modest (as Ipopt's constr_mult_init_max).
void SparseSqpRun::initialize_multipliers() {
  if (m_ == 0) return;
  const int dim = nw_ + m_;
  Vector rhs = Vector::Zero(dim);
  rhs.head(nw_) = -(grad_ - z_lower_ + z_upper_);
  for (int i = 0; i < nw_; ++i)
    if (fixed_[i]) rhs[i] = 0.0;
  Vector sol;
  if (!factorize(nullptr, Vector::Ones(nw_), kStaticDc) || ldl_.negative_pivots() != m_ ||
      !solve(rhs, sol))
    return;
  if (sol.tail(m_).lpNorm<Eigen::Infinity>() <= 1e3) lambda_ = sol.tail(m_);
}

bool SparseSqpRun::restore(const std::vector<std::pair<double, double>>& filter, int budget,
                           int& iterations) {
  ++restorations_;
  const Vector x_ref = w_.head(n_);
  const RestorationNlp rp(p_, x_ref, std::sqrt(mu_), kRestorationPenalty);
  // p - q = r, the residual of each row against its bounds; each pair minimizes
  // rho (p + q) - mu (ln p + ln q) for that difference.
  const Bounds& cb = p_.constraint_bounds();
  Vector guess(n_ + 2 * m_);
  guess.head(n_) = x_ref;
  double r_max = 0.0;
  for (int j = 0; j < m_; ++j) {
    const double r = g_[j] - std::clamp(g_[j], cb.lower[j], cb.upper[j]);
    r_max = std::max(r_max, std::abs(r));
    const double a = (mu_ - kRestorationPenalty * r) / (2.0 * kRestorationPenalty);
    const double q = a + std::sqrt(a * a + mu_ * r / (2.0 * kRestorationPenalty));
    guess[n_ + m_ + j] = q;
    guess[n_ + j] = r + q;
  }
  const double theta_start = c_.lpNorm<1>();
  Vector w_new(nw_), g_new(m_), c_new(m_);
  double f_new = 0.0;
  RestorationMode mode;
  mode.initial_barrier = std::max(mu_, r_max);
  mode.max_iterations = budget;
  // The nested run passes its variables (x, p, q). Each check evaluates g(x) once; the last one,
  // at the point that ends the run, leaves that point's values in w_new, f_new, g_new, c_new.
  mode.check = [&](const Vector& v, int iteration) {
    const auto x = v.head(n_);
    p_.constraints(x, g_new);
    f_new = objective_scale_ * p_.objective(x);
    if (!context_.report(f_new / objective_scale_, violation(g_new), "sqp:restoration")) {
      stopped_in_restoration_ = true;
      return RestorationVerdict::kStop;
    }
    if (iteration == 0) return RestorationVerdict::kContinue;  // the failed point itself
    for (int i = 0; i < n_; ++i)  // strictly inside the (relaxed) bounds of this run
      if (!fixed_[i] &&
          ((has_lower_[i] && x[i] <= lower_[i]) || (has_upper_[i] && x[i] >= upper_[i])))
        return RestorationVerdict::kContinue;
    w_new.head(n_) = x;
    for (int k = 0; k < ns_; ++k) {
      const int i = n_ + k;
      const double push = 1e-8 * std::max(1.0, upper_[i] - lower_[i]);
      w_new[i] = std::clamp(g_new[slack_row_[k]], lower_[i] + push, upper_[i] - push);
    }
    residuals(w_new, g_new, c_new);
    if (!std::isfinite(f_new) || !c_new.allFinite()) return RestorationVerdict::kContinue;
    const double theta_new = c_new.lpNorm<1>();
    if (theta_new > kRestorationReduction * theta_start) return RestorationVerdict::kContinue;
    const double phi_new = barrier_value(w_new, f_new);
    for (const auto& [ft, fp] : filter)
      if (theta_new >= ft && phi_new >= fp) return RestorationVerdict::kContinue;
    return RestorationVerdict::kRestored;
  };
  SparseSqpOptions ro = o_;
  ro.max_restoration_iterations = 0;
  SparseSqpRun nested(ro, context_, rp, guess, &mode);
  const SolverResult r = nested.run();
  iterations = std::max(1, r.iterations);
  restoration_iterations_ += r.iterations;
  factorizations_ += nested.factorizations_;
  lu_factorizations_ += nested.lu_factorizations_;
  // Only a kRestored check ends the run at a point to take (w_new and the rest hold it).
  if (stopped_in_restoration_ || !nested.restored_) return false;
  w_ = w_new;
  f_ = f_new;
  g_ = g_new;
  c_ = c_new;
  for (int i = 0; i < nw_; ++i) {
    if (has_lower_[i]) z_lower_[i] = mu_ / (w_[i] - lower_[i]);
    if (has_upper_[i]) z_upper_[i] = mu_ / (upper_[i] - w_[i]);
  }
  evaluate_derivatives(false);
  initialize_multipliers();
  return true;
}

}  // namespace updraft::sqp::internal
