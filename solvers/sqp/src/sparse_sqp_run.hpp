#pragma once
// One solve of the sparse SQP (sparse_sqp.hpp), private to solvers/sqp: the barrier problem in
// w = (x, s), its scaling, the iterate and the helpers of the Newton step. sparse_sqp_run.cpp holds
// the iteration (barrier update, Newton step, filter line search with second-order corrections,
// watchdog, soft restoration), sparse_sqp_restoration.cpp the feasibility restoration and the
// least-squares multipliers, sparse_kkt.{hpp,cpp} the KKT matrix and its factorizations.

#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sparse_kkt.hpp"
#include "updraft/solvers/nlp.hpp"
#include "updraft/sqp/sparse_sqp.hpp"

namespace updraft::sqp::internal {

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kMaxGradientScale = 100.0;  // Ipopt's nlp_scaling_max_gradient
inline constexpr double kDualScaleMax = 100.0;      // s_max of the scaled KKT error
inline constexpr double kMultiplierSafeguard = 1e10;
inline constexpr double kFirstRegularization = 1e-4;
inline constexpr double kOneSidedDamping = 1e-5;  // kappa_d
inline constexpr double kTinySlack = 1e-15;       // relative slack treated as lost to rounding
// eps^(3/4): a bound that a slack lost to rounding touches moves this far (relative).
inline constexpr double kSlackMove = 1.8e-12;
// The static regularization dc of the constraint block, raised to kSingularDc when the matrix is
// singular.
inline constexpr double kStaticDc = 1e-8;
inline constexpr double kSingularDc = 1e-6;
inline constexpr double kMaxRegularization = 1e40;
inline constexpr double kMinRegularization = 1e-20;
// Filter line search constants (Waechter & Biegler 2006, section 2.3, Ipopt's defaults).
inline constexpr double kFilterTheta = 1e-5;  // gamma_theta
inline constexpr double kFilterPhi = 1e-8;    // gamma_phi
inline constexpr double kSwitchDelta = 1.0;   // delta
inline constexpr double kSwitchTheta = 1.1;   // s_theta
inline constexpr double kSwitchPhi = 2.3;     // s_phi
inline constexpr double kAlphaMinFactor = 0.05;
inline constexpr int kMaxSoc = 4;
inline constexpr double kSocDecrease = 0.99;
// Feasibility restoration (restore()): the penalty rho of its l1 objective and the reduction of
// |c|_1 it must reach (Ipopt's defaults).
inline constexpr double kRestorationPenalty = 1000.0;
inline constexpr double kRestorationReduction = 0.9;
// Progress against the stall test: the KKT error halves, or the objective falls by 1 % (relative,
// at least 1).
inline constexpr double kStallProgress = 0.5;
inline constexpr double kStallObjective = 0.01;
inline constexpr int kRefinementSteps = 5;
inline constexpr double kRefinedResidual = 1e-12;  // relative to |rhs|_inf: refinement stops
inline constexpr double kAcceptedResidual = 1e-8;  // relative: a larger residual counts as singular

enum class Code {
  kSolved,
  kAcceptable,
  kMaxIterations,
  kStalled,
  kLineSearchFailed,
  kRestorationFailed,
  kRegularizationFailed
};

// The status name of `c` (SolverResult::backend_status_name).
const char* code_name(Code c);

// `v` in %.6g.
std::string num(double v);

// A run that solves a restoration problem for another run: its barrier and iteration budget, and
// `check`, called at the top of every iteration with the run's variables and iteration in place of
// the context's report: kRestored ends the run (code SOLVED), kStop stops it.
enum class RestorationVerdict { kContinue, kRestored, kStop };
struct RestorationMode {
  double initial_barrier = 0.0;
  int max_iterations = 0;
  std::function<RestorationVerdict(const Vector& v, int iteration)> check;
};

// One solve's state: the barrier problem in w = (x, s), its scaling and the iterate.
class SparseSqpRun {
 public:
  // `problem` is the context's counting view, or a RestorationNlp around it (with `mode`).
  SparseSqpRun(const SparseSqpOptions& options, NlpSolveContext& context, const NlpProblem& problem,
               const Vector& guess, const RestorationMode* mode = nullptr);

  SolverResult run();

 private:
  // Feasibility restoration, when the filter line search finds no acceptable step: this SQP on
  // RestorationNlp around x (zeta = sqrt(mu), barrier max(mu, |c|_inf), at most `budget`
  // iterations, no restoration of its own), from p, q that solve its barrier problem for fixed x
  // (Ipopt's closed form). It ends as soon as its x has |c|_1 <= 0.9 |c|_1 of the failed point and
  // the filter accepts the point, which is then taken with fresh derivatives, bound multipliers
  // mu / s and least-squares constraint multipliers. False if it ends elsewhere (e.g. at a local
  // minimizer of the infeasibility) or is stopped; `iterations` counts its iterations.
  bool restore(const std::vector<std::pair<double, double>>& filter, int budget, int& iterations);
  void push_into_interior(int begin, int end) {
    const double bound_push = context_.options().warm_start || mode_ != nullptr
                                  ? o_.warm_start_bound_push
                                  : o_.bound_push;
    for (int i = begin; i < end; ++i) {
      if (fixed_[i]) {
        w_[i] = lower_[i];
        continue;
      }
      const double l = lower_[i], u = upper_[i];
      const double width = u - l;
      if (std::isfinite(l)) {
        const double push = std::min(bound_push * std::max(1.0, std::abs(l)),
                                     std::isfinite(width) ? bound_push * width : kInf);
        w_[i] = std::max(w_[i], l + push);
      }
      if (std::isfinite(u)) {
        const double push = std::min(bound_push * std::max(1.0, std::abs(u)),
                                     std::isfinite(width) ? bound_push * width : kInf);
        w_[i] = std::min(w_[i], u - push);
      }
    }
  }

  void initialize_scaling() {
    Vector gx(n_);
    p_.objective_gradient(w_.head(n_), gx);
    const double gmax = gx.lpNorm<Eigen::Infinity>();
    objective_scale_ = gmax > kMaxGradientScale ? kMaxGradientScale / gmax : 1.0;
    p_.jacobian_values(w_.head(n_), jac_raw_);
    Vector row_max = Vector::Zero(m_);
    const auto& jr = p_.jacobian_rows();
    for (int k = 0; k < jac_raw_.size(); ++k)
      row_max[jr[k]] = std::max(row_max[jr[k]], std::abs(jac_raw_[k]));
    for (int j = 0; j < m_; ++j)
      row_scale_[j] = row_max[j] > kMaxGradientScale ? kMaxGradientScale / row_max[j] : 1.0;
    for (int k = 0; k < ns_; ++k) slack_value_[k] = -row_scale_[slack_row_[k]];
  }

  // Scaled f(x) and c(w) at `w`, from a fresh g(x); false if not finite.
  bool evaluate_values(const Vector& w, double& f, Vector& g, Vector& c) const {
    f = objective_scale_ * p_.objective(w.head(n_));
    p_.constraints(w.head(n_), g);
    residuals(w, g, c);
    return std::isfinite(f) && c.allFinite();
  }

  // Scaled c(w) from g(x).
  void residuals(const Vector& w, const Vector& g, Vector& c) const {
    const Bounds& cb = p_.constraint_bounds();
    for (int j = 0; j < m_; ++j) {
      const int k = slack_of_row_[j];
      c[j] = row_scale_[j] * (g[j] - (k < 0 ? cb.lower[j] : w[n_ + k]));
    }
  }

  // The gradient and Jacobian at w_, and with `with_hessian` the Hessian of the Lagrangian at
  // (w_, lambda_) too, from one call (MultipleShootingNlp shares its RK4 pass between the two).
  void evaluate_derivatives(bool with_hessian) {
    p_.objective_gradient(w_.head(n_), grad_.head(n_));
    grad_.head(n_) *= objective_scale_;
    grad_.tail(ns_).setZero();
    if (with_hessian) {
      set_hessian_multipliers();
      p_.jacobian_and_hessian_values(w_.head(n_), objective_scale_, hess_lambda_, jac_raw_, hess_);
    } else {
      p_.jacobian_values(w_.head(n_), jac_raw_);
    }
    hessian_current_ = with_hessian;
    const auto& jr = p_.jacobian_rows();
    for (int k = 0; k < jac_.size(); ++k) jac_[k] = row_scale_[jr[k]] * jac_raw_[k];
  }

  // The multipliers of the unscaled rows (the Hessian is of the unscaled problem).
  void set_hessian_multipliers() {
    for (int j = 0; j < m_; ++j) hess_lambda_[j] = row_scale_[j] * lambda_[j];
  }

  double barrier_value(const Vector& w, double f) const {
    double phi = f;
    for (int i = 0; i < nw_; ++i) {
      if (has_lower_[i]) phi -= mu_ * std::log(w[i] - lower_[i]);
      if (has_upper_[i]) phi -= mu_ * std::log(upper_[i] - w[i]);
      // Ipopt's damping of variables bounded on one side only.
      if (has_lower_[i] && !has_upper_[i]) phi += kOneSidedDamping * mu_ * (w[i] - lower_[i]);
      if (has_upper_[i] && !has_lower_[i]) phi += kOneSidedDamping * mu_ * (upper_[i] - w[i]);
    }
    return phi;
  }

  // out = J_w' v (slack columns included).
  void jacobian_transpose_times(const Vector& v, Vector& out) const {
    jacobian_transpose_times(jac_, v, out);
  }
  // J' v with the scaled Jacobian values `jac` (the slack columns included).
  void jacobian_transpose_times(const Vector& jac, const Vector& v, Vector& out) const {
    out.setZero();
    const auto& jr = p_.jacobian_rows();
    const auto& jc = p_.jacobian_cols();
    for (int k = 0; k < jac.size(); ++k) out[jc[k]] += jac[k] * v[jr[k]];
    for (int k = 0; k < ns_; ++k) out[n_ + k] += slack_value_[k] * v[slack_row_[k]];
  }

  double violation(const Vector& g) const {
    return constraint_violation(p_.constraint_bounds(), g);
  }

  // Largest step in (0, 1] keeping v + a dv at least (1 - tau) of its distance to the bounds.
  double fraction_to_boundary(const Vector& dw, double tau) const {
    double a = 1.0;
    for (int i = 0; i < nw_; ++i) {
      if (has_lower_[i] && dw[i] < 0.0) a = std::min(a, -tau * (w_[i] - lower_[i]) / dw[i]);
      if (has_upper_[i] && dw[i] > 0.0) a = std::min(a, tau * (upper_[i] - w_[i]) / dw[i]);
    }
    return a;
  }

  void dual_steps(const Vector& dw, Vector& dzl, Vector& dzu) const {
    for (int i = 0; i < nw_; ++i) {
      dzl[i] = dzu[i] = 0.0;
      if (has_lower_[i]) {
        const double s = w_[i] - lower_[i];
        dzl[i] = (mu_ - z_lower_[i] * s - z_lower_[i] * dw[i]) / s;
      }
      if (has_upper_[i]) {
        const double s = upper_[i] - w_[i];
        dzu[i] = (mu_ - z_upper_[i] * s + z_upper_[i] * dw[i]) / s;
      }
    }
  }

  double dual_fraction(const Vector& dzl, const Vector& dzu, double tau) const {
    double a = 1.0;
    for (int i = 0; i < nw_; ++i) {
      if (has_lower_[i] && dzl[i] < 0.0) a = std::min(a, -tau * z_lower_[i] / dzl[i]);
      if (has_upper_[i] && dzu[i] < 0.0) a = std::min(a, -tau * z_upper_[i] / dzu[i]);
    }
    return a;
  }

  // Ipopt's primal-dual error of the barrier problem at (w, lambda, z) with the scaled gradient
  // `grad` and scaled Jacobian values `jac` at w, and c = c(w): the 1-norms of the dual residual,
  // c and the complementarity against mu, over their number of entries. `work` has nw_.
  double primal_dual_error(const Vector& w, const Vector& grad, const Vector& jac, const Vector& c,
                           const Vector& lambda, const Vector& zl, const Vector& zu,
                           Vector& work) const {
    jacobian_transpose_times(jac, lambda, work);
    work += grad - zl + zu;
    double dual = 0.0, compl_sum = 0.0;
    int nbounds = 0;
    for (int i = 0; i < nw_; ++i) {
      if (!fixed_[i]) dual += std::abs(work[i]);
      if (has_lower_[i]) {
        compl_sum += std::abs((w[i] - lower_[i]) * zl[i] - mu_);
        ++nbounds;
      }
      if (has_upper_[i]) {
        compl_sum += std::abs((upper_[i] - w[i]) * zu[i] - mu_);
        ++nbounds;
      }
    }
    return (dual + c.lpNorm<1>() + compl_sum) / std::max(1, nw_ + m_ + nbounds);
  }

  // Scaled KKT error of the barrier problem with parameter `mu` (0: of the NLP itself).
  double kkt_error(const Vector& dual_residual, double mu) const {
    double zsum = 0.0, compl_max = 0.0;
    for (int i = 0; i < nw_; ++i) {
      zsum += z_lower_[i] + z_upper_[i];
      if (has_lower_[i])
        compl_max = std::max(compl_max, std::abs((w_[i] - lower_[i]) * z_lower_[i] - mu));
      if (has_upper_[i])
        compl_max = std::max(compl_max, std::abs((upper_[i] - w_[i]) * z_upper_[i] - mu));
    }
    const int nbounds = std::max(1, nw_);
    const double sc = std::max(kDualScaleMax, zsum / nbounds) / kDualScaleMax;
    const double sd =
        std::max(kDualScaleMax, (lambda_.lpNorm<1>() + zsum) / std::max(1, m_ + nbounds)) /
        kDualScaleMax;
    return std::max({dual_residual.lpNorm<Eigen::Infinity>() / sd,
                     m_ > 0 ? c_.lpNorm<Eigen::Infinity>() : 0.0, compl_max / sc});
  }

  // Sigma = Z_L / (w - l) + Z_U / (u - w) and the gradient of the barrier objective.
  void barrier_terms(Vector& sigma, Vector& grad_phi) const {
    grad_phi = grad_;
    for (int i = 0; i < nw_; ++i) {
      sigma[i] = 0.0;
      if (has_lower_[i]) {
        const double s = w_[i] - lower_[i];
        sigma[i] += z_lower_[i] / s;
        grad_phi[i] -= mu_ / s;
      }
      if (has_upper_[i]) {
        const double s = upper_[i] - w_[i];
        sigma[i] += z_upper_[i] / s;
        grad_phi[i] += mu_ / s;
      }
      if (has_lower_[i] && !has_upper_[i]) grad_phi[i] += kOneSidedDamping * mu_;
      if (has_upper_[i] && !has_lower_[i]) grad_phi[i] -= kOneSidedDamping * mu_;
    }
  }

  // The Newton step with inertia correction: taken once the KKT matrix has exactly m negative
  // eigenvalues (W + Sigma + dw I positive definite on the null space of J). last_dw carries the
  // last nonzero dw between iterations; perturbed_in_a_row counts the iterations in a row that
  // needed dw > 0, and from SparseSqpOptions::degenerate_hessian_iterations of them on the first
  // trial is last_dw / 3 instead of 0. False if dw exceeds kMaxRegularization.
  bool newton_step(const Vector& sigma, const Vector& rhs, Vector& sol, double& last_dw,
                   int& perturbed_in_a_row) {
    const bool degenerate = o_.degenerate_hessian_iterations > 0 && last_dw > 0.0 &&
                            perturbed_in_a_row >= o_.degenerate_hessian_iterations;
    double dwr = degenerate ? std::max(kMinRegularization, last_dw / 3.0) : 0.0;
    double dc = kStaticDc;
    const bool first_increase = last_dw == 0.0;
    for (;;) {
      diagonal_ = sigma.array() + dwr;
      bool singular = !factorize(&hess_, diagonal_, dc);
      if (singular && dc < kSingularDc && m_ > 0) {
        dc = kSingularDc;
        singular = !factorize(&hess_, diagonal_, dc);
      }
      if (!singular && ldl_.negative_pivots() == m_ && solve(rhs, sol)) break;
      if (dwr == 0.0) {
        dwr = last_dw == 0.0 ? kFirstRegularization : std::max(kMinRegularization, last_dw / 3.0);
      } else {
        dwr *= first_increase ? 100.0 : 8.0;
      }
      if (dwr > kMaxRegularization) return false;
    }
    if (dwr > 0.0) last_dw = dwr;
    perturbed_in_a_row = dwr > 0.0 ? perturbed_in_a_row + 1 : 0;
    return true;
  }

  // Assembles and factorizes the KKT matrix with dc on its constraint diagonal; false if it is
  // singular.
  bool factorize(const Vector* hessian, const Vector& diagonal, double dc) {
    kkt_->assemble(hessian, jac_, slack_value_, diagonal, fixed_, dc);
    factor_dc_ = dc;
    use_lu_ = false;
    ++factorizations_;
    return ldl_.factorize(kkt_->matrix());
  }

  // Solves with the current factorization. Its dc is a static regularization: iterative
  // refinement against the matrix without it gives the unregularized step; if that does not
  // converge (J rank-deficient), the regularized step is taken. When the LDL' solve is not accurate
  // (small pivots, no pivoting), the same matrix is factorized by UMFPACK's LU and solved again.
  // False if no solve reaches kAcceptedResidual.
  bool solve(const Vector& rhs, Vector& sol) {
    if (!use_lu_) {
      if (refined_solve(rhs, sol, true) || refined_solve(rhs, sol, false)) return true;
      ++lu_factorizations_;
      if (!lu_.factorize(kkt_->matrix())) return false;
      use_lu_ = true;
    }
    return refined_solve(rhs, sol, true) || refined_solve(rhs, sol, false);
  }

  bool base_solve(const Vector& rhs, Vector& sol) {
    return use_lu_ ? lu_.solve(rhs, sol) : ldl_.solve(rhs, sol);
  }

  bool refined_solve(const Vector& rhs, Vector& sol, bool remove_dc) {
    if (!base_solve(rhs, sol)) return false;
    const double scale = std::max(1.0, rhs.lpNorm<Eigen::Infinity>());
    for (int k = 0;; ++k) {
      residual_ = rhs - kkt_->matrix().selfadjointView<Eigen::Lower>() * sol;
      if (remove_dc) residual_.tail(m_) -= factor_dc_ * sol.tail(m_);
      const double r = residual_.lpNorm<Eigen::Infinity>();
      if (!std::isfinite(r)) return false;
      if (r <= kRefinedResidual * scale) return true;
      if (k == kRefinementSteps) return r <= kAcceptedResidual * scale;
      if (!base_solve(residual_, correction_)) return false;
      sol += correction_;
    }
  }

  void initialize_multipliers();

  // The iterate and step where a watchdog started, and the quantities its tests compare with.
  struct WatchdogPoint {
    // Sized once per solve, so that a watchdog does not allocate inside the iterations.
    WatchdogPoint(int nw, int m)
        : w(nw),
          g(m),
          c(m),
          lambda(m),
          z_lower(nw),
          z_upper(nw),
          lower(nw),
          upper(nw),
          dw(nw),
          dlambda(m) {}
    Vector w, g, c, lambda, z_lower, z_upper, lower, upper, dw, dlambda;
    double f = 0.0, theta = 0.0, phi = 0.0, dphi = 0.0, alpha_max = 0.0;
    // save: copies the run's iterate and the step quantities here; otherwise back into them.
    void transfer(SparseSqpRun& r, Vector& step, Vector& step_lambda, double& th, double& ph,
                  double& dph, double& a_max, bool save) {
      const auto copy = [save](auto& here, auto& there) {
        if (save) {
          here = there;
        } else {
          there = here;
        }
      };
      copy(w, r.w_);
      copy(f, r.f_);
      copy(g, r.g_);
      copy(c, r.c_);
      copy(lambda, r.lambda_);
      copy(z_lower, r.z_lower_);
      copy(z_upper, r.z_upper_);
      copy(lower, r.lower_);
      copy(upper, r.upper_);
      copy(dw, step);
      copy(dlambda, step_lambda);
      copy(theta, th);
      copy(phi, ph);
      copy(dphi, dph);
      copy(alpha_max, a_max);
    }
  };

  const SparseSqpOptions& o_;
  NlpSolveContext& context_;
  const NlpProblem& p_;
  const RestorationMode* mode_;  // non-null: this run restores another's feasibility
  const int n_, m_;
  int ns_ = 0, nw_ = 0;
  std::vector<int> slack_row_, slack_of_row_;
  Vector lower_, upper_;
  std::vector<bool> fixed_, has_lower_, has_upper_;
  double objective_scale_ = 1.0;
  Vector row_scale_, slack_value_;
  Vector w_, grad_, g_, c_, jac_raw_, jac_, hess_, lambda_, hess_lambda_, z_lower_, z_upper_;
  bool hessian_current_ = false;  // hess_ holds the Hessian at (w_, lambda_)
  double f_ = 0.0;
  double mu_ = 0.1;
  std::unique_ptr<KktMatrix> kkt_;
  LdlFactor ldl_;
  LuFactor lu_;
  bool use_lu_ = false;
  long lu_factorizations_ = 0;
  double factor_dc_ = 0.0;
  Vector residual_, correction_, diagonal_;
  long factorizations_ = 0;
  int restorations_ = 0, restoration_iterations_ = 0;
  bool stopped_in_restoration_ = false;
  bool restored_ = false;  // a restoration run that ended at a point its caller accepts
};

}  // namespace updraft::sqp::internal
