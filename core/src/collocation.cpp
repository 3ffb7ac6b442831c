#include "updraft/core/collocation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "collocation_schemes.hpp"

namespace updraft {

using collocation_detail::lagrange_basis;
using collocation_detail::make_scheme;

CollocationMethod parse_collocation_method(const std::string& name) {
  if (name == "trapezoidal") return CollocationMethod::kTrapezoidal;
  if (name == "hermite-simpson") return CollocationMethod::kHermiteSimpson;
  if (name == "radau") return CollocationMethod::kRadau;
  throw std::invalid_argument("unknown collocation method '" + name +
                              "' (expected trapezoidal, hermite-simpson or radau)");
}

std::string to_string(CollocationMethod method) {
  switch (method) {
    case CollocationMethod::kTrapezoidal:
      return "trapezoidal";
    case CollocationMethod::kHermiteSimpson:
      return "hermite-simpson";
    case CollocationMethod::kRadau:
      return "radau";
  }
  return "?";
}

int collocation_order(CollocationMethod method, int radau_points) {
  switch (method) {
    case CollocationMethod::kTrapezoidal:
      return 2;
    case CollocationMethod::kHermiteSimpson:
      return 4;
    case CollocationMethod::kRadau:
      // Not the 2n - 1 of Radau IIA on an ODE with a smooth right-hand side: the control between
      // the points is the polynomial through all n + 1 of the interval's values, the first of
      // which only the previous interval's dynamics determine, so its high derivatives grow as
      // the mesh shrinks. The estimate falls as h^(n + 1) or faster (n = 2: 8x per halving,
      // n = 3: 27x; tests/solvers/collocation_solve_test.cpp).
      return radau_points;
  }
  return 1;
}

CollocationMesh CollocationMesh::uniform(int intervals, CollocationMethod method,
                                         int radau_points) {
  if (intervals < 1)
    throw std::invalid_argument("CollocationMesh::uniform: intervals must be >= 1, got " +
                                std::to_string(intervals));
  CollocationMesh mesh;
  for (int k = 0; k <= intervals; ++k) mesh.breaks.push_back(static_cast<double>(k) / intervals);
  mesh.breaks.back() = 1.0;
  if (method == CollocationMethod::kRadau) mesh.points.assign(intervals, radau_points);
  return mesh;
}

void CollocationMesh::validate(CollocationMethod method) const {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("CollocationMesh." + what);
  };
  if (breaks.size() < 2)
    fail("breaks needs at least two entries (one interval), got " + std::to_string(breaks.size()));
  if (breaks.front() != 0.0 || breaks.back() != 1.0)
    fail("breaks must run from 0 to 1, got " + std::to_string(breaks.front()) + " .. " +
         std::to_string(breaks.back()));
  for (std::size_t k = 1; k < breaks.size(); ++k)
    if (!(breaks[k] > breaks[k - 1]) || !std::isfinite(breaks[k]))
      fail("breaks must increase strictly, got " + std::to_string(breaks[k]) + " after " +
           std::to_string(breaks[k - 1]) + " at " + std::to_string(k));
  if (method == CollocationMethod::kRadau) {
    if (static_cast<int>(points.size()) != intervals())
      fail("points needs one entry per interval (" + std::to_string(intervals()) + "), got " +
           std::to_string(points.size()));
    for (std::size_t k = 0; k < points.size(); ++k)
      if (points[k] < 1 || points[k] > kMaxRadauPoints)
        fail("points[" + std::to_string(k) + "] must be in 1.." + std::to_string(kMaxRadauPoints) +
             ", got " + std::to_string(points[k]));
  } else if (!points.empty()) {
    fail("points applies to the radau method only");
  }
}

Collocation::Collocation(std::shared_ptr<const Ocp> ocp, CollocationMethod method,
                         CollocationMesh mesh, CollocationOptions options)
    : ocp_(std::move(ocp)), method_(method), mesh_(std::move(mesh)), options_(options) {
  if (!ocp_) throw std::invalid_argument("Collocation: null OCP");
  mesh_.validate(method_);
  const OcpDimensions& d = ocp_->dimensions();
  ocp_->info().validate(d);
  nx_ = d.nx;
  nu_ = d.nu;
  np_ = d.np;
  nb_ = d.nb;
  nc_ = d.nc;
  build();
  build_scaling();
}

const Collocation::Scheme& Collocation::scheme(int k) const { return *schemes_[k]; }

void Collocation::build() {
  const OcpInfo& info = ocp_->info();
  const int K = intervals();
  std::map<int, std::shared_ptr<const Scheme>> by_points;
  num_points_ = 1;
  for (int k = 0; k < K; ++k) {
    const int n = method_ == CollocationMethod::kRadau ? mesh_.points[k] : 0;
    auto it = by_points.find(n);
    if (it == by_points.end())
      it = by_points.emplace(n, std::make_shared<Scheme>(make_scheme(method_, n))).first;
    schemes_.push_back(it->second);
    first_point_.push_back(num_points_ - 1);
    const Scheme& s = *it->second;
    const double s0 = mesh_.breaks[k], ds = mesh_.breaks[k + 1] - s0;
    if (k == 0) sigma_.push_back(0.0);
    for (std::size_t q = 1; q < s.tau.size(); ++q) sigma_.push_back(s0 + ds * s.tau[q]);
    sigma_.back() = mesh_.breaks[k + 1];
    num_points_ += static_cast<int>(s.tau.size()) - 1;
  }
  num_variables_ = num_points_ * (nx_ + nu_) + np_ + 1;

  // Variable bounds and names.
  const double inf = std::numeric_limits<double>::infinity();
  variable_bounds_ = Bounds::unbounded(num_variables_);
  variable_names_.resize(num_variables_);
  for (int j = 0; j < num_points_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      double lo = info.state_bounds.lower(i), hi = info.state_bounds.upper(i);
      if (j == 0) {
        lo = std::max(lo, info.initial_state_bounds.lower(i));
        hi = std::min(hi, info.initial_state_bounds.upper(i));
      }
      variable_bounds_.lower(state_index(j) + i) = lo;
      variable_bounds_.upper(state_index(j) + i) = hi;
      variable_names_[state_index(j) + i] = "x[" + std::to_string(j) + "]." + info.state_names[i];
    }
    for (int i = 0; i < nu_; ++i) {
      variable_bounds_.lower(control_index(j) + i) = info.control_bounds.lower(i);
      variable_bounds_.upper(control_index(j) + i) = info.control_bounds.upper(i);
      variable_names_[control_index(j) + i] =
          "u[" + std::to_string(j) + "]." + info.control_names[i];
    }
  }
  for (int i = 0; i < np_; ++i) {
    variable_bounds_.lower(p_offset() + i) = info.parameter_bounds.lower(i);
    variable_bounds_.upper(p_offset() + i) = info.parameter_bounds.upper(i);
    variable_names_[p_offset() + i] = "p." + info.parameter_names[i];
  }
  variable_bounds_.lower(tf_index()) = info.tf_lower;
  variable_bounds_.upper(tf_index()) = info.tf_upper;
  variable_names_[tf_index()] = "tf";

  // Control rows: Bernstein coefficients of each interval's control polynomial.
  for (int k = 0; k < K; ++k) {
    const Scheme& s = *schemes_[k];
    const int deg = static_cast<int>(s.tau.size()) - 1;
    const double ds = mesh_.breaks[k + 1] - mesh_.breaks[k];
    for (int c = 0; c < nu_; ++c) {
      const double ul = info.control_bounds.lower(c), uu = info.control_bounds.upper(c);
      if (std::isfinite(ul) || std::isfinite(uu))
        for (int i = 1; i < deg; ++i) {
          ControlRow row{c, {}, {}, 0.0, ul, uu};
          for (int q = 0; q <= deg; ++q) {
            row.points.push_back(first_point_[k] + q);
            row.coef.push_back(s.bernstein(i, q));
          }
          control_rows_.push_back(row);
        }
      const double rl = info.control_rate_bounds.lower(c), ru = info.control_rate_bounds.upper(c);
      for (int i = 0; i < deg; ++i)
        for (int side = 0; side < 2; ++side) {
          const double r = side == 0 ? ru : rl;
          if (!std::isfinite(r)) continue;
          // d (b_{i+1} - b_i) - r h <= 0 for the upper rate, >= 0 for the lower.
          ControlRow row{c, {}, {}, -r * ds, side == 0 ? -inf : 0.0, side == 0 ? 0.0 : inf};
          for (int q = 0; q <= deg; ++q) {
            row.points.push_back(first_point_[k] + q);
            row.coef.push_back(deg * (s.bernstein(i + 1, q) - s.bernstein(i, q)));
          }
          control_rows_.push_back(row);
        }
    }
  }

  // Periodic-control rows (collocation.hpp): values, then rates (tf times the rate difference).
  num_periodic_rows_ = 0;
  if (options_.periodic_controls) {
    for (int c = 0; c < nu_; ++c) {
      control_rows_.push_back(ControlRow{c, {0, num_points_ - 1}, {-1.0, 1.0}, 0.0, 0.0, 0.0});
    }
    for (int c = 0; c < nu_; ++c) {
      std::map<int, double> terms;  // by global point: the first and last interval may coincide
      const Scheme& sl = *schemes_[K - 1];
      const int dl = static_cast<int>(sl.tau.size()) - 1;
      const double dsl = mesh_.breaks[K] - mesh_.breaks[K - 1];
      for (int q = 0; q <= dl; ++q)
        terms[first_point_[K - 1] + q] +=
            dl * (sl.bernstein(dl, q) - sl.bernstein(dl - 1, q)) / dsl;
      const Scheme& sf = *schemes_[0];
      const int df = static_cast<int>(sf.tau.size()) - 1;
      const double dsf = mesh_.breaks[1] - mesh_.breaks[0];
      for (int q = 0; q <= df; ++q)
        terms[first_point_[0] + q] -= df * (sf.bernstein(1, q) - sf.bernstein(0, q)) / dsf;
      ControlRow row{c, {}, {}, 0.0, 0.0, 0.0};
      for (const auto& [point, coef] : terms) {
        row.points.push_back(point);
        row.coef.push_back(coef);
      }
      control_rows_.push_back(row);
    }
    num_periodic_rows_ = 2 * nu_;
  }

  // Constraint bounds.
  defect_rows_ = 0;
  for (int k = 0; k < K; ++k) defect_rows_ += static_cast<int>(schemes_[k]->a.rows()) * nx_;
  num_constraints_ =
      defect_rows_ + nb_ + num_points_ * nc_ + static_cast<int>(control_rows_.size());
  constraint_bounds_ = Bounds{Vector::Zero(num_constraints_), Vector::Zero(num_constraints_)};
  constraint_bounds_.lower.segment(boundary_row(), nb_) = info.boundary_bounds.lower;
  constraint_bounds_.upper.segment(boundary_row(), nb_) = info.boundary_bounds.upper;
  for (int j = 0; j < num_points_; ++j) {
    constraint_bounds_.lower.segment(path_row(j), nc_) = info.path_bounds.lower;
    constraint_bounds_.upper.segment(path_row(j), nc_) = info.path_bounds.upper;
  }
  for (std::size_t i = 0; i < control_rows_.size(); ++i) {
    constraint_bounds_.lower(control_row() + static_cast<int>(i)) = control_rows_[i].lower;
    constraint_bounds_.upper(control_row() + static_cast<int>(i)) = control_rows_[i].upper;
  }

  // Jacobian structure.
  const int local = nx_ + nu_;
  int row0 = 0;
  for (int k = 0; k < K; ++k) {
    const Scheme& s = *schemes_[k];
    const int m = static_cast<int>(s.tau.size());
    defect_entry_.push_back(static_cast<int>(jac_rows_.size()));
    // Row (rr, i) holds f at the points with b(rr, q) != 0 (all of X_q, U_q), X_q's state i
    // alone where only a(rr, q) != 0 (e.g. Hermite-Simpson's midpoint in the interpolation row,
    // Radau's other points), and p, tf only if some b(rr, q) != 0: no structural zeros.
    for (int rr = 0; rr < s.a.rows(); ++rr)
      for (int i = 0; i < nx_; ++i) {
        const int row = row0 + rr * nx_ + i;
        for (int q = 0; q < m; ++q) {
          const int base = state_index(first_point_[k] + q);
          if (s.b(rr, q) != 0.0) {
            for (int c = 0; c < local; ++c) {
              jac_rows_.push_back(row);
              jac_cols_.push_back(base + c);
            }
          } else if (s.a(rr, q) != 0.0) {
            jac_rows_.push_back(row);
            jac_cols_.push_back(base + i);
          }
        }
        if (!s.b.row(rr).isZero(0.0))
          for (int c = 0; c < np_ + 1; ++c) {
            jac_rows_.push_back(row);
            jac_cols_.push_back(p_offset() + c);
          }
      }
    row0 += static_cast<int>(s.a.rows()) * nx_;
  }
  boundary_entry_ = static_cast<int>(jac_rows_.size());
  const int nzb = ocp_->dimensions().nzb();
  for (int i = 0; i < nb_; ++i)
    for (int c = 0; c < nzb; ++c) {
      jac_rows_.push_back(boundary_row() + i);
      jac_cols_.push_back(boundary_column(c));
    }
  path_entry_ = static_cast<int>(jac_rows_.size());
  for (int j = 0; j < num_points_; ++j)
    for (int i = 0; i < nc_; ++i) {
      for (int c = 0; c < local; ++c) {
        jac_rows_.push_back(path_row(j) + i);
        jac_cols_.push_back(state_index(j) + c);
      }
      for (int c = 0; c < np_ + 1; ++c) {
        jac_rows_.push_back(path_row(j) + i);
        jac_cols_.push_back(p_offset() + c);
      }
    }
  control_entry_ = static_cast<int>(jac_rows_.size());
  int r = control_row();
  for (const ControlRow& row : control_rows_) {
    for (int point : row.points) {
      jac_rows_.push_back(r);
      jac_cols_.push_back(control_index(point) + row.channel);
    }
    if (row.tf_coef != 0.0) {
      jac_rows_.push_back(r);
      jac_cols_.push_back(tf_index());
    }
    ++r;
  }

  // Hessian structure: each point's block [X_j, U_j, p, tf] (lower triangle), then zb's.
  const int nl = local + np_ + 1;
  std::vector<int> cols(nl);
  for (int j = 0; j < num_points_; ++j) {
    for (int c = 0; c < local; ++c) cols[c] = state_index(j) + c;
    for (int c = 0; c <= np_; ++c) cols[local + c] = p_offset() + c;
    for (int a = 0; a < nl; ++a)
      for (int b = 0; b <= a; ++b) {
        hess_rows_.push_back(cols[a]);
        hess_cols_.push_back(cols[b]);
      }
  }
  for (int a = 0; a < nzb; ++a)
    for (int b = 0; b <= a; ++b) {
      const int ra = boundary_column(a), cb = boundary_column(b);
      hess_rows_.push_back(std::max(ra, cb));
      hess_cols_.push_back(std::min(ra, cb));
    }
}

int Collocation::boundary_column(int zb_index) const {
  const BoundaryLayout L(ocp_->dimensions());
  const int last = num_points_ - 1;
  if (zb_index < L.xf) return state_index(0) + zb_index - L.x0;
  if (zb_index < L.u0) return state_index(last) + zb_index - L.xf;
  if (zb_index < L.uf) return control_index(0) + zb_index - L.u0;
  if (zb_index < L.p) return control_index(last) + zb_index - L.uf;
  if (zb_index < L.tf) return p_offset() + zb_index - L.p;
  return tf_index();
}

Collocation::Workspace Collocation::make_workspace() const {
  const OcpDimensions& d = ocp_->dimensions();
  Workspace ws;
  ws.x.resize(nx_);
  ws.u.resize(nu_);
  ws.p.resize(np_);
  ws.f.resize(nx_);
  ws.zs.resize(d.nz());
  ws.zb.resize(d.nzb());
  ws.gz.resize(d.nz());
  ws.mu.resize(nx_);
  ws.out.resize(std::max({nb_, nc_, 1}));
  ws.jz.resize(std::max(nx_, nc_), d.nz());
  ws.hz.resize(d.nz(), d.nz());
  ws.hl.resize(nx_ + nu_ + np_ + 1, nx_ + nu_ + np_ + 1);
  ws.jb.resize(std::max(nb_, 1), d.nzb());
  ws.hb.resize(d.nzb(), d.nzb());
  ws.hbc.resize(d.nzb(), d.nzb());
  ws.hc.resize(d.nz(), d.nz());
  ws.gl.resize(d.nz());
  ws.gb.resize(d.nzb());
  int max_points = 0;
  for (const auto& s : schemes_) max_points = std::max(max_points, static_cast<int>(s->tau.size()));
  ws.fq.assign(max_points, Vector::Zero(nx_));
  ws.jq.assign(max_points, Matrix::Zero(nx_, d.nz()));
  ws.mu_point.assign(num_points_, Vector::Zero(nx_));
  ws.omega_point.assign(num_points_, 0.0);
  return ws;
}

void Collocation::stage_point(const ConstVectorRef& z, int j, Workspace& ws) const {
  const double tf = z(tf_index());
  ws.zs(0) = sigma_[j] * tf;
  ws.zs.segment(1, nx_ + nu_) = z.segment(state_index(j), nx_ + nu_);
  ws.zs.tail(np_) = z.segment(p_offset(), np_);
}

void Collocation::boundary_point(const ConstVectorRef& z, Workspace& ws) const {
  for (int c = 0; c < ws.zb.size(); ++c) ws.zb(c) = z(boundary_column(c));
}

double Collocation::objective(const ConstVectorRef& z, Workspace& ws) const {
  boundary_point(z, ws);
  double J = ocp_->boundary_cost(ws.zb);
  if (ocp_->has_running_cost()) {
    const double tf = z(tf_index());
    for (int k = 0; k < intervals(); ++k) {
      const Scheme& s = *schemes_[k];
      const double h = (mesh_.breaks[k + 1] - mesh_.breaks[k]) * tf;
      for (int q = 0; q < static_cast<int>(s.tau.size()); ++q) {
        if (s.weights(q) == 0.0) continue;
        stage_point(z, first_point_[k] + q, ws);
        J += h * s.weights(q) * ocp_->running_cost(ws.zs);
      }
    }
  }
  return J;
}

double Collocation::objective_gradient(const ConstVectorRef& z, VectorRef gradient,
                                       Workspace& ws) const {
  gradient.setZero();
  boundary_point(z, ws);
  double J = ocp_->boundary_cost_gradient(ws.zb, ws.gb);
  for (int c = 0; c < ws.gb.size(); ++c) gradient(boundary_column(c)) += ws.gb(c);
  if (ocp_->has_running_cost()) {
    const double tf = z(tf_index());
    for (int k = 0; k < intervals(); ++k) {
      const Scheme& s = *schemes_[k];
      const double ds = mesh_.breaks[k + 1] - mesh_.breaks[k];
      for (int q = 0; q < static_cast<int>(s.tau.size()); ++q) {
        if (s.weights(q) == 0.0) continue;
        const int j = first_point_[k] + q;
        stage_point(z, j, ws);
        const double L = ocp_->running_cost_gradient(ws.zs, ws.gz);
        const double w = ds * s.weights(q);
        J += w * tf * L;
        gradient.segment(state_index(j), nx_ + nu_) += (w * tf) * ws.gz.segment(1, nx_ + nu_);
        gradient.segment(p_offset(), np_) += (w * tf) * ws.gz.tail(np_);
        gradient(tf_index()) += w * (L + tf * sigma_[j] * ws.gz(0));
      }
    }
  }
  return J;
}

void Collocation::constraints(const ConstVectorRef& z, VectorRef g, Workspace& ws) const {
  const double tf = z(tf_index());
  int row = 0;
  for (int k = 0; k < intervals(); ++k) {
    const Scheme& s = *schemes_[k];
    const int m = static_cast<int>(s.tau.size());
    const double h = (mesh_.breaks[k + 1] - mesh_.breaks[k]) * tf;
    const int rows = static_cast<int>(s.a.rows());
    g.segment(row, rows * nx_).setZero();
    for (int q = 0; q < m; ++q) {
      const int j = first_point_[k] + q;
      const auto X = z.segment(state_index(j), nx_);
      bool need_f = false;
      for (int rr = 0; rr < rows; ++rr) {
        g.segment(row + rr * nx_, nx_) += s.a(rr, q) * X;
        need_f = need_f || s.b(rr, q) != 0.0;
      }
      if (!need_f) continue;
      stage_point(z, j, ws);
      ocp_->dynamics(ws.zs(0), ws.zs.segment(1, nx_), ws.zs.segment(1 + nx_, nu_), ws.zs.tail(np_),
                     ws.f);
      for (int rr = 0; rr < rows; ++rr)
        if (s.b(rr, q) != 0.0) g.segment(row + rr * nx_, nx_) += (h * s.b(rr, q)) * ws.f;
    }
    row += rows * nx_;
  }
  if (nb_ > 0) {
    boundary_point(z, ws);
    ocp_->boundary_constraints(ws.zb, ws.out.head(nb_));
    g.segment(boundary_row(), nb_) = ws.out.head(nb_);
  }
  if (nc_ > 0)
    for (int j = 0; j < num_points_; ++j) {
      stage_point(z, j, ws);
      ocp_->path_constraints(ws.zs, ws.out.head(nc_));
      g.segment(path_row(j), nc_) = ws.out.head(nc_);
    }
  row = control_row();
  for (const ControlRow& cr : control_rows_) {
    double v = cr.tf_coef * tf;
    for (std::size_t q = 0; q < cr.coef.size(); ++q)
      v += cr.coef[q] * z(control_index(cr.points[q]) + cr.channel);
    g(row++) = v;
  }
}

void Collocation::jacobian_values(const ConstVectorRef& z, VectorRef values, Workspace& ws) const {
  const double tf = z(tf_index());
  const int local = nx_ + nu_;
  std::vector<Vector>& f = ws.fq;
  std::vector<Matrix>& jac = ws.jq;
  for (int k = 0; k < intervals(); ++k) {
    const Scheme& s = *schemes_[k];
    const int m = static_cast<int>(s.tau.size());
    const double ds = mesh_.breaks[k + 1] - mesh_.breaks[k], h = ds * tf;
    for (int q = 0; q < m; ++q) {
      f[q].setZero();
      jac[q].setZero();
      if (s.b.col(q).isZero(0.0)) continue;
      stage_point(z, first_point_[k] + q, ws);
      ocp_->dynamics_jacobian(ws.zs(0), ws.zs.segment(1, nx_), ws.zs.segment(1 + nx_, nu_),
                              ws.zs.tail(np_), f[q], jac[q]);
    }
    int e = defect_entry_[k];
    for (int rr = 0; rr < s.a.rows(); ++rr)
      for (int i = 0; i < nx_; ++i) {
        for (int q = 0; q < m; ++q) {
          const double a = s.a(rr, q), b = h * s.b(rr, q);
          if (s.b(rr, q) != 0.0) {
            for (int c = 0; c < local; ++c) values(e++) = (c == i ? a : 0.0) + b * jac[q](i, 1 + c);
          } else if (a != 0.0) {
            values(e++) = a;
          }
        }
        if (s.b.row(rr).isZero(0.0)) continue;
        for (int c = 0; c < np_; ++c) {
          double v = 0.0;
          for (int q = 0; q < m; ++q) v += h * s.b(rr, q) * jac[q](i, 1 + local + c);
          values(e++) = v;
        }
        double vt = 0.0;
        for (int q = 0; q < m; ++q) {
          const int j = first_point_[k] + q;
          vt += ds * s.b(rr, q) * (f[q](i) + tf * sigma_[j] * jac[q](i, 0));
        }
        values(e++) = vt;
      }
  }
  const int nzb = ocp_->dimensions().nzb();
  if (nb_ > 0) {
    boundary_point(z, ws);
    ocp_->boundary_constraints_jacobian(ws.zb, ws.out.head(nb_), ws.jb.topRows(nb_));
    int e = boundary_entry_;
    for (int i = 0; i < nb_; ++i)
      for (int c = 0; c < nzb; ++c) values(e++) = ws.jb(i, c);
  }
  if (nc_ > 0) {
    int e = path_entry_;
    for (int j = 0; j < num_points_; ++j) {
      stage_point(z, j, ws);
      ocp_->path_constraints_jacobian(ws.zs, ws.out.head(nc_), ws.jz.topRows(nc_));
      for (int i = 0; i < nc_; ++i) {
        for (int c = 0; c < local + np_; ++c) values(e++) = ws.jz(i, 1 + c);
        values(e++) = sigma_[j] * ws.jz(i, 0);
      }
    }
  }
  int e = control_entry_;
  for (const ControlRow& cr : control_rows_) {
    for (double c : cr.coef) values(e++) = c;
    if (cr.tf_coef != 0.0) values(e++) = cr.tf_coef;
  }
}

void Collocation::hessian_values(const ConstVectorRef& z, double sigma,
                                 const ConstVectorRef& lambda, VectorRef values,
                                 Workspace& ws) const {
  const double tf = z(tf_index());
  const int local = nx_ + nu_, nl = local + np_ + 1, nz = ocp_->dimensions().nz();
  // Per point: the dynamics multiplier mu_j (h-free: the tf factor is applied below) and the
  // running-cost weight.
  std::vector<Vector>& mu = ws.mu_point;
  std::vector<double>& omega = ws.omega_point;
  for (int j = 0; j < num_points_; ++j) {
    mu[j].setZero();
    omega[j] = 0.0;
  }
  int row = 0;
  for (int k = 0; k < intervals(); ++k) {
    const Scheme& s = *schemes_[k];
    const double ds = mesh_.breaks[k + 1] - mesh_.breaks[k];
    for (int q = 0; q < static_cast<int>(s.tau.size()); ++q) {
      const int j = first_point_[k] + q;
      for (int rr = 0; rr < s.a.rows(); ++rr)
        if (s.b(rr, q) != 0.0) mu[j] += (ds * s.b(rr, q)) * lambda.segment(row + rr * nx_, nx_);
      omega[j] += sigma * ds * s.weights(q);
    }
    row += static_cast<int>(s.a.rows()) * nx_;
  }
  const bool running = ocp_->has_running_cost();
  int e = 0;
  Matrix& hc = ws.hc;
  for (int j = 0; j < num_points_; ++j) {
    stage_point(z, j, ws);
    const double sj = sigma_[j];
    ws.gz.setZero();
    ws.hz.setZero();
    const bool dyn = !mu[j].isZero(0.0);
    if (dyn) {
      ocp_->dynamics_jacobian(ws.zs(0), ws.zs.segment(1, nx_), ws.zs.segment(1 + nx_, nu_),
                              ws.zs.tail(np_), ws.f, ws.jz.topRows(nx_));
      ws.gz = ws.jz.topRows(nx_).transpose() * mu[j];
      ocp_->dynamics_hessian(ws.zs(0), ws.zs.segment(1, nx_), ws.zs.segment(1 + nx_, nu_),
                             ws.zs.tail(np_), mu[j], ws.hz);
    }
    if (running && omega[j] != 0.0) {
      ocp_->running_cost_gradient(ws.zs, ws.gl);
      ocp_->running_cost_hessian(ws.zs, hc);
      ws.gz += omega[j] * ws.gl;
      ws.hz += omega[j] * hc;
    }
    // T = tf phi(A w): tf A' H A + e (A' g)' + (A' g) e'.
    ws.hl.setZero();
    ws.hl.topLeftCorner(nl - 1, nl - 1) = tf * ws.hz.bottomRightCorner(nz - 1, nz - 1);
    ws.hl.row(nl - 1).head(nl - 1) = tf * sj * ws.hz.row(0).tail(nz - 1);
    ws.hl(nl - 1, nl - 1) = tf * sj * sj * ws.hz(0, 0);
    ws.hl.row(nl - 1).head(nl - 1) += ws.gz.tail(nz - 1).transpose();
    ws.hl(nl - 1, nl - 1) += 2.0 * sj * ws.gz(0);
    if (nc_ > 0) {
      const auto lc = lambda.segment(path_row(j), nc_);
      if (!lc.isZero(0.0)) {
        ocp_->path_constraints_hessian(ws.zs, lc, hc);
        ws.hl.topLeftCorner(nl - 1, nl - 1) += hc.bottomRightCorner(nz - 1, nz - 1);
        ws.hl.row(nl - 1).head(nl - 1) += sj * hc.row(0).tail(nz - 1);
        ws.hl(nl - 1, nl - 1) += sj * sj * hc(0, 0);
      }
    }
    for (int a = 0; a < nl; ++a)
      for (int b = 0; b <= a; ++b) values(e++) = ws.hl(a, b);
  }
  const int nzb = ocp_->dimensions().nzb();
  boundary_point(z, ws);
  ws.hb.setZero();
  if (sigma != 0.0) {
    ocp_->boundary_cost_hessian(ws.zb, ws.hb);
    ws.hb *= sigma;
  }
  if (nb_ > 0) {
    ocp_->boundary_constraints_hessian(ws.zb, lambda.segment(boundary_row(), nb_), ws.hbc);
    ws.hb += ws.hbc;
  }
  for (int a = 0; a < nzb; ++a)
    for (int b = 0; b <= a; ++b) values(e++) = ws.hb(a, b);
}

// ---------------------------------------------------------------------------------------------
// Interpolation, guesses, trajectories, error estimates and refinement.

void Collocation::evaluate(const ConstVectorRef& z, double s, VectorRef x, VectorRef u) const {
  s = std::clamp(s, 0.0, 1.0);
  const int K = intervals();
  int k = static_cast<int>(std::upper_bound(mesh_.breaks.begin(), mesh_.breaks.end(), s) -
                           mesh_.breaks.begin()) -
          1;
  k = std::clamp(k, 0, K - 1);
  const Scheme& sc = *schemes_[k];
  const int m = static_cast<int>(sc.tau.size());
  const double s0 = mesh_.breaks[k], ds = mesh_.breaks[k + 1] - s0;
  const double tau = (s - s0) / ds;
  const int first = first_point_[k];
  std::vector<double> l(m);
  lagrange_basis(sc.tau, tau, l.data(), nullptr);
  u.setZero();
  for (int q = 0; q < m; ++q) u += l[q] * z.segment(control_index(first + q), nu_);
  if (method_ == CollocationMethod::kRadau) {
    x.setZero();
    for (int q = 0; q < m; ++q) x += l[q] * z.segment(state_index(first + q), nx_);
    return;
  }
  // Cubic Hermite through the ends' states and rates.
  const double tf = z(tf_index()), h = ds * tf;
  const int last = first + m - 1;
  const Vector p = z.segment(p_offset(), np_);
  Vector f0(nx_), f1(nx_);
  ocp_->dynamics(sigma_[first] * tf, z.segment(state_index(first), nx_),
                 z.segment(control_index(first), nu_), p, f0);
  ocp_->dynamics(sigma_[last] * tf, z.segment(state_index(last), nx_),
                 z.segment(control_index(last), nu_), p, f1);
  const double t2 = tau * tau, t3 = t2 * tau;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + tau, h01 = -2 * t3 + 3 * t2,
               h11 = t3 - t2;
  x = h00 * z.segment(state_index(first), nx_) + (h10 * h) * f0 +
      h01 * z.segment(state_index(last), nx_) + (h11 * h) * f1;
}

Vector Collocation::guess_from_samples(const Vector& t, const Matrix& x, const Matrix& u,
                                       const Vector& p, double tf) const {
  const int n = static_cast<int>(t.size());
  if (n < 2 || x.rows() != n || u.rows() != n || x.cols() != nx_ || u.cols() != nu_ ||
      p.size() != np_)
    throw std::invalid_argument(
        "Collocation::guess_from_samples: needs at least two samples with nx states and nu "
        "controls each and np parameters");
  for (int i = 1; i < n; ++i)
    if (!(t(i) > t(i - 1)))
      throw std::invalid_argument("Collocation::guess_from_samples: times must increase");
  if (!(std::isfinite(tf) && tf > 0.0))
    throw std::invalid_argument("Collocation::guess_from_samples: tf must be finite and > 0");
  Vector z = Vector::Zero(num_variables_);
  for (int j = 0; j < num_points_; ++j) {
    const double tj = std::clamp(sigma_[j] * tf, t(0), t(n - 1));
    int i = static_cast<int>(std::upper_bound(t.data(), t.data() + n, tj) - t.data()) - 1;
    i = std::clamp(i, 0, n - 2);
    const double w = (tj - t(i)) / (t(i + 1) - t(i));
    z.segment(state_index(j), nx_) = ((1 - w) * x.row(i) + w * x.row(i + 1)).transpose();
    z.segment(control_index(j), nu_) = ((1 - w) * u.row(i) + w * u.row(i + 1)).transpose();
  }
  z.segment(p_offset(), np_) = p;
  z(tf_index()) = tf;
  return z;
}

Vector Collocation::interpolate_from(const Collocation& other,
                                     const ConstVectorRef& z_other) const {
  if (other.nx_ != nx_ || other.nu_ != nu_ || other.np_ != np_ ||
      z_other.size() != other.num_variables())
    throw std::invalid_argument("Collocation::interpolate_from: the other OCP's sizes differ");
  Vector z(num_variables_);
  Vector x(nx_), u(nu_);
  for (int j = 0; j < num_points_; ++j) {
    other.evaluate(z_other, sigma_[j], x, u);
    z.segment(state_index(j), nx_) = x;
    z.segment(control_index(j), nu_) = u;
  }
  z.segment(p_offset(), np_) = z_other.segment(other.p_offset(), np_);
  z(tf_index()) = z_other(other.tf_index());
  return z;
}

Trajectory Collocation::trajectory(const ConstVectorRef& z) const {
  Trajectory tr;
  tr.tf = z(tf_index());
  tr.t.resize(num_points_);
  tr.x.resize(num_points_, nx_);
  tr.u.resize(num_points_, nu_);
  for (int j = 0; j < num_points_; ++j) {
    tr.t(j) = sigma_[j] * tr.tf;
    tr.x.row(j) = z.segment(state_index(j), nx_).transpose();
    tr.u.row(j) = z.segment(control_index(j), nu_).transpose();
  }
  tr.p = z.segment(p_offset(), np_);
  if (ocp_->has_running_cost()) {
    Workspace ws = make_workspace();
    for (int k = 0; k < intervals(); ++k) {
      const Scheme& s = *schemes_[k];
      const double h = (mesh_.breaks[k + 1] - mesh_.breaks[k]) * tr.tf;
      for (int q = 0; q < static_cast<int>(s.tau.size()); ++q) {
        if (s.weights(q) == 0.0) continue;
        stage_point(z, first_point_[k] + q, ws);
        tr.running_cost += h * s.weights(q) * ocp_->running_cost(ws.zs);
      }
    }
  }
  return tr;
}

Collocation::ErrorEstimate Collocation::estimate_error(
    const ConstVectorRef& z, const AdaptiveIntegrationOptions& options) const {
  ErrorEstimate est;
  const int K = intervals();
  est.interval_error = Vector::Zero(K);
  const double tf = z(tf_index());
  const Vector p = z.segment(p_offset(), np_);
  Vector scale = Vector::Ones(nx_);
  for (int j = 0; j < num_points_; ++j)
    for (int i = 0; i < nx_; ++i)
      scale(i) = std::max(scale(i), 1.0 + std::abs(z(state_index(j) + i)));
  for (int k = 0; k < K; ++k) {
    const Scheme& s = *schemes_[k];
    const int m = static_cast<int>(s.tau.size());
    const int first = first_point_[k], last = first + m - 1;
    const double s0 = mesh_.breaks[k], ds = mesh_.breaks[k + 1] - s0;
    const std::vector<double> breaks = {s0 * tf, mesh_.breaks[k + 1] * tf};
    std::vector<double> l(m);
    const PieceControl control = [&](double t, int, VectorRef u) {
      const double tau = std::clamp((t / tf - s0) / ds, 0.0, 1.0);
      lagrange_basis(s.tau, tau, l.data(), nullptr);
      u.setZero();
      for (int q = 0; q < m; ++q) u += l[q] * z.segment(control_index(first + q), nu_);
    };
    const AdaptiveIntegrationResult r = integrate_adaptive_pieces(
        *ocp_, breaks, control, p, z.segment(state_index(first), nx_), options);
    if (!r.ok) {
      est.ok = false;
      est.message = "interval " + std::to_string(k) + ": " + r.message;
      est.interval_error(k) = std::numeric_limits<double>::infinity();
      continue;
    }
    double e = 0.0;
    for (int i = 0; i < nx_; ++i)
      e = std::max(e, std::abs(r.x_final(i) - z(state_index(last) + i)) / scale(i));
    est.interval_error(k) = e;
  }
  est.max_error = 0.0;
  for (int k = 0; k < K; ++k) est.max_error = std::max(est.max_error, est.interval_error(k));
  return est;
}

CollocationMesh Collocation::refined_mesh(const ErrorEstimate& estimate, double tolerance,
                                          int max_split) const {
  if (!(tolerance > 0.0) || max_split < 2)
    throw std::invalid_argument(
        "Collocation::refined_mesh: tolerance must be > 0 and max_split >= 2");
  if (estimate.interval_error.size() != intervals())
    throw std::invalid_argument("Collocation::refined_mesh: the estimate is of another mesh");
  CollocationMesh out;
  out.breaks.push_back(0.0);
  for (int k = 0; k < intervals(); ++k) {
    const double e = estimate.interval_error(k);
    const int n_points = method_ == CollocationMethod::kRadau ? mesh_.points[k] : 0;
    int parts = 1;
    if (!(e <= tolerance)) {
      const int order = collocation_order(method_, n_points);
      const double want = std::isfinite(e) ? std::ceil(std::pow(e / tolerance, 1.0 / (order + 1)))
                                           : static_cast<double>(max_split);
      parts = static_cast<int>(std::clamp(want, 2.0, static_cast<double>(max_split)));
    }
    const double s0 = mesh_.breaks[k], ds = mesh_.breaks[k + 1] - s0;
    for (int i = 1; i <= parts; ++i) {
      out.breaks.push_back(i == parts ? mesh_.breaks[k + 1] : s0 + ds * i / parts);
      if (method_ == CollocationMethod::kRadau) out.points.push_back(n_points);
    }
  }
  out.breaks.back() = 1.0;
  return out;
}

}  // namespace updraft
