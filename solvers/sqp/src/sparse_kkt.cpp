#include "sparse_kkt.hpp"

#include <cholmod.h>
#include <umfpack.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace updraft::sqp::internal {

KktMatrix::KktMatrix(const NlpProblem& p, int n, const std::vector<int>& slack_row,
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

void KktMatrix::assemble(const Vector* hessian, const Vector& jacobian, const Vector& slack_value,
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

int KktMatrix::position(int row, int col) const {
  const int* inner = matrix_.innerIndexPtr();
  const int* begin = inner + matrix_.outerIndexPtr()[col];
  const int* end = inner + matrix_.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(begin, end, row);
  if (it == end || *it != row) throw std::logic_error("KktMatrix: entry missing");
  return static_cast<int>(it - inner);
}

// LdlFactor's CHOLMOD state.
// The AMD permutation P is applied once, to the structure: analyze() keeps the upper triangle of
// P A P' with the position of each of its entries in A's values, and a factor of it in its
// natural order. A numeric factorization then gathers A's values and runs CHOLMOD's row
// factorization on them directly; given A itself and the AMD factor, CHOLMOD would form
// triu(P A P') by a transpose on every factorization. The entries keep the order within each
// column that CHOLMOD's transpose gives them, so the factor and every solve are the same to the
// last bit.
class LdlFactor::Impl {
 public:
  Impl() {
    cholmod_start(&common_);
    common_.supernodal = CHOLMOD_SIMPLICIAL;
    common_.final_ll = 0;
    common_.nmethods = 1;
    common_.method[0].ordering = CHOLMOD_AMD;
    common_.print = 0;
    common_.error_handler = nullptr;
  }
  ~Impl() {
    if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
    if (x_ != nullptr) cholmod_free_dense(&x_, &common_);
    if (y_ != nullptr) cholmod_free_dense(&y_, &common_);
    if (e_ != nullptr) cholmod_free_dense(&e_, &common_);
    cholmod_finish(&common_);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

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

LdlFactor::LdlFactor() : impl_(std::make_unique<Impl>()) {}
LdlFactor::~LdlFactor() = default;
bool LdlFactor::analyze(const Eigen::SparseMatrix<double>& a) { return impl_->analyze(a); }
bool LdlFactor::factorize(const Eigen::SparseMatrix<double>& a) { return impl_->factorize(a); }
int LdlFactor::negative_pivots() const { return impl_->negative_pivots(); }
bool LdlFactor::solve(const Vector& rhs, Vector& out) { return impl_->solve(rhs, out); }

// LuFactor's UMFPACK state.
class LuFactor::Impl {
 public:
  Impl() {
    umfpack_di_defaults(control_);
    control_[UMFPACK_STRATEGY] = UMFPACK_STRATEGY_SYMMETRIC;
  }
  ~Impl() {
    if (numeric_ != nullptr) umfpack_di_free_numeric(&numeric_);
    if (symbolic_ != nullptr) umfpack_di_free_symbolic(&symbolic_);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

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

LuFactor::LuFactor() : impl_(std::make_unique<Impl>()) {}
LuFactor::~LuFactor() = default;
bool LuFactor::factorize(const Eigen::SparseMatrix<double>& a) { return impl_->factorize(a); }
bool LuFactor::solve(const Vector& rhs, Vector& out) { return impl_->solve(rhs, out); }

}  // namespace updraft::sqp::internal
