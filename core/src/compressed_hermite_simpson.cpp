#include "updraft/core/compressed_hermite_simpson.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <utility>

namespace updraft {
namespace {

// A sorted, duplicate-free set of (row, col) keys and the index of each.
class EntrySet {
 public:
  void add(int row, int col) { keys_.push_back(key(row, col)); }
  void finish(std::vector<int>& rows, std::vector<int>& cols) {
    std::sort(keys_.begin(), keys_.end());
    keys_.erase(std::unique(keys_.begin(), keys_.end()), keys_.end());
    rows.resize(keys_.size());
    cols.resize(keys_.size());
    for (size_t i = 0; i < keys_.size(); ++i) {
      rows[i] = static_cast<int>(keys_[i] >> 32);
      cols[i] = static_cast<int>(keys_[i] & 0xffffffffu);
    }
  }
  int index(int row, int col) const {
    const auto it = std::lower_bound(keys_.begin(), keys_.end(), key(row, col));
    return static_cast<int>(it - keys_.begin());
  }

 private:
  static std::uint64_t key(int row, int col) {
    return (static_cast<std::uint64_t>(row) << 32) | static_cast<std::uint32_t>(col);
  }
  std::vector<std::uint64_t> keys_;
};

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("CompressedHermiteSimpson: " + what);
}

}  // namespace

template <class Separated>
CompressedHermiteSimpson<Separated>::CompressedHermiteSimpson(Separated separated)
    : separated_(std::move(separated)) {
  if (separated_.method() != CollocationMethod::kHermiteSimpson)
    fail("the separated form must be hermite-simpson, got " + to_string(separated_.method()));
  if (separated_.options().scaling.mode != ScalingMode::kNone)
    fail("the separated form must be unscaled (CollocationOptions::scaling of none)");
  build();
}

template <class Separated>
void CompressedHermiteSimpson<Separated>::build() {
  const Separated& s = separated_;
  nx_ = s.ocp().dimensions().nx;
  const int n_sep = s.num_variables(), m_sep = s.num_constraints(), intervals = s.intervals();
  num_mid_ = intervals * nx_;

  // Columns and interpolation rows: interval k's midpoint is global point 2k + 1, its
  // interpolation rows the first nx of its 2 nx defect rows.
  mid_of_column_.assign(n_sep, -1);
  mid_column_.resize(num_mid_);
  interp_row_.resize(num_mid_);
  compressed_row_.assign(m_sep, 0);
  for (int k = 0; k < intervals; ++k)
    for (int i = 0; i < nx_; ++i) {
      const int q = k * nx_ + i;
      mid_column_[q] = s.state_index(2 * k + 1) + i;
      mid_of_column_[mid_column_[q]] = q;
      interp_row_[q] = 2 * nx_ * k + i;
      compressed_row_[interp_row_[q]] = -1;
    }
  compressed_column_.assign(n_sep, -1);
  separated_column_.clear();
  for (int j = 0; j < n_sep; ++j)
    if (mid_of_column_[j] < 0) {
      compressed_column_[j] = static_cast<int>(separated_column_.size());
      separated_column_.push_back(j);
    }
  int rows = 0;
  for (int r = 0; r < m_sep; ++r)
    if (compressed_row_[r] == 0) compressed_row_[r] = rows++;
  bound_mid_.clear();
  const Bounds& vb = s.variable_bounds();
  for (int q = 0; q < num_mid_; ++q)
    if (std::isfinite(vb.lower(mid_column_[q])) || std::isfinite(vb.upper(mid_column_[q])))
      bound_mid_.push_back(q);
  num_constraints_ = rows + static_cast<int>(bound_mid_.size());

  const int n = num_variables();
  variable_bounds_ = Bounds{Vector(n), Vector(n)};
  variable_names_.resize(n);
  for (int j = 0; j < n; ++j) {
    variable_bounds_.lower(j) = vb.lower(separated_column_[j]);
    variable_bounds_.upper(j) = vb.upper(separated_column_[j]);
    variable_names_[j] = s.variable_names()[separated_column_[j]];
  }
  constraint_bounds_ = Bounds{Vector(num_constraints_), Vector(num_constraints_)};
  const Bounds& cb = s.constraint_bounds();
  for (int r = 0; r < m_sep; ++r)
    if (compressed_row_[r] >= 0) {
      constraint_bounds_.lower(compressed_row_[r]) = cb.lower(r);
      constraint_bounds_.upper(compressed_row_[r]) = cb.upper(r);
    }
  for (size_t b = 0; b < bound_mid_.size(); ++b) {
    const int row = rows + static_cast<int>(b);
    constraint_bounds_.lower(row) = vb.lower(mid_column_[bound_mid_[b]]);
    constraint_bounds_.upper(row) = vb.upper(mid_column_[bound_mid_[b]]);
  }
  scaling_.variables = Vector::Ones(n);
  scaling_.constraints = Vector::Ones(num_constraints_);

  // M's rows from the interpolation rows' entries.
  const std::vector<int>& jr = s.jacobian_rows();
  const std::vector<int>& jc = s.jacobian_cols();
  std::vector<int> interp_mid(m_sep, -1);
  for (int q = 0; q < num_mid_; ++q) interp_mid[interp_row_[q]] = q;
  std::vector<std::vector<std::pair<int, int>>> m_rows(num_mid_);
  std::vector<int> identity_seen(num_mid_, 0);
  for (size_t e = 0; e < jr.size(); ++e) {
    const int q = interp_mid[jr[e]];
    if (q < 0) continue;
    const int mid = mid_of_column_[jc[e]];
    if (mid == q) {
      ++identity_seen[q];
    } else if (mid >= 0) {
      fail("interpolation row " + std::to_string(jr[e]) + " depends on another midpoint state");
    } else {
      m_rows[q].emplace_back(compressed_column_[jc[e]], static_cast<int>(e));
    }
  }
  m_first_.assign(num_mid_ + 1, 0);
  m_col_.clear();
  m_entry_.clear();
  for (int q = 0; q < num_mid_; ++q) {
    if (identity_seen[q] != 1)
      fail("interpolation row " + std::to_string(interp_row_[q]) +
           " has no single entry in its midpoint state");
    std::sort(m_rows[q].begin(), m_rows[q].end());
    for (const auto& [col, e] : m_rows[q]) {
      if (!m_col_.empty() && static_cast<int>(m_col_.size()) > m_first_[q] && m_col_.back() == col)
        fail("duplicate Jacobian entry in interpolation row " + std::to_string(interp_row_[q]));
      m_col_.push_back(col);
      m_entry_.push_back(e);
    }
    m_first_[q + 1] = static_cast<int>(m_col_.size());
  }

  // The Jacobian's structure and its value lists.
  EntrySet jac_set;
  mid_entries_.clear();
  for (size_t e = 0; e < jr.size(); ++e) {
    const int row = compressed_row_[jr[e]];
    if (row < 0) continue;
    const int q = mid_of_column_[jc[e]];
    if (q < 0) {
      jac_set.add(row, compressed_column_[jc[e]]);
    } else {
      mid_entries_.push_back(MidEntry{q, static_cast<int>(e), row});
      for (int t = m_first_[q]; t < m_first_[q + 1]; ++t) jac_set.add(row, m_col_[t]);
    }
  }
  for (size_t b = 0; b < bound_mid_.size(); ++b) {
    const int q = bound_mid_[b];
    for (int t = m_first_[q]; t < m_first_[q + 1]; ++t)
      jac_set.add(rows + static_cast<int>(b), m_col_[t]);
  }
  jac_set.finish(jac_rows_, jac_cols_);
  jac_copy_.clear();
  jac_product_.clear();
  jac_bound_.clear();
  for (size_t e = 0; e < jr.size(); ++e) {
    const int row = compressed_row_[jr[e]];
    if (row < 0 || mid_of_column_[jc[e]] >= 0) continue;
    jac_copy_.push_back(Copy{jac_set.index(row, compressed_column_[jc[e]]), static_cast<int>(e)});
  }
  for (const MidEntry& me : mid_entries_)
    for (int t = m_first_[me.mid]; t < m_first_[me.mid + 1]; ++t)
      jac_product_.push_back(
          Product{jac_set.index(me.row, m_col_[t]), me.entry, m_entry_[t], -1.0});
  for (size_t b = 0; b < bound_mid_.size(); ++b) {
    const int q = bound_mid_[b];
    for (int t = m_first_[q]; t < m_first_[q + 1]; ++t)
      jac_bound_.push_back(Copy{jac_set.index(rows + static_cast<int>(b), m_col_[t]), m_entry_[t]});
  }

  // The Hessian: T' H T = H_cc + (H_cm M + (H_cm M)') + M' (H_mm M), lower triangle.
  const std::vector<int>& hr = s.hessian_rows();
  const std::vector<int>& hc = s.hessian_cols();
  auto lower = [](int a, int b) { return a >= b ? std::make_pair(a, b) : std::make_pair(b, a); };
  // y = H_mm M: per midpoint q, the columns of the M rows coupled to q.
  std::vector<std::vector<int>> y_cols(num_mid_);
  for (size_t e = 0; e < hr.size(); ++e) {
    const int qa = mid_of_column_[hr[e]], qb = mid_of_column_[hc[e]];
    if (qa < 0 || qb < 0) continue;
    for (int t = m_first_[qb]; t < m_first_[qb + 1]; ++t) y_cols[qa].push_back(m_col_[t]);
    if (qa != qb)
      for (int t = m_first_[qa]; t < m_first_[qa + 1]; ++t) y_cols[qb].push_back(m_col_[t]);
  }
  std::vector<int> y_first(num_mid_ + 1, 0);
  for (int q = 0; q < num_mid_; ++q) {
    std::sort(y_cols[q].begin(), y_cols[q].end());
    y_cols[q].erase(std::unique(y_cols[q].begin(), y_cols[q].end()), y_cols[q].end());
    y_first[q + 1] = y_first[q] + static_cast<int>(y_cols[q].size());
  }
  y_size_ = y_first[num_mid_];
  auto y_index = [&](int q, int col) {
    const auto it = std::lower_bound(y_cols[q].begin(), y_cols[q].end(), col);
    return y_first[q] + static_cast<int>(it - y_cols[q].begin());
  };

  EntrySet hess_set;
  for (size_t e = 0; e < hr.size(); ++e) {
    const int qa = mid_of_column_[hr[e]], qb = mid_of_column_[hc[e]];
    if (qa < 0 && qb < 0) {
      hess_set.add(compressed_column_[hr[e]], compressed_column_[hc[e]]);
    } else if (qa < 0 || qb < 0) {
      const int c = qa < 0 ? compressed_column_[hr[e]] : compressed_column_[hc[e]];
      const int q = qa < 0 ? qb : qa;
      for (int t = m_first_[q]; t < m_first_[q + 1]; ++t) {
        const auto [a, b] = lower(c, m_col_[t]);
        hess_set.add(a, b);
      }
    }
  }
  for (int q = 0; q < num_mid_; ++q)
    for (int t = m_first_[q]; t < m_first_[q + 1]; ++t)
      for (int col : y_cols[q])
        if (m_col_[t] >= col) hess_set.add(m_col_[t], col);
  hess_set.finish(hess_rows_, hess_cols_);

  hess_copy_.clear();
  hess_cross_.clear();
  y_product_.clear();
  hess_mm_.clear();
  for (size_t e = 0; e < hr.size(); ++e) {
    const int qa = mid_of_column_[hr[e]], qb = mid_of_column_[hc[e]];
    const int ei = static_cast<int>(e);
    if (qa < 0 && qb < 0) {
      hess_copy_.push_back(
          Copy{hess_set.index(compressed_column_[hr[e]], compressed_column_[hc[e]]), ei});
    } else if (qa < 0 || qb < 0) {
      const int c = qa < 0 ? compressed_column_[hr[e]] : compressed_column_[hc[e]];
      const int q = qa < 0 ? qb : qa;
      for (int t = m_first_[q]; t < m_first_[q + 1]; ++t) {
        const auto [a, b] = lower(c, m_col_[t]);
        // M = -jac: H(c, q) M(q, j), twice on the diagonal (the term and its transpose).
        hess_cross_.push_back(Product{hess_set.index(a, b), ei, m_entry_[t], a == b ? -2.0 : -1.0});
      }
    } else {
      for (int t = m_first_[qb]; t < m_first_[qb + 1]; ++t)
        y_product_.push_back(Product{y_index(qa, m_col_[t]), ei, m_entry_[t], -1.0});
      if (qa != qb)
        for (int t = m_first_[qa]; t < m_first_[qa + 1]; ++t)
          y_product_.push_back(Product{y_index(qb, m_col_[t]), ei, m_entry_[t], -1.0});
    }
  }
  for (int q = 0; q < num_mid_; ++q)
    for (int t = m_first_[q]; t < m_first_[q + 1]; ++t)
      for (int col : y_cols[q])
        if (m_col_[t] >= col)
          hess_mm_.push_back(
              Product{hess_set.index(m_col_[t], col), m_entry_[t], y_index(q, col), -1.0});
}

template <class Separated>
typename CompressedHermiteSimpson<Separated>::Workspace
CompressedHermiteSimpson<Separated>::make_workspace() const {
  Workspace ws;
  ws.separated = separated_.make_workspace();
  ws.z = Vector::Zero(separated_.num_variables());
  ws.g = Vector::Zero(separated_.num_constraints());
  ws.gradient = Vector::Zero(separated_.num_variables());
  ws.jac = Vector::Zero(separated_.jacobian_rows().size());
  ws.hess = Vector::Zero(separated_.hessian_rows().size());
  ws.lambda = Vector::Zero(separated_.num_constraints());
  ws.y = Vector::Zero(y_size_);
  ws.expanded_at = Vector::Zero(num_variables());
  return ws;
}

template <class Separated>
void CompressedHermiteSimpson<Separated>::expand_into(const ConstVectorRef& z,
                                                      Workspace& ws) const {
  if (ws.expanded && ws.expanded_at == z) return;
  ws.expanded_at = z;
  ws.has_g = ws.has_gradient = ws.has_jac = false;
  for (int j = 0; j < num_variables(); ++j) ws.z(separated_column_[j]) = z(j);
  // A trial midpoint (the mean of the interval's ends), then X_m = trial - I(z_c, trial): exact,
  // as I is X_m minus a function of z_c.
  for (int k = 0; k < intervals(); ++k)
    for (int i = 0; i < nx_; ++i)
      ws.z(mid_column_[k * nx_ + i]) = 0.5 * (ws.z(separated_.state_index(2 * k) + i) +
                                              ws.z(separated_.state_index(2 * k + 2) + i));
  separated_.constraints(ws.z, ws.g, ws.separated);
  for (int q = 0; q < num_mid_; ++q) ws.z(mid_column_[q]) -= ws.g(interp_row_[q]);
  ws.expanded = true;
}

template <class Separated>
void CompressedHermiteSimpson<Separated>::ensure_jacobian(Workspace& ws) const {
  if (ws.has_jac) return;
  separated_.jacobian_values(ws.z, ws.jac, ws.separated);
  ws.has_jac = true;
}

template <class Separated>
void CompressedHermiteSimpson<Separated>::ensure_gradient(Workspace& ws) const {
  if (ws.has_gradient) return;
  separated_.objective_gradient(ws.z, ws.gradient, ws.separated);
  ws.has_gradient = true;
}

template <class Separated>
Vector CompressedHermiteSimpson<Separated>::expand(const ConstVectorRef& z) const {
  Workspace ws = make_workspace();
  expand_into(z, ws);
  return ws.z;
}

template <class Separated>
Vector CompressedHermiteSimpson<Separated>::compress(const ConstVectorRef& z_separated) const {
  Vector z(num_variables());
  for (int j = 0; j < num_variables(); ++j) z(j) = z_separated(separated_column_[j]);
  return z;
}

template <class Separated>
double CompressedHermiteSimpson<Separated>::objective(const ConstVectorRef& z,
                                                      Workspace& ws) const {
  expand_into(z, ws);
  return separated_.objective(ws.z, ws.separated);
}

template <class Separated>
double CompressedHermiteSimpson<Separated>::objective_gradient(const ConstVectorRef& z,
                                                               VectorRef gradient,
                                                               Workspace& ws) const {
  expand_into(z, ws);
  const double value = separated_.objective_gradient(ws.z, ws.gradient, ws.separated);
  ws.has_gradient = true;
  ensure_jacobian(ws);
  for (int j = 0; j < num_variables(); ++j) gradient(j) = ws.gradient(separated_column_[j]);
  for (int q = 0; q < num_mid_; ++q) {
    const double dq = ws.gradient(mid_column_[q]);
    for (int t = m_first_[q]; t < m_first_[q + 1]; ++t)
      gradient(m_col_[t]) -= ws.jac(m_entry_[t]) * dq;
  }
  return value;
}

template <class Separated>
void CompressedHermiteSimpson<Separated>::constraints(const ConstVectorRef& z, VectorRef g,
                                                      Workspace& ws) const {
  expand_into(z, ws);
  if (!ws.has_g) {
    separated_.constraints(ws.z, ws.g, ws.separated);
    ws.has_g = true;
  }
  for (int r = 0; r < separated_.num_constraints(); ++r)
    if (compressed_row_[r] >= 0) g(compressed_row_[r]) = ws.g(r);
  const int first = midpoint_bound_row();
  for (size_t b = 0; b < bound_mid_.size(); ++b) g(first + b) = ws.z(mid_column_[bound_mid_[b]]);
}

template <class Separated>
void CompressedHermiteSimpson<Separated>::jacobian_values(const ConstVectorRef& z, VectorRef values,
                                                          Workspace& ws) const {
  expand_into(z, ws);
  ensure_jacobian(ws);
  const Vector& jac = ws.jac;
  values.setZero();
  for (const Copy& c : jac_copy_) values(c.dst) += jac(c.src);
  for (const Product& p : jac_product_) values(p.dst) -= jac(p.src_a) * jac(p.src_b);
  for (const Copy& c : jac_bound_) values(c.dst) -= jac(c.src);
}

template <class Separated>
void CompressedHermiteSimpson<Separated>::fill_separated_multipliers(double sigma,
                                                                     const ConstVectorRef& lambda,
                                                                     Workspace& ws) const {
  ensure_jacobian(ws);
  ensure_gradient(ws);
  const int m_sep = separated_.num_constraints();
  for (int r = 0; r < m_sep; ++r)
    if (compressed_row_[r] >= 0) ws.lambda(r) = lambda(compressed_row_[r]);
  // lambda_I = -(sigma dF/dX_m + (dR/dX_m)' lambda_R + mu): dL/dX_m = 0.
  for (int q = 0; q < num_mid_; ++q)
    ws.lambda(interp_row_[q]) = -sigma * ws.gradient(mid_column_[q]);
  const int first = midpoint_bound_row();
  for (size_t b = 0; b < bound_mid_.size(); ++b)
    ws.lambda(interp_row_[bound_mid_[b]]) -= lambda(first + b);
  for (const MidEntry& me : mid_entries_)
    ws.lambda(interp_row_[me.mid]) -= ws.jac(me.entry) * lambda(me.row);
}

template <class Separated>
Vector CompressedHermiteSimpson<Separated>::separated_multipliers(
    const ConstVectorRef& z, double sigma, const ConstVectorRef& lambda) const {
  Workspace ws = make_workspace();
  expand_into(z, ws);
  fill_separated_multipliers(sigma, lambda, ws);
  return ws.lambda;
}

template <class Separated>
void CompressedHermiteSimpson<Separated>::hessian_values(const ConstVectorRef& z, double sigma,
                                                         const ConstVectorRef& lambda,
                                                         VectorRef values, Workspace& ws) const {
  expand_into(z, ws);
  fill_separated_multipliers(sigma, lambda, ws);
  separated_.hessian_values(ws.z, sigma, ws.lambda, ws.hess, ws.separated);
  const Vector& jac = ws.jac;
  const Vector& hess = ws.hess;
  values.setZero();
  for (const Copy& c : hess_copy_) values(c.dst) += hess(c.src);
  for (const Product& p : hess_cross_) values(p.dst) += p.factor * hess(p.src_a) * jac(p.src_b);
  ws.y.setZero();
  for (const Product& p : y_product_) ws.y(p.dst) -= hess(p.src_a) * jac(p.src_b);
  for (const Product& p : hess_mm_) values(p.dst) -= jac(p.src_a) * ws.y(p.src_b);
}

template class CompressedHermiteSimpson<Collocation>;
template class CompressedHermiteSimpson<ParameterizedCollocation>;

}  // namespace updraft
