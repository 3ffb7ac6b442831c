// Direct collocation with a control parameterization (parameterized_collocation.hpp).

#include "updraft/core/parameterized_collocation.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <unordered_map>

namespace updraft {

namespace {

CollocationOptions base_options(CollocationOptions options) {
  if (options.scaling.mode != ScalingMode::kNone)
    throw std::invalid_argument(
        "ParameterizedCollocation: CollocationOptions.scaling must be none (automatic scaling "
        "is for free controls)");
  options.periodic_controls = false;
  return options;
}

const ControlParameterization& checked(const ControlParameterization& controls, const Ocp& ocp) {
  const int nu = ocp.dimensions().nu;
  if (controls.num_controls() != nu)
    throw std::invalid_argument("ParameterizedCollocation: the parameterization has " +
                                std::to_string(controls.num_controls()) +
                                " channels, the OCP has " + std::to_string(nu) + " controls");
  for (int c = 0; c < nu; ++c)
    if (controls.channels()[c].kind == ControlKind::kPiecewiseConstant)
      throw std::invalid_argument("ParameterizedCollocation: control channel " + std::to_string(c) +
                                  " is piecewise_constant, which jumps inside collocation "
                                  "intervals; use constant or cubic_hermite");
  return controls;
}

// Assigns entry indices to (row, col) pairs in order of first appearance.
class EntryTable {
 public:
  int entry(int row, int col, std::vector<int>& rows, std::vector<int>& cols) {
    const std::uint64_t key = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(row)) << 32) |
                              static_cast<std::uint32_t>(col);
    const auto [it, inserted] = index_.try_emplace(key, static_cast<int>(rows.size()));
    if (inserted) {
      rows.push_back(row);
      cols.push_back(col);
    }
    return it->second;
  }

 private:
  std::unordered_map<std::uint64_t, int> index_;
};

}  // namespace

ParameterizedCollocation::ParameterizedCollocation(std::shared_ptr<const Ocp> ocp,
                                                   ControlParameterization controls,
                                                   CollocationMethod method, CollocationMesh mesh,
                                                   CollocationOptions options)
    : base_(ocp, method, std::move(mesh), base_options(std::move(options))),
      controls_(checked(controls, *ocp)),
      bound_rows_(controls_, base_.intervals()) {
  const OcpDimensions d = ocp->dimensions();
  nx_ = d.nx;
  nu_ = d.nu;
  base_rows_ = base_.control_row();
  const int P = base_.num_points(), nt = controls_.num_parameters(), np = d.np;
  num_variables_ = P * nx_ + nt + np + 1;
  num_constraints_ = base_rows_ + bound_rows_.size();

  // The controls at the points: distinct theta terms per point and channel.
  expansions_.resize(static_cast<std::size_t>(P) * nu_);
  num_slots_ = 1;  // slot 0 holds 1
  BasisTerm terms[ControlParameterization::kMaxTermsPerChannel];
  for (int j = 0; j < P; ++j)
    for (int c = 0; c < nu_; ++c) {
      Expansion& e = expansions_[j * nu_ + c];
      const int n = controls_.basis(c, base_.point_fraction(j), -1.0, terms);
      for (int i = 0; i < n; ++i) {
        int t = 0;
        while (t < e.n && e.theta[t] != terms[i].index) ++t;
        if (t == e.n) {
          e.theta[e.n++] = terms[i].index;
        }
        e.a[t] += terms[i].a;
        e.b[t] += terms[i].b;
      }
      e.slot = num_slots_;
      num_slots_ += e.n;
      for (int t = 0; t < e.n; ++t)
        if (e.b[t] != 0.0) e.tf_slot = num_slots_;
      if (e.tf_slot >= 0) ++num_slots_;
    }

  // Bounds and names.
  const Bounds& vb = base_.variable_bounds();
  const Bounds& tb = controls_.parameter_bounds();
  variable_bounds_ = Bounds{Vector(num_variables_), Vector(num_variables_)};
  variable_names_.resize(num_variables_);
  const std::vector<std::string> theta_names = controls_.parameter_names(ocp->info().control_names);
  for (int j = 0; j < P; ++j)
    for (int i = 0; i < nx_; ++i) {
      variable_bounds_.lower(state_index(j) + i) = vb.lower(base_.state_index(j) + i);
      variable_bounds_.upper(state_index(j) + i) = vb.upper(base_.state_index(j) + i);
      variable_names_[state_index(j) + i] = base_.variable_names()[base_.state_index(j) + i];
    }
  for (int i = 0; i < nt; ++i) {
    variable_bounds_.lower(theta_offset() + i) = tb.lower(i);
    variable_bounds_.upper(theta_offset() + i) = tb.upper(i);
    variable_names_[theta_offset() + i] = theta_names[i];
  }
  for (int i = 0; i <= np; ++i) {  // p and tf
    variable_bounds_.lower(p_offset() + i) = vb.lower(base_.p_offset() + i);
    variable_bounds_.upper(p_offset() + i) = vb.upper(base_.p_offset() + i);
    variable_names_[p_offset() + i] = base_.variable_names()[base_.p_offset() + i];
  }
  const Bounds& cb = base_.constraint_bounds();
  const Bounds& rb = bound_rows_.bounds();
  constraint_bounds_ = Bounds{Vector(num_constraints_), Vector(num_constraints_)};
  constraint_bounds_.lower << cb.lower.head(base_rows_), rb.lower;
  constraint_bounds_.upper << cb.upper.head(base_rows_), rb.upper;

  scaling_.variables = Vector::Ones(num_variables_);
  scaling_.constraints = Vector::Ones(num_constraints_);
  build_derivative_structure();
}

Vector ParameterizedCollocation::interpolate_from(const ParameterizedCollocation& other,
                                                  const ConstVectorRef& z_other) const {
  if (other.controls_.num_parameters() != controls_.num_parameters() || other.nx_ != nx_ ||
      z_other.size() != other.num_variables())
    throw std::invalid_argument(
        "ParameterizedCollocation::interpolate_from: the other transcription's sizes differ");
  const Vector zb = base_.interpolate_from(other.base_, other.to_base(z_other));
  Vector z(num_variables_);
  for (int j = 0; j < base_.num_points(); ++j)
    z.segment(state_index(j), nx_) = zb.segment(base_.state_index(j), nx_);
  const int tail = num_variables_ - theta_offset();  // theta, p, tf
  z.segment(theta_offset(), tail) = z_other.segment(other.theta_offset(), tail);
  return z;
}

Vector ParameterizedCollocation::base_multipliers(const ConstVectorRef& lambda) const {
  Vector out = Vector::Zero(base_.num_constraints());
  out.head(base_rows_) = lambda.head(base_rows_);
  return out;
}

Vector fit_control_parameters(const ControlParameterization& controls, const Vector& t,
                              const Matrix& u) {
  const int n = static_cast<int>(t.size());
  if (n < 2 || u.rows() != n || u.cols() != controls.num_controls())
    throw std::invalid_argument(
        "fit_control_parameters: needs at least two samples with one column per channel");
  const double t0 = t(0), tf = t(n - 1) - t0;
  if (!(tf > 0.0)) throw std::invalid_argument("fit_control_parameters: times must increase");
  // The interpolant's value and slope of channel c at time s.
  const auto at = [&](int c, double s, double& value, double& slope) {
    s = std::clamp(s, t0, t(n - 1));
    int i = static_cast<int>(std::upper_bound(t.data(), t.data() + n, s) - t.data()) - 1;
    i = std::clamp(i, 0, n - 2);
    const double dt = t(i + 1) - t(i), w = (s - t(i)) / dt;
    value = (1 - w) * u(i, c) + w * u(i + 1, c);
    slope = (u(i + 1, c) - u(i, c)) / dt;
    if (w == 0.0 && i > 0) slope = 0.5 * (slope + (u(i, c) - u(i - 1, c)) / (t(i) - t(i - 1)));
  };
  Vector theta = Vector::Zero(controls.num_parameters());
  for (int c = 0; c < controls.num_controls(); ++c) {
    const ControlChannelSpec& ch = controls.channels()[c];
    const int off = controls.offset(c);
    switch (ch.kind) {
      case ControlKind::kConstant:
        theta(off) = u.col(c).mean();
        break;
      case ControlKind::kCubicHermite: {
        const int nodes = channel_parameter_count(ch) / 2;
        for (int j = 0; j < nodes; ++j) {
          double value = 0.0, slope = 0.0;
          at(c, t0 + tf * j / ch.segments, value, slope);
          theta(off + 2 * j) = value;
          theta(off + 2 * j + 1) = slope;
        }
        break;
      }
      case ControlKind::kPiecewiseConstant:
        throw std::invalid_argument(
            "fit_control_parameters: piecewise_constant channels are not supported");
    }
  }
  const Bounds& b = controls.parameter_bounds();
  return theta.cwiseMax(b.lower).cwiseMin(b.upper);
}

void ParameterizedCollocation::expand(int base_col, std::vector<Term>& out) const {
  out.clear();
  const int stride = nx_ + nu_, P = base_.num_points();
  if (base_col >= P * stride) {  // p, tf
    out.push_back({base_col - P * stride + p_offset(), 0});
    return;
  }
  const int j = base_col / stride, r = base_col % stride;
  if (r < nx_) {
    out.push_back({state_index(j) + r, 0});
    return;
  }
  const Expansion& e = expansions_[j * nu_ + (r - nx_)];
  for (int t = 0; t < e.n; ++t) out.push_back({theta_offset() + e.theta[t], e.slot + t});
  if (e.tf_slot >= 0) out.push_back({tf_index(), e.tf_slot});
}

void ParameterizedCollocation::build_derivative_structure() {
  const int nb = base_.num_variables();
  std::vector<Term> ta, tb;

  // Gradient: every base column's terms.
  gradient_first_.assign(nb + 1, 0);
  for (int col = 0; col < nb; ++col) {
    expand(col, ta);
    gradient_first_[col] = static_cast<int>(gradient_terms_.size());
    gradient_terms_.insert(gradient_terms_.end(), ta.begin(), ta.end());
  }
  gradient_first_[nb] = static_cast<int>(gradient_terms_.size());

  // Jacobian: the base's rows through the map, then the control bound rows.
  EntryTable jac;
  const std::vector<int>& br = base_.jacobian_rows();
  const std::vector<int>& bc = base_.jacobian_cols();
  for (std::size_t e = 0; e < br.size(); ++e) {
    if (br[e] >= base_rows_) continue;
    expand(bc[e], ta);
    for (const Term& t : ta)
      jac_from_base_.push_back(
          {jac.entry(br[e], t.col, jac_rows_, jac_cols_), static_cast<int>(e), t.slot, 0, 1.0});
  }
  const int tf_col = tf_index();
  for (int r = 0; r < bound_rows_.size(); ++r) {
    const ControlBoundConstraints::Row& row = bound_rows_.rows()[r];
    bound_jac_first_.push_back(static_cast<int>(jac_rows_.size()));
    for (int i = 0; i < row.num_theta; ++i)
      jac.entry(base_rows_ + r, theta_offset() + row.theta[i], jac_rows_, jac_cols_);
    jac.entry(base_rows_ + r, tf_col, jac_rows_, jac_cols_);
  }

  // Hessian (lower triangle): M' H_b M, the map's curvature, the control bound rows'.
  EntryTable hess;
  const auto lower = [&](int a, int b) {
    return hess.entry(std::max(a, b), std::min(a, b), hess_rows_, hess_cols_);
  };
  const std::vector<int>& hr = base_.hessian_rows();
  const std::vector<int>& hc = base_.hessian_cols();
  for (std::size_t e = 0; e < hr.size(); ++e) {
    expand(hr[e], ta);
    expand(hc[e], tb);
    const int from = static_cast<int>(e);
    if (hr[e] != hc[e]) {
      // v (m_r m_c' + m_c m_r'): each pair once in the lower triangle, twice on the diagonal.
      for (const Term& a : ta)
        for (const Term& b : tb)
          hess_from_base_.push_back(
              {lower(a.col, b.col), from, a.slot, b.slot, a.col == b.col ? 2.0 : 1.0});
    } else {
      // v m_r m_r': the unordered pairs of distinct columns, and the squares.
      for (std::size_t i = 0; i < ta.size(); ++i)
        for (std::size_t k = 0; k <= i; ++k)
          hess_from_base_.push_back(
              {lower(ta[i].col, ta[k].col), from, ta[i].slot, ta[k].slot, 1.0});
    }
  }
  const int stride = nx_ + nu_;
  for (int j = 0; j < base_.num_points(); ++j)
    for (int c = 0; c < nu_; ++c) {
      const Expansion& e = expansions_[j * nu_ + c];
      for (int t = 0; t < e.n; ++t)
        if (e.b[t] != 0.0)
          curvature_.push_back(
              {lower(tf_col, theta_offset() + e.theta[t]), j * stride + nx_ + c, e.b[t]});
    }
  for (int r = 0; r < bound_rows_.size(); ++r) {
    const ControlBoundConstraints::Row& row = bound_rows_.rows()[r];
    bound_hess_first_.push_back(static_cast<int>(bound_hess_entries_.size()));
    const auto local_col = [&](int i) {
      return i < row.num_theta ? theta_offset() + row.theta[i] : tf_col;
    };
    for (int a = 0; a <= row.num_theta; ++a)
      for (int b = 0; b <= a; ++b) bound_hess_entries_.push_back(lower(local_col(a), local_col(b)));
  }
}

ParameterizedCollocation::Workspace ParameterizedCollocation::make_workspace() const {
  Workspace ws;
  ws.base = base_.make_workspace();
  ws.zb = Vector::Zero(base_.num_variables());
  ws.coef = Vector::Zero(num_slots_);
  ws.gradient_b = Vector::Zero(base_.num_variables());
  ws.dl_b = Vector::Zero(base_.num_variables());
  ws.g_b = Vector::Zero(base_.num_constraints());
  ws.lambda_b = Vector::Zero(base_.num_constraints());
  ws.jac_b = Vector::Zero(static_cast<int>(base_.jacobian_rows().size()));
  ws.gradient_b_at =
      Vector::Constant(base_.num_variables(), std::numeric_limits<double>::quiet_NaN());
  ws.jac_b_at = ws.gradient_b_at;
  ws.hess_b = Vector::Zero(static_cast<int>(base_.hessian_rows().size()));
  return ws;
}

void ParameterizedCollocation::fill_coefficients(const ConstVectorRef& z, Vector& coef) const {
  const double tf = z(tf_index());
  coef(0) = 1.0;
  for (const Expansion& e : expansions_) {
    double d_tf = 0.0;
    for (int t = 0; t < e.n; ++t) {
      coef(e.slot + t) = e.a[t] + e.b[t] * tf;
      d_tf += e.b[t] * z(theta_offset() + e.theta[t]);
    }
    if (e.tf_slot >= 0) coef(e.tf_slot) = d_tf;
  }
}

void ParameterizedCollocation::to_base(const ConstVectorRef& z, VectorRef zb) const {
  const double tf = z(tf_index());
  for (int j = 0; j < base_.num_points(); ++j) {
    zb.segment(base_.state_index(j), nx_) = z.segment(state_index(j), nx_);
    for (int c = 0; c < nu_; ++c) {
      const Expansion& e = expansions_[j * nu_ + c];
      double u = 0.0;
      for (int t = 0; t < e.n; ++t) u += (e.a[t] + e.b[t] * tf) * z(theta_offset() + e.theta[t]);
      zb(base_.control_index(j) + c) = u;
    }
  }
  const int tail = num_variables_ - p_offset();  // p and tf
  zb.segment(base_.p_offset(), tail) = z.segment(p_offset(), tail);
}

Vector ParameterizedCollocation::to_base(const ConstVectorRef& z) const {
  Vector zb(base_.num_variables());
  to_base(z, zb);
  return zb;
}

Vector ParameterizedCollocation::guess(const Trajectory& trajectory,
                                       const ConstVectorRef& theta) const {
  if (theta.size() != controls_.num_parameters())
    throw std::invalid_argument("ParameterizedCollocation::guess: theta has size " +
                                std::to_string(theta.size()) + ", expected " +
                                std::to_string(controls_.num_parameters()));
  const Vector zb = base_.guess_from_trajectory(trajectory);
  Vector z(num_variables_);
  for (int j = 0; j < base_.num_points(); ++j)
    z.segment(state_index(j), nx_) = zb.segment(base_.state_index(j), nx_);
  z.segment(theta_offset(), theta.size()) = theta;
  const int tail = num_variables_ - p_offset();
  z.segment(p_offset(), tail) = zb.segment(base_.p_offset(), tail);
  return z;
}

ParameterizedCollocation::ErrorEstimate ParameterizedCollocation::estimate_error(
    const ConstVectorRef& z, const AdaptiveIntegrationOptions& options) const {
  const Vector theta = z.segment(theta_offset(), controls_.num_parameters());
  const double tf = z(tf_index());
  const Collocation::IntervalControl control = [&](int, double t, VectorRef u) {
    controls_.evaluate(theta, tf, std::clamp(t / tf, 0.0, 1.0), -1.0, u);
  };
  return base_.estimate_error(to_base(z), control, options);
}

double ParameterizedCollocation::objective(const ConstVectorRef& z, Workspace& ws) const {
  to_base(z, ws.zb);
  return base_.objective(ws.zb, ws.base);
}

double ParameterizedCollocation::objective_gradient(const ConstVectorRef& z, VectorRef gradient,
                                                    Workspace& ws) const {
  to_base(z, ws.zb);
  fill_coefficients(z, ws.coef);
  const double value = base_.objective_gradient(ws.zb, ws.gradient_b, ws.base);
  ws.gradient_b_at = ws.zb;
  gradient.setZero();
  for (int col = 0; col < base_.num_variables(); ++col)
    for (int i = gradient_first_[col]; i < gradient_first_[col + 1]; ++i)
      gradient(gradient_terms_[i].col) += ws.gradient_b(col) * ws.coef(gradient_terms_[i].slot);
  return value;
}

void ParameterizedCollocation::constraints(const ConstVectorRef& z, VectorRef g,
                                           Workspace& ws) const {
  to_base(z, ws.zb);
  base_.constraints(ws.zb, ws.g_b, ws.base);
  g.head(base_rows_) = ws.g_b.head(base_rows_);
  bound_rows_.values(z.segment(theta_offset(), controls_.num_parameters()), z(tf_index()),
                     g.tail(bound_rows_.size()));
}

void ParameterizedCollocation::jacobian_values(const ConstVectorRef& z, VectorRef values,
                                               Workspace& ws) const {
  to_base(z, ws.zb);
  fill_coefficients(z, ws.coef);
  base_.jacobian_values(ws.zb, ws.jac_b, ws.base);
  ws.jac_b_at = ws.zb;
  values.setZero();
  for (const Contribution& c : jac_from_base_)
    values(c.entry) += ws.jac_b(c.from) * ws.coef(c.slot_a);
  const ConstVectorRef theta = z.segment(theta_offset(), controls_.num_parameters());
  ControlBoundConstraints::RowDerivatives d;
  for (int r = 0; r < bound_rows_.size(); ++r) {
    bound_rows_.derivatives(r, theta, z(tf_index()), false, d);
    const int n = bound_rows_.rows()[r].num_theta;
    for (int i = 0; i <= n; ++i) values(bound_jac_first_[r] + i) = d.gradient[i];
  }
}

void ParameterizedCollocation::hessian_values(const ConstVectorRef& z, double sigma,
                                              const ConstVectorRef& lambda, VectorRef values,
                                              Workspace& ws) const {
  to_base(z, ws.zb);
  fill_coefficients(z, ws.coef);
  ws.lambda_b.setZero();
  ws.lambda_b.head(base_rows_) = lambda.head(base_rows_);
  base_.hessian_values(ws.zb, sigma, ws.lambda_b, ws.hess_b, ws.base);
  values.setZero();
  for (const Contribution& c : hess_from_base_)
    values(c.entry) += ws.hess_b(c.from) * ws.coef(c.slot_a) * ws.coef(c.slot_b) * c.factor;
  if (!curvature_.empty()) {
    // dL/dz_b = sigma dJ/dz_b + J_b' lambda_b.
    if (ws.gradient_b_at != ws.zb) {
      base_.objective_gradient(ws.zb, ws.gradient_b, ws.base);
      ws.gradient_b_at = ws.zb;
    }
    if (ws.jac_b_at != ws.zb) {
      base_.jacobian_values(ws.zb, ws.jac_b, ws.base);
      ws.jac_b_at = ws.zb;
    }
    ws.dl_b = sigma * ws.gradient_b;
    const std::vector<int>& br = base_.jacobian_rows();
    const std::vector<int>& bc = base_.jacobian_cols();
    for (std::size_t e = 0; e < br.size(); ++e)
      if (br[e] < base_rows_) ws.dl_b(bc[e]) += lambda(br[e]) * ws.jac_b(static_cast<int>(e));
    for (const CurvatureTerm& c : curvature_) values(c.entry) += ws.dl_b(c.from) * c.b;
  }
  const ConstVectorRef theta = z.segment(theta_offset(), controls_.num_parameters());
  ControlBoundConstraints::RowDerivatives d;
  for (int r = 0; r < bound_rows_.size(); ++r) {
    const double l = lambda(base_rows_ + r);
    if (l == 0.0) continue;
    bound_rows_.derivatives(r, theta, z(tf_index()), true, d);
    const int n = bound_rows_.rows()[r].num_theta + 1;
    int k = bound_hess_first_[r];
    for (int a = 0; a < n; ++a)
      for (int b = 0; b <= a; ++b) values(bound_hess_entries_[k++]) += l * d.hessian[a * n + b];
  }
}

}  // namespace updraft
