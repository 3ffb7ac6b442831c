#include "updraft/sqp/sparse_sqp.hpp"

#include <cholmod.h>
#include <umfpack.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "updraft/sqp/restoration_nlp.hpp"

namespace updraft::sqp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxGradientScale = 100.0;  // Ipopt's nlp_scaling_max_gradient
constexpr double kDualScaleMax = 100.0;      // s_max of the scaled KKT error
constexpr double kMultiplierSafeguard = 1e10;
constexpr double kFirstRegularization = 1e-4;
constexpr double kOneSidedDamping = 1e-5;  // kappa_d
constexpr double kTinySlack = 1e-15;       // relative slack treated as lost to rounding
constexpr double kSlackMove = 1.8e-12;     // eps^(3/4): the bound then moves this far (relative)
constexpr double kStaticDc = 1e-8;         // static regularization of the constraint block
constexpr double kSingularDc = 1e-6;       // ... raised to this when the matrix is singular
constexpr double kMaxRegularization = 1e40;
constexpr double kMinRegularization = 1e-20;
// Filter line search constants (Waechter & Biegler 2006, section 2.3, Ipopt's defaults).
constexpr double kFilterTheta = 1e-5;  // gamma_theta
constexpr double kFilterPhi = 1e-8;    // gamma_phi
constexpr double kSwitchDelta = 1.0;   // delta
constexpr double kSwitchTheta = 1.1;   // s_theta
constexpr double kSwitchPhi = 2.3;     // s_phi
constexpr double kAlphaMinFactor = 0.05;
constexpr int kMaxSoc = 4;
constexpr double kSocDecrease = 0.99;
// Feasibility restoration (restore()): the penalty rho of its l1 objective and the reduction of
// |c|_1 it must reach (Ipopt's defaults).
constexpr double kRestorationPenalty = 1000.0;
constexpr double kRestorationReduction = 0.9;
constexpr double kStallProgress = 0.5;    // progress: the KKT error halves,
constexpr double kStallObjective = 0.01;  // or the objective falls by 1 % (relative, at least 1)
constexpr int kRefinementSteps = 5;
constexpr double kRefinedResidual = 1e-12;  // relative to |rhs|_inf: refinement stops
constexpr double kAcceptedResidual = 1e-8;  // relative: a larger residual counts as singular

enum class Code {
  kSolved,
  kAcceptable,
  kMaxIterations,
  kStalled,
  kLineSearchFailed,
  kRestorationFailed,
  kRegularizationFailed
};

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

void require(bool ok, const std::string& field, const std::string& rule, double value) {
  if (!ok) {
    throw std::invalid_argument("SparseSqpOptions." + field + " must be " + rule + ", got " +
                                num(value));
  }
}

// The KKT matrix of the barrier problem with its fixed structure, and the position of every
// source entry (Hessian and Jacobian triplets, diagonals, slack columns) in its CSC values.
class KktMatrix {
 public:
  KktMatrix(const NlpProblem& p, int n, const std::vector<int>& slack_row,
            const std::vector<bool>& fixed)
      : nw_(n + static_cast<int>(slack_row.size())), m_(p.num_constraints()) {
    const int dim = nw_ + m_;
    const auto& hr = p.hessian_rows();
    const auto& hc = p.hessian_cols();
    const auto& jr = p.jacobian_rows();
    const auto& jc = p.jacobian_cols();
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(2 * hr.size() + 2 * jr.size() + dim + 2 * slack_row.size());
    for (std::size_t k = 0; k < hr.size(); ++k) {
      if (fixed[hr[k]] || fixed[hc[k]]) continue;
      t.emplace_back(hr[k], hc[k], 1.0);
      t.emplace_back(hc[k], hr[k], 1.0);
    }
    for (int i = 0; i < dim; ++i) t.emplace_back(i, i, 1.0);
    for (std::size_t k = 0; k < jr.size(); ++k) {
      if (fixed[jc[k]]) continue;
      t.emplace_back(nw_ + jr[k], jc[k], 1.0);
      t.emplace_back(jc[k], nw_ + jr[k], 1.0);
    }
    for (std::size_t k = 0; k < slack_row.size(); ++k) {
      t.emplace_back(nw_ + slack_row[k], n + static_cast<int>(k), 1.0);
      t.emplace_back(n + static_cast<int>(k), nw_ + slack_row[k], 1.0);
    }
    matrix_.resize(dim, dim);
    matrix_.setFromTriplets(t.begin(), t.end());
    matrix_.makeCompressed();

    hess_lower_.assign(hr.size(), -1);
    hess_upper_.assign(hr.size(), -1);
    for (std::size_t k = 0; k < hr.size(); ++k) {
      if (fixed[hr[k]] || fixed[hc[k]]) continue;
      hess_lower_[k] = position(hr[k], hc[k]);
      if (hr[k] != hc[k]) hess_upper_[k] = position(hc[k], hr[k]);
    }
    diagonal_.resize(dim);
    for (int i = 0; i < dim; ++i) diagonal_[i] = position(i, i);
    jac_.assign(jr.size(), -1);
    jac_t_.assign(jr.size(), -1);
    for (std::size_t k = 0; k < jr.size(); ++k) {
      if (fixed[jc[k]]) continue;
      jac_[k] = position(nw_ + jr[k], jc[k]);
      jac_t_[k] = position(jc[k], nw_ + jr[k]);
    }
    for (std::size_t k = 0; k < slack_row.size(); ++k) {
      slack_.push_back(position(nw_ + slack_row[k], n + static_cast<int>(k)));
      slack_t_.push_back(position(n + static_cast<int>(k), nw_ + slack_row[k]));
    }
  }

  // hessian: the problem's Hessian values (or nullptr for none); jacobian: the scaled Jacobian
  // values; slack_value: the slack columns' entries (-row scale); diagonal: added to the primal
  // diagonal (fixed variables get 1); dc: subtracted on the constraint diagonal.
  void assemble(const Vector* hessian, const Vector& jacobian, const Vector& slack_value,
                const Vector& diagonal, const std::vector<bool>& fixed, double dc) {
    double* v = matrix_.valuePtr();
    std::fill(v, v + matrix_.nonZeros(), 0.0);
    if (hessian != nullptr) {
      for (std::size_t k = 0; k < hess_lower_.size(); ++k) {
        if (hess_lower_[k] < 0) continue;
        v[hess_lower_[k]] += (*hessian)[k];
        if (hess_upper_[k] >= 0) v[hess_upper_[k]] += (*hessian)[k];
      }
    }
    for (int i = 0; i < nw_; ++i) v[diagonal_[i]] += fixed[i] ? 1.0 : diagonal[i];
    for (int j = 0; j < m_; ++j) v[diagonal_[nw_ + j]] -= dc;
    for (std::size_t k = 0; k < jac_.size(); ++k) {
      if (jac_[k] < 0) continue;
      v[jac_[k]] += jacobian[k];
      v[jac_t_[k]] += jacobian[k];
    }
    for (std::size_t k = 0; k < slack_.size(); ++k) {
      v[slack_[k]] += slack_value[k];
      v[slack_t_[k]] += slack_value[k];
    }
  }

  const Eigen::SparseMatrix<double>& matrix() const { return matrix_; }

 private:
  int position(int row, int col) const {
    const int* inner = matrix_.innerIndexPtr();
    const int* begin = inner + matrix_.outerIndexPtr()[col];
    const int* end = inner + matrix_.outerIndexPtr()[col + 1];
    const int* it = std::lower_bound(begin, end, row);
    if (it == end || *it != row) throw std::logic_error("KktMatrix: entry missing");
    return static_cast<int>(it - inner);
  }

  int nw_, m_;
  Eigen::SparseMatrix<double> matrix_;
  std::vector<int> hess_lower_, hess_upper_, diagonal_, jac_, jac_t_, slack_, slack_t_;
};

// CHOLMOD's simplicial LDL' of the symmetric KKT matrix (its lower triangle is read): AMD
// ordering once, then numeric factorizations without pivoting. D's signs give the inertia
// (Sylvester); a zero or non-finite pivot is reported as a failed factorization.
// The AMD permutation P is applied once, to the structure: analyze() keeps the upper triangle of
// P A P' with the position of each of its entries in A's values, and a factor of it in its
// natural order. A numeric factorization then gathers A's values and runs CHOLMOD's row
// factorization on them directly; given A itself and the AMD factor, CHOLMOD would form
// triu(P A P') by a transpose on every factorization. The entries keep the order within each
// column that CHOLMOD's transpose gives them, so the factor and every solve are the same to the
// last bit.
class LdlFactor {
 public:
  LdlFactor() {
    cholmod_start(&common_);
    common_.supernodal = CHOLMOD_SIMPLICIAL;
    common_.final_ll = 0;
    common_.nmethods = 1;
    common_.method[0].ordering = CHOLMOD_AMD;
    common_.print = 0;
    common_.error_handler = nullptr;
  }
  ~LdlFactor() {
    if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
    if (x_ != nullptr) cholmod_free_dense(&x_, &common_);
    if (y_ != nullptr) cholmod_free_dense(&y_, &common_);
    if (e_ != nullptr) cholmod_free_dense(&e_, &common_);
    cholmod_finish(&common_);
  }
  LdlFactor(const LdlFactor&) = delete;
  LdlFactor& operator=(const LdlFactor&) = delete;

  bool analyze(const Eigen::SparseMatrix<double>& a) {
    // The AMD ordering (with CHOLMOD's postorder) of A ...
    cholmod_sparse view = sparse_view(a.rows(), a.nonZeros(), a.outerIndexPtr(), a.innerIndexPtr(),
                                      a.valuePtr(), -1, true);
    cholmod_factor* ordering = cholmod_analyze(&view, &common_);
    if (ordering == nullptr || common_.status != CHOLMOD_OK) {
      if (ordering != nullptr) cholmod_free_factor(&ordering, &common_);
      return false;
    }
    const int n = static_cast<int>(a.rows());
    const auto* perm = static_cast<const int*>(ordering->Perm);
    perm_.assign(perm, perm + n);
    cholmod_free_factor(&ordering, &common_);
    // ... and the upper triangle of P A P' (row i of it is row perm_[i] of A): entry (i, j) of
    // A's lower triangle goes to column max(i', j') (i' = inverse[i]), in the order of CHOLMOD's
    // transpose (by j', then by its position in A), so its rows are not sorted.
    std::vector<int> inverse(n);
    for (int i = 0; i < n; ++i) inverse[perm_[i]] = i;
    std::vector<std::array<int, 4>> entries;  // (column, j', position in A, row)
    const int* outer = a.outerIndexPtr();
    const int* inner = a.innerIndexPtr();
    for (int j = 0; j < n; ++j)
      for (int q = outer[j]; q < outer[j + 1]; ++q) {
        if (inner[q] < j) continue;  // A's lower triangle only, as CHOLMOD reads it
        const int pi = inverse[inner[q]], pj = inverse[j];
        entries.push_back({std::max(pi, pj), pj, q, std::min(pi, pj)});
      }
    std::sort(entries.begin(), entries.end());
    outer_.assign(n + 1, 0);
    inner_.resize(entries.size());
    source_.resize(entries.size());
    values_.resize(entries.size());
    for (std::size_t q = 0; q < entries.size(); ++q) {
      ++outer_[entries[q][0] + 1];
      inner_[q] = entries[q][3];
      source_[q] = entries[q][2];
    }
    for (int j = 0; j < n; ++j) outer_[j + 1] += outer_[j];
    rhs_.resize(n);
    // The factor of P A P' in its natural order (the AMD factor's postorder is in P already).
    cholmod_sparse permuted = sparse_view(n, static_cast<long>(entries.size()), outer_.data(),
                                          inner_.data(), values_.data(), 1, false);
    if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
    common_.nmethods = 1;
    common_.method[0].ordering = CHOLMOD_NATURAL;
    common_.postorder = 0;
    factor_ = cholmod_analyze(&permuted, &common_);
    return factor_ != nullptr && common_.status == CHOLMOD_OK;
  }
  // False on a zero or non-finite pivot (a singular matrix).
  bool factorize(const Eigen::SparseMatrix<double>& a) {
    const double* v = a.valuePtr();
    for (std::size_t q = 0; q < source_.size(); ++q) values_[q] = v[source_[q]];
    cholmod_sparse view =
        sparse_view(static_cast<long>(perm_.size()), static_cast<long>(values_.size()),
                    outer_.data(), inner_.data(), values_.data(), 1, false);
    negative_ = 0;
    if (!cholmod_factorize(&view, factor_, &common_) || common_.status != CHOLMOD_OK ||
        factor_->minor < factor_->n)
      return false;
    const auto* p = static_cast<const int*>(factor_->p);
    const auto* x = static_cast<const double*>(factor_->x);
    for (std::size_t j = 0; j < factor_->n; ++j) {
      const double d = x[p[j]];
      if (!(std::abs(d) > 0.0) || !std::isfinite(d)) return false;
      if (d < 0.0) ++negative_;
    }
    return true;
  }
  int negative_pivots() const { return negative_; }
  bool solve(const Vector& rhs, Vector& out) {
    const int n = static_cast<int>(perm_.size());
    for (int i = 0; i < n; ++i) rhs_[i] = rhs[perm_[i]];
    cholmod_dense b;
    b.nrow = b.nzmax = b.d = static_cast<std::size_t>(n);
    b.ncol = 1;
    b.x = rhs_.data();
    b.z = nullptr;
    b.xtype = CHOLMOD_REAL;
    b.dtype = CHOLMOD_DOUBLE;
    if (!cholmod_solve2(CHOLMOD_A, factor_, &b, nullptr, &x_, nullptr, &y_, &e_, &common_))
      return false;
    const auto* x = static_cast<const double*>(x_->x);
    out.resize(n);
    for (int i = 0; i < n; ++i) out[perm_[i]] = x[i];
    return out.allFinite();
  }

 private:
  static cholmod_sparse sparse_view(long n, long nnz, const int* outer, const int* inner,
                                    const double* values, int stype, bool sorted) {
    cholmod_sparse s;
    s.nrow = s.ncol = static_cast<std::size_t>(n);
    s.nzmax = static_cast<std::size_t>(nnz);
    s.p = const_cast<int*>(outer);
    s.i = const_cast<int*>(inner);
    s.nz = nullptr;
    s.x = const_cast<double*>(values);
    s.z = nullptr;
    s.stype = stype;
    s.itype = CHOLMOD_INT;
    s.xtype = CHOLMOD_REAL;
    s.dtype = CHOLMOD_DOUBLE;
    s.sorted = sorted ? 1 : 0;
    s.packed = 1;
    return s;
  }

  cholmod_common common_;
  cholmod_factor* factor_ = nullptr;
  cholmod_dense *x_ = nullptr, *y_ = nullptr, *e_ = nullptr;
  int negative_ = 0;
  std::vector<int> perm_;           // row i of P A P' is row perm_[i] of A
  std::vector<int> outer_, inner_;  // triu(P A P'), CSC
  std::vector<int> source_;         // the position of each of its entries in A's values
  std::vector<double> values_, rhs_;
};

// UMFPACK LU (with pivoting) of the same KKT matrix, for the steps whose LDL' solve is not
// accurate (small pivots): the symbolic analysis on first use, numeric factorizations after.
class LuFactor {
 public:
  LuFactor() {
    umfpack_di_defaults(control_);
    control_[UMFPACK_STRATEGY] = UMFPACK_STRATEGY_SYMMETRIC;
  }
  ~LuFactor() {
    if (numeric_ != nullptr) umfpack_di_free_numeric(&numeric_);
    if (symbolic_ != nullptr) umfpack_di_free_symbolic(&symbolic_);
  }
  LuFactor(const LuFactor&) = delete;
  LuFactor& operator=(const LuFactor&) = delete;

  bool factorize(const Eigen::SparseMatrix<double>& a) {
    const int n = static_cast<int>(a.rows());
    if (symbolic_ == nullptr &&
        umfpack_di_symbolic(n, n, a.outerIndexPtr(), a.innerIndexPtr(), a.valuePtr(), &symbolic_,
                            control_, info_) != UMFPACK_OK)
      return false;
    if (numeric_ != nullptr) umfpack_di_free_numeric(&numeric_);
    a_ = &a;
    return umfpack_di_numeric(a.outerIndexPtr(), a.innerIndexPtr(), a.valuePtr(), symbolic_,
                              &numeric_, control_, info_) == UMFPACK_OK;
  }
  bool solve(const Vector& rhs, Vector& out) {
    out.resize(rhs.size());
    return umfpack_di_solve(UMFPACK_A, a_->outerIndexPtr(), a_->innerIndexPtr(), a_->valuePtr(),
                            out.data(), rhs.data(), numeric_, control_, info_) == UMFPACK_OK &&
           out.allFinite();
  }

 private:
  double control_[UMFPACK_CONTROL];
  double info_[UMFPACK_INFO];
  void* symbolic_ = nullptr;
  void* numeric_ = nullptr;
  const Eigen::SparseMatrix<double>* a_ = nullptr;
};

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
               const Vector& guess, const RestorationMode* mode = nullptr)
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
  // last nonzero dw between iterations. False if dw exceeds kMaxRegularization.
  bool newton_step(const Vector& sigma, const Vector& rhs, Vector& sol, double& last_dw) {
    double dwr = 0.0, dc = kStaticDc;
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

SolverResult SparseSqpRun::run() {
  SolverResult result;
  const bool warm = context_.options().warm_start && mode_ == nullptr;
  const bool screening = context_.options().screening;
  mu_ = mode_ != nullptr ? mode_->initial_barrier
                         : (warm ? o_.warm_start_barrier : o_.initial_barrier);
  const int warm_budget = context_.options().warm_start_max_iterations >= 0
                              ? context_.options().warm_start_max_iterations
                              : o_.warm_start_max_iterations;
  const int max_iterations =
      mode_ != nullptr ? mode_->max_iterations
                       : (warm ? std::min(o_.max_iterations, warm_budget) : o_.max_iterations);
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
    } else if (!context_.report(f_ / objective_scale_, viol, "sqp")) {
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

    if (!newton_step(sigma, rhs, sol, last_dw)) {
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

}  // namespace

void SparseSqpOptions::validate() const {
  require(tolerance > 0.0, "tolerance", "> 0", tolerance);
  require(constraint_tolerance > 0.0, "constraint_tolerance", "> 0", constraint_tolerance);
  require(acceptable_tolerance >= tolerance, "acceptable_tolerance", ">= tolerance",
          acceptable_tolerance);
  require(acceptable_iterations >= 1, "acceptable_iterations", ">= 1", acceptable_iterations);
  require(max_iterations >= 0, "max_iterations", ">= 0", max_iterations);
  require(stall_iterations >= 1, "stall_iterations", ">= 1", stall_iterations);
  require(initial_barrier > 0.0 && std::isfinite(initial_barrier), "initial_barrier",
          "finite and > 0", initial_barrier);
  require(barrier_decrease > 0.0 && barrier_decrease < 1.0, "barrier_decrease", "in (0, 1)",
          barrier_decrease);
  require(bound_push > 0.0 && bound_push < 0.5, "bound_push", "in (0, 0.5)", bound_push);
  require(warm_start_barrier > 0.0 && std::isfinite(warm_start_barrier), "warm_start_barrier",
          "finite and > 0", warm_start_barrier);
  require(warm_start_bound_push > 0.0 && warm_start_bound_push < 0.5, "warm_start_bound_push",
          "in (0, 0.5)", warm_start_bound_push);
  require(warm_start_max_iterations >= 0, "warm_start_max_iterations", ">= 0",
          warm_start_max_iterations);
  require(max_restoration_iterations >= 0, "max_restoration_iterations", ">= 0",
          max_restoration_iterations);
  require(soft_restoration_reduction >= 0.0 && soft_restoration_reduction < 1.0,
          "soft_restoration_reduction", "in [0, 1)", soft_restoration_reduction);
  require(max_soft_restoration_steps >= 0, "max_soft_restoration_steps", ">= 0",
          max_soft_restoration_steps);
  require(watchdog_trigger >= 0, "watchdog_trigger", ">= 0", watchdog_trigger);
  require(watchdog_trial_iterations >= 1, "watchdog_trial_iterations", ">= 1",
          watchdog_trial_iterations);
  require(bound_relax >= 0.0 && bound_relax < 1e-2, "bound_relax", "in [0, 0.01)", bound_relax);
  require(armijo > 0.0 && armijo < 0.5, "armijo", "in (0, 0.5)", armijo);
  require(max_backtracks >= 1, "max_backtracks", ">= 1", max_backtracks);
}

std::string SparseSqpSolver::check_nlp_problem(const NlpProblem& problem) const {
  if (!problem.has_hessian()) {
    return "the sqp solver needs the exact Hessian of the Lagrangian (NlpProblem::has_hessian)";
  }
  return {};
}

SolverResult SparseSqpSolver::do_solve_nlp(const NlpProblem& problem, const Vector& guess,
                                           NlpSolveContext& context) const {
  (void)problem;  // evaluated through the context's counting view
  SparseSqpRun run(options_, context, context.problem(), guess);
  return run.run();
}

}  // namespace updraft::sqp
