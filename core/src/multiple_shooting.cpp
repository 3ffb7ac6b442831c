#include "updraft/core/multiple_shooting.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "updraft/core/single_shooting.hpp"

namespace updraft {

namespace {
// Local column of theta index `theta` in `block`, appended if new.
int local_theta_col(MultipleShooting::Block& block, std::vector<int>& theta_of_col, int theta,
                    int theta_offset) {
  const int global = theta_offset + theta;
  for (int c = 0; c < static_cast<int>(block.cols.size()); ++c)
    if (block.cols[c] == global) return c;
  theta_of_col.push_back(theta);
  block.cols.push_back(global);
  return static_cast<int>(block.cols.size()) - 1;
}
}  // namespace

MultipleShooting::MultipleShooting(std::shared_ptr<const Ocp> ocp,
                                   ControlParameterization controls, int steps,
                                   StagePathBounds stage_bounds)
    : ocp_(std::move(ocp)), controls_(std::move(controls)), steps_(steps) {
  if (!ocp_) throw std::invalid_argument("MultipleShooting: null OCP");
  if (steps_ <= 0) throw std::invalid_argument("MultipleShooting: steps must be > 0");
  const auto& d = ocp_->dimensions();
  const auto& info = ocp_->info();
  if (controls_.num_controls() != d.nu)
    throw std::invalid_argument("MultipleShooting: control parameterization has " +
                                std::to_string(controls_.num_controls()) + " channels, OCP has " +
                                std::to_string(d.nu) + " controls");
  nx_ = d.nx;
  nu_ = d.nu;
  np_ = d.np;
  nb_ = d.nb;
  nc_ = d.nc;
  nth_ = controls_.num_parameters();
  theta_offset_ = (steps_ + 1) * nx_;
  p_offset_ = theta_offset_ + nth_;
  tf_index_ = p_offset_ + np_;
  num_variables_ = tf_index_ + 1;
  control_rows_ = ControlBoundConstraints(controls_, steps_);
  for (int i = 0; i < nx_ && stage_bounds == StagePathBounds::kNodesAndStages; ++i)
    if (std::isfinite(info.state_bounds.lower(i)) || std::isfinite(info.state_bounds.upper(i)))
      stage_bounded_.push_back(i);
  const int nsb = static_cast<int>(stage_bounded_.size());
  num_constraints_ = stage_row() + 3 * steps_ * nsb;
  rk4_ = Rk4Integrator(ocp_.get(), steps_);

  // Bounds and names.
  variable_bounds_.lower.resize(num_variables_);
  variable_bounds_.upper.resize(num_variables_);
  for (int k = 0; k <= steps_; ++k) {
    Vector lo = info.state_bounds.lower, hi = info.state_bounds.upper;
    if (k == 0) {
      lo = lo.cwiseMax(info.initial_state_bounds.lower);
      hi = hi.cwiseMin(info.initial_state_bounds.upper);
    }
    variable_bounds_.lower.segment(k * nx_, nx_) = lo;
    variable_bounds_.upper.segment(k * nx_, nx_) = hi;
    for (int i = 0; i < nx_; ++i) {
      std::string name = i < static_cast<int>(info.state_names.size()) ? info.state_names[i]
                                                                        : std::string("x");
      if (i >= static_cast<int>(info.state_names.size())) name.append(std::to_string(i));
      name.append("[").append(std::to_string(k)).append("]");
      variable_names_.push_back(std::move(name));
    }
  }
  variable_bounds_.lower.segment(theta_offset_, nth_) = controls_.parameter_bounds().lower;
  variable_bounds_.upper.segment(theta_offset_, nth_) = controls_.parameter_bounds().upper;
  for (auto& n : controls_.parameter_names(info.control_names)) variable_names_.push_back(n);
  variable_bounds_.lower.segment(p_offset_, np_) = info.parameter_bounds.lower;
  variable_bounds_.upper.segment(p_offset_, np_) = info.parameter_bounds.upper;
  for (int i = 0; i < np_; ++i)
    variable_names_.push_back(i < static_cast<int>(info.parameter_names.size())
                                  ? info.parameter_names[i]
                                  : "p" + std::to_string(i));
  variable_bounds_.lower(tf_index_) = info.tf_lower;
  variable_bounds_.upper(tf_index_) = info.tf_upper;
  variable_names_.push_back("tf");

  constraint_bounds_.lower.setZero(num_constraints_);
  constraint_bounds_.upper.setZero(num_constraints_);
  constraint_bounds_.lower.segment(boundary_row(), nb_) = info.boundary_bounds.lower;
  constraint_bounds_.upper.segment(boundary_row(), nb_) = info.boundary_bounds.upper;
  for (int k = 0; k <= steps_; ++k) {
    constraint_bounds_.lower.segment(path_row(k), nc_) = info.path_bounds.lower;
    constraint_bounds_.upper.segment(path_row(k), nc_) = info.path_bounds.upper;
  }
  constraint_bounds_.lower.segment(control_row(), control_rows_.size()) =
      control_rows_.bounds().lower;
  constraint_bounds_.upper.segment(control_row(), control_rows_.size()) =
      control_rows_.bounds().upper;
  for (int r = 0; r < 3 * steps_; ++r)
    for (int j = 0; j < nsb; ++j) {
      constraint_bounds_.lower(stage_row() + r * nsb + j) = info.state_bounds.lower(stage_bounded_[j]);
      constraint_bounds_.upper(stage_row() + r * nsb + j) = info.state_bounds.upper(stage_bounded_[j]);
    }

  // Blocks: local unknowns and their map to each function's inputs.
  const double n = steps_;
  BasisTerm terms[ControlParameterization::kMaxTermsPerChannel];
  auto add_controls = [&](Block& b, std::vector<int>& theta_cols, int row0, double tau,
                          double tau_mid) {
    for (int c = 0; c < nu_; ++c) {
      const int nt = controls_.basis(c, tau, tau_mid, terms);
      for (int i = 0; i < nt; ++i) {
        const int col = local_theta_col(b, theta_cols, terms[i].index, theta_offset_);
        b.control.push_back({row0 + c, col, terms[i].index, terms[i].a, terms[i].b});
      }
    }
  };
  auto finish = [&](Block& b, int p_row, int tf_row) {
    for (int i = 0; i < np_; ++i) {
      b.cols.push_back(p_offset_ + i);
      b.fixed.push_back({p_row + i, static_cast<int>(b.cols.size()) - 1, 1.0});
    }
    b.cols.push_back(tf_index_);
    b.tf_col = static_cast<int>(b.cols.size()) - 1;
    if (tf_row >= 0) b.fixed.push_back({tf_row, b.tf_col, 1.0});
  };

  const StepLayout& sl = rk4_.layout();
  step_blocks_.resize(steps_);
  for (int k = 0; k < steps_; ++k) {
    Block& b = step_blocks_[k];
    b.num_inputs = sl.size;
    for (int i = 0; i < nx_; ++i) {
      b.cols.push_back(k * nx_ + i);
      b.fixed.push_back({sl.x + i, i, 1.0});
    }
    std::vector<int> theta_cols;
    const double mid = (k + 0.5) / n;
    add_controls(b, theta_cols, sl.ua, k / n, mid);
    add_controls(b, theta_cols, sl.ub, mid, mid);
    add_controls(b, theta_cols, sl.uc, (k + 1) / n, mid);
    finish(b, sl.p, sl.tf);
  }
  {
    const BoundaryLayout bl(d);
    Block& b = boundary_block_;
    b.num_inputs = d.nzb();
    for (int i = 0; i < nx_; ++i) {
      b.cols.push_back(i);
      b.fixed.push_back({bl.x0 + i, i, 1.0});
    }
    for (int i = 0; i < nx_; ++i) {
      b.cols.push_back(steps_ * nx_ + i);
      b.fixed.push_back({bl.xf + i, nx_ + i, 1.0});
    }
    std::vector<int> theta_cols;
    add_controls(b, theta_cols, bl.u0, 0.0, 0.5 / n);
    add_controls(b, theta_cols, bl.uf, 1.0, (n - 0.5) / n);
    finish(b, bl.p, bl.tf);
  }
  if (nc_ > 0) {
    path_blocks_.resize(steps_ + 1);
    const StageLayout zl(d);
    for (int k = 0; k <= steps_; ++k) {
      Block& b = path_blocks_[k];
      b.num_inputs = d.nz();
      for (int i = 0; i < nx_; ++i) {
        b.cols.push_back(k * nx_ + i);
        b.fixed.push_back({zl.x + i, i, 1.0});
      }
      std::vector<int> theta_cols;
      const double mid = k < steps_ ? (k + 0.5) / n : (n - 0.5) / n;
      add_controls(b, theta_cols, zl.u, k / n, mid);
      finish(b, zl.p, -1);
      b.fixed.push_back({zl.t, b.tf_col, k / n});  // t_k = k tf / N
    }
  }

  // Jacobian structure: defect rows (dense in the step block, -I on X_{k+1}), boundary, path.
  for (int k = 0; k < steps_; ++k) {
    const Block& b = step_blocks_[k];
    for (int i = 0; i < nx_; ++i) {
      for (int c : b.cols) {
        jac_rows_.push_back(k * nx_ + i);
        jac_cols_.push_back(c);
      }
      jac_rows_.push_back(k * nx_ + i);
      jac_cols_.push_back((k + 1) * nx_ + i);
    }
  }
  for (int i = 0; i < nb_; ++i)
    for (int c : boundary_block_.cols) {
      jac_rows_.push_back(boundary_row() + i);
      jac_cols_.push_back(c);
    }
  for (int k = 0; k < static_cast<int>(path_blocks_.size()); ++k)
    for (int i = 0; i < nc_; ++i)
      for (int c : path_blocks_[k].cols) {
        jac_rows_.push_back(path_row(k) + i);
        jac_cols_.push_back(c);
      }

  step_jacobian_offset_.assign(1, 0);
  step_hessian_offset_.assign(1, 0);
  for (const Block& b : step_blocks_) {
    add_block_structure(b);
    step_jacobian_offset_.push_back(step_jacobian_offset_.back() +
                                    nx_ * (static_cast<int>(b.cols.size()) + 1));
    step_hessian_offset_.push_back(static_cast<int>(hess_rows_.size()));
  }
  add_block_structure(boundary_block_);
  for (const Block& b : path_blocks_) add_block_structure(b);
  for (int r = 0; r < control_rows_.size(); ++r) {
    control_cols_.push_back(control_row_columns(r));
    const std::vector<int>& cols = control_cols_.back();
    for (int c : cols) {
      jac_rows_.push_back(control_row() + r);
      jac_cols_.push_back(c);
    }
    for (int a : cols)
      for (int b : cols)
        if (a >= b) {
          hess_rows_.push_back(a);
          hess_cols_.push_back(b);
        }
  }
  // Stage rows: dense in their step block (their Hessian lies in the step block's).
  for (int k = 0; k < steps_; ++k) {
    stage_jacobian_offset_.push_back(static_cast<int>(jac_rows_.size()));
    for (int r = 0; r < 3 * nsb; ++r)
      for (int c : step_blocks_[k].cols) {
        jac_rows_.push_back(stage_row() + 3 * nsb * k + r);
        jac_cols_.push_back(c);
      }
  }
}

void MultipleShooting::add_stage_jacobian(int k, Workspace& ws, VectorRef values,
                                          bool stage_jacobians_ready) const {
  const int nsb = static_cast<int>(stage_bounded_.size());
  if (nsb == 0) return;
  const int nc = static_cast<int>(step_blocks_[k].cols.size());
  int cursor = stage_jacobian_offset_[k];
  if (!stage_jacobians_ready) ws.stage_jac.resize(nx_, rk4_.layout().size);
  for (int st = 1; st <= 3; ++st) {
    if (!stage_jacobians_ready) rk4_.stage_state_jacobian(ws.tf, st, ws.scratch, ws.stage_jac);
    const Matrix& stage_jac = stage_jacobians_ready ? ws.stage_jacs[st - 1] : ws.stage_jac;
    for (int j = 0; j < nsb; ++j) {
      ws.out.noalias() = ws.jin.transpose() * stage_jac.row(stage_bounded_[j]).transpose();
      for (int c = 0; c < nc; ++c) values(cursor++) = ws.out(c);
    }
  }
}

std::vector<int> MultipleShooting::control_row_columns(int row) const {
  const ControlBoundConstraints::Row& r = control_rows_.rows()[row];
  std::vector<int> cols;
  for (int i = 0; i < r.num_theta; ++i) cols.push_back(theta_offset_ + r.theta[i]);
  cols.push_back(tf_index_);
  return cols;
}

void MultipleShooting::add_block_structure(const Block& block) {
  const int nd = static_cast<int>(block.cols.size());
  for (int i = 0; i < nd; ++i)
    for (int j = 0; j < nd; ++j)
      if (block.cols[i] >= block.cols[j]) {
        hess_rows_.push_back(block.cols[i]);
        hess_cols_.push_back(block.cols[j]);
      }
}

MultipleShooting::Workspace MultipleShooting::make_workspace() const {
  Workspace ws;
  const auto& d = ocp_->dimensions();
  ws.x0.resize(nx_);
  ws.theta.resize(nth_);
  ws.p.resize(np_);
  ws.scratch.resize(d);
  ws.ua.resize(nu_);
  ws.ub.resize(nu_);
  ws.uc.resize(nu_);
  ws.w.resize(rk4_.layout().size);
  ws.zb.resize(d.nzb());
  ws.zs.resize(d.nz());
  ws.lambda_x.resize(nx_);
  return ws;
}

void MultipleShooting::unpack(const ConstVectorRef& z, Workspace& ws) const {
  if (z.size() != num_variables_)
    throw std::invalid_argument("MultipleShooting: z has size " + std::to_string(z.size()) +
                                ", expected " + std::to_string(num_variables_));
  ws.theta = z.segment(theta_offset_, nth_);
  ws.p = z.segment(p_offset_, np_);
  ws.tf = z(tf_index_);
}

void MultipleShooting::stage_controls(int k, Workspace& ws) const {
  const double n = steps_;
  const double mid = (k + 0.5) / n;
  controls_.evaluate(ws.theta, ws.tf, k / n, mid, ws.ua);
  controls_.evaluate(ws.theta, ws.tf, mid, mid, ws.ub);
  controls_.evaluate(ws.theta, ws.tf, (k + 1) / n, mid, ws.uc);
  const StepLayout& sl = rk4_.layout();
  ws.w.segment(sl.ua, nu_) = ws.ua;
  ws.w.segment(sl.ub, nu_) = ws.ub;
  ws.w.segment(sl.uc, nu_) = ws.uc;
  ws.w.segment(sl.p, np_) = ws.p;
  ws.w(sl.tf) = ws.tf;
}

void MultipleShooting::fill_jin(const Block& block, const Workspace& ws, Matrix& jin) const {
  jin.setZero(block.num_inputs, static_cast<int>(block.cols.size()));
  for (const auto& f : block.fixed) jin(f.row, f.col) += f.coef;
  for (const auto& c : block.control) {
    jin(c.row, c.col) += c.a + c.b * ws.tf;
    jin(c.row, block.tf_col) += c.b * ws.theta(c.theta);
  }
}

Vector MultipleShooting::from_single_shooting(const SingleShooting& ss,
                                              const ConstVectorRef& v) const {
  if (ss.steps() != steps_ || ss.controls().num_parameters() != nth_)
    throw std::invalid_argument("MultipleShooting: single shooting grid or controls differ");
  const Trajectory tr = ss.simulate(v);
  Vector z(num_variables_);
  for (int k = 0; k <= steps_; ++k) z.segment(k * nx_, nx_) = tr.x.row(k).transpose();
  Vector x0(nx_), theta(nth_), p(np_);
  double tf = 0.0;
  ss.layout().unpack(v, x0, theta, p, tf);
  z.segment(theta_offset_, nth_) = theta;
  z.segment(p_offset_, np_) = p;
  z(tf_index_) = tf;
  return z;
}

Vector MultipleShooting::to_single_shooting(const SingleShooting& ss,
                                            const ConstVectorRef& z) const {
  if (ss.steps() != steps_ || ss.controls().num_parameters() != nth_)
    throw std::invalid_argument("MultipleShooting: single shooting grid or controls differ");
  if (z.size() != num_variables_)
    throw std::invalid_argument("MultipleShooting: z has the wrong size");
  return ss.layout().pack(z.segment(0, nx_), z.segment(theta_offset_, nth_),
                          z.segment(p_offset_, np_), z(tf_index_));
}

Trajectory MultipleShooting::trajectory(const ConstVectorRef& z) const {
  Workspace ws = make_workspace();
  unpack(z, ws);
  Trajectory tr;
  tr.tf = ws.tf;
  tr.p = ws.p;
  tr.t.resize(steps_ + 1);
  tr.x.resize(steps_ + 1, nx_);
  tr.u.resize(steps_ + 1, nu_);
  const double n = steps_;
  Vector u(nu_);
  for (int k = 0; k <= steps_; ++k) {
    tr.t(k) = ws.tf * k / n;
    tr.x.row(k) = z.segment(k * nx_, nx_).transpose();
    controls_.evaluate(ws.theta, ws.tf, k / n, k < steps_ ? (k + 0.5) / n : (n - 0.5) / n, u);
    tr.u.row(k) = u.transpose();
  }
  return tr;
}

double MultipleShooting::objective(const ConstVectorRef& z, Workspace& ws) const {
  unpack(z, ws);
  double value = 0.0;
  if (ocp_->has_running_cost()) {
    Vector xn(nx_);
    for (int k = 0; k < steps_; ++k) {
      stage_controls(k, ws);
      double q = 0.0;
      rk4_.step(k, ws.tf, z.segment(k * nx_, nx_), ws.ua, ws.ub, ws.uc, ws.p, xn, &q, ws.scratch);
      value += q;
    }
  }
  fill_boundary_point(z, ws);
  return value + ocp_->boundary_cost(ws.zb);
}

void MultipleShooting::fill_boundary_point(const ConstVectorRef& z, Workspace& ws) const {
  const BoundaryLayout bl(ocp_->dimensions());
  const double n = steps_;
  ws.zb.segment(bl.x0, nx_) = z.head(nx_);
  ws.zb.segment(bl.xf, nx_) = z.segment(steps_ * nx_, nx_);
  controls_.evaluate(ws.theta, ws.tf, 0.0, 0.5 / n, ws.ua);
  controls_.evaluate(ws.theta, ws.tf, 1.0, (n - 0.5) / n, ws.uc);
  ws.zb.segment(bl.u0, nu_) = ws.ua;
  ws.zb.segment(bl.uf, nu_) = ws.uc;
  ws.zb.segment(bl.p, np_) = ws.p;
  ws.zb(bl.tf) = ws.tf;
}

double MultipleShooting::objective_gradient(const ConstVectorRef& z, VectorRef gradient,
                                            Workspace& ws) const {
  const double value = objective(z, ws);  // leaves zb in ws
  gradient.setZero();
  Vector gzb(ws.zb.size());
  ocp_->boundary_cost_gradient(ws.zb, gzb);
  fill_jin(boundary_block_, ws, ws.jin);
  ws.out = ws.jin.transpose() * gzb;
  for (int i = 0; i < static_cast<int>(boundary_block_.cols.size()); ++i)
    gradient(boundary_block_.cols[i]) += ws.out(i);
  if (ocp_->has_running_cost()) {
    for (int k = 0; k < steps_; ++k) {
      const Block& b = step_blocks_[k];
      stage_controls(k, ws);
      rk4_.step_jacobian(k, ws.tf, z.segment(k * nx_, nx_), ws.ua, ws.ub, ws.uc, ws.p, ws.step,
                         ws.scratch);
      fill_jin(b, ws, ws.jin);
      ws.out = ws.jin.transpose() * ws.step.jacobian.row(nx_).transpose();
      for (int i = 0; i < static_cast<int>(b.cols.size()); ++i) gradient(b.cols[i]) += ws.out(i);
    }
  }
  return value;
}

void MultipleShooting::constraints(const ConstVectorRef& z, VectorRef g, Workspace& ws) const {
  objective(z, ws);  // unpacks and fills zb
  Vector xn(nx_);
  for (int k = 0; k < steps_; ++k) {
    stage_controls(k, ws);
    rk4_.step(k, ws.tf, z.segment(k * nx_, nx_), ws.ua, ws.ub, ws.uc, ws.p, xn, nullptr,
              ws.scratch);
    g.segment(k * nx_, nx_) = xn - z.segment((k + 1) * nx_, nx_);
    const int nsb = static_cast<int>(stage_bounded_.size());
    for (int st = 1; st <= 3 && nsb > 0; ++st) {
      ws.xs.resize(nx_);
      rk4_.stage_state(ws.tf, z.segment(k * nx_, nx_), st, ws.scratch, ws.xs);
      for (int j = 0; j < nsb; ++j)
        g(stage_row() + (3 * k + st - 1) * nsb + j) = ws.xs(stage_bounded_[j]);
    }
  }
  if (nb_ > 0) {
    Vector b(nb_);
    ocp_->boundary_constraints(ws.zb, b);
    g.segment(boundary_row(), nb_) = b;
  }
  if (nc_ > 0) {
    const double n = steps_;
    Vector c(nc_), u(nu_);
    for (int k = 0; k <= steps_; ++k) {
      controls_.evaluate(ws.theta, ws.tf, k / n, k < steps_ ? (k + 0.5) / n : (n - 0.5) / n, u);
      ws.zs << ws.tf * k / n, z.segment(k * nx_, nx_), u, ws.p;
      ocp_->path_constraints(ws.zs, c);
      g.segment(path_row(k), nc_) = c;
    }
  }
  if (control_rows_.size() > 0)
    control_rows_.values(ws.theta, ws.tf, g.segment(control_row(), control_rows_.size()));
}

void MultipleShooting::check_step_range(int step_begin, int step_end) const {
  if (step_begin < 0 || step_end < step_begin || step_end > steps_)
    throw std::invalid_argument("MultipleShooting: step range [" + std::to_string(step_begin) +
                                ", " + std::to_string(step_end) + ") is not within [0, " +
                                std::to_string(steps_) + "]");
}

void MultipleShooting::jacobian_values(const ConstVectorRef& z, VectorRef values,
                                       Workspace& ws) const {
  step_jacobian_values(z, 0, steps_, values, ws);
  rest_jacobian_values(z, values, ws);
}

void MultipleShooting::step_jacobian_values(const ConstVectorRef& z, int step_begin,
                                            int step_end, VectorRef values,
                                            Workspace& ws) const {
  check_step_range(step_begin, step_end);
  unpack(z, ws);
  int cursor = step_jacobian_offset_[step_begin];
  for (int k = step_begin; k < step_end; ++k) {
    const Block& b = step_blocks_[k];
    stage_controls(k, ws);
    rk4_.step_jacobian(k, ws.tf, z.segment(k * nx_, nx_), ws.ua, ws.ub, ws.uc, ws.p, ws.step,
                       ws.scratch);
    add_step_jacobian(b, ws, values, cursor);
    add_stage_jacobian(k, ws, values);
  }
}

void MultipleShooting::add_step_jacobian(const Block& block, Workspace& ws, VectorRef values,
                                         int& cursor, bool jin_ready) const {
  if (!jin_ready) fill_jin(block, ws, ws.jin);
  ws.jloc.noalias() = ws.step.jacobian.topRows(nx_) * ws.jin;
  for (int i = 0; i < nx_; ++i) {
    for (int c = 0; c < static_cast<int>(block.cols.size()); ++c)
      values(cursor++) = ws.jloc(i, c);
    values(cursor++) = -1.0;
  }
}

void MultipleShooting::rest_jacobian_values(const ConstVectorRef& z, VectorRef values,
                                            Workspace& ws) const {
  unpack(z, ws);
  fill_boundary_point(z, ws);
  int cursor = step_jacobian_offset_.back();
  if (nb_ > 0) {
    Vector bv(nb_);
    ws.jb.resize(nb_, ws.zb.size());
    ocp_->boundary_constraints_jacobian(ws.zb, bv, ws.jb);
    fill_jin(boundary_block_, ws, ws.jin);
    ws.jloc.noalias() = ws.jb * ws.jin;
    for (int i = 0; i < nb_; ++i)
      for (int c = 0; c < static_cast<int>(boundary_block_.cols.size()); ++c)
        values(cursor++) = ws.jloc(i, c);
  }
  if (nc_ > 0) {
    const double n = steps_;
    Vector c(nc_), u(nu_);
    Matrix jc(nc_, ws.zs.size());
    for (int k = 0; k <= steps_; ++k) {
      const Block& b = path_blocks_[k];
      controls_.evaluate(ws.theta, ws.tf, k / n, k < steps_ ? (k + 0.5) / n : (n - 0.5) / n, u);
      ws.zs << ws.tf * k / n, z.segment(k * nx_, nx_), u, ws.p;
      ocp_->path_constraints_jacobian(ws.zs, c, jc);
      fill_jin(b, ws, ws.jin);
      ws.jloc.noalias() = jc * ws.jin;
      for (int i = 0; i < nc_; ++i)
        for (int col = 0; col < static_cast<int>(b.cols.size()); ++col)
          values(cursor++) = ws.jloc(i, col);
    }
  }
  ControlBoundConstraints::RowDerivatives d;
  for (int r = 0; r < control_rows_.size(); ++r) {
    control_rows_.derivatives(r, ws.theta, ws.tf, false, d);
    const int nl = control_rows_.rows()[r].num_theta + 1;
    for (int i = 0; i < nl; ++i) values(cursor++) = d.gradient[i];
  }
}

void MultipleShooting::add_block_hessian(const Block& block, const Matrix& hin, const Vector& gin,
                                         Workspace& ws, VectorRef values, int& cursor) const {
  fill_jin(block, ws, ws.jin);
  ws.jhin.noalias() = ws.jin.transpose() * hin;  // in the workspace: no temporary per call
  ws.hloc.noalias() = ws.jhin * ws.jin;
  // Bilinear control terms: d2 u / (d theta d tf) = b.
  for (const auto& c : block.control) {
    const double v = gin(c.row) * c.b;
    ws.hloc(c.col, block.tf_col) += v;
    ws.hloc(block.tf_col, c.col) += v;
  }
  const int nd = static_cast<int>(block.cols.size());
  for (int i = 0; i < nd; ++i)
    for (int j = 0; j < nd; ++j)
      if (block.cols[i] >= block.cols[j]) values(cursor++) = ws.hloc(i, j);
}

void MultipleShooting::hessian_values(const ConstVectorRef& z, double sigma,
                                      const ConstVectorRef& lambda, VectorRef values,
                                      Workspace& ws) const {
  step_hessian_values(z, sigma, lambda, 0, steps_, values, ws);
  rest_hessian_values(z, sigma, lambda, values, ws);
}

void MultipleShooting::jacobian_and_hessian_values(const ConstVectorRef& z, double sigma,
                                                   const ConstVectorRef& lambda,
                                                   VectorRef jacobian, VectorRef hessian,
                                                   Workspace& ws) const {
  step_jacobian_and_hessian_values(z, sigma, lambda, 0, steps_, jacobian, hessian, ws);
  rest_jacobian_values(z, jacobian, ws);
  rest_hessian_values(z, sigma, lambda, hessian, ws);
}

void MultipleShooting::step_hessian_values(const ConstVectorRef& z, double sigma,
                                           const ConstVectorRef& lambda, int step_begin,
                                           int step_end, VectorRef values,
                                           Workspace& ws) const {
  step_second_order_values(z, sigma, lambda, step_begin, step_end, nullptr, values, ws);
}

void MultipleShooting::step_jacobian_and_hessian_values(const ConstVectorRef& z, double sigma,
                                                        const ConstVectorRef& lambda,
                                                        int step_begin, int step_end,
                                                        VectorRef jacobian, VectorRef hessian,
                                                        Workspace& ws) const {
  step_second_order_values(z, sigma, lambda, step_begin, step_end, &jacobian, hessian, ws);
}

void MultipleShooting::step_second_order_values(const ConstVectorRef& z, double sigma,
                                                const ConstVectorRef& lambda, int step_begin,
                                                int step_end, VectorRef* jacobian,
                                                VectorRef values, Workspace& ws) const {
  check_step_range(step_begin, step_end);
  unpack(z, ws);
  const StepLayout& sl = rk4_.layout();
  int cursor = step_hessian_offset_[step_begin];
  int jacobian_cursor = step_jacobian_offset_[step_begin];
  ws.hin.resize(sl.size, sl.size);
  ws.gin.resize(sl.size);
  Matrix& hw = ws.hin;
  Vector& gw = ws.gin;
  for (int k = step_begin; k < step_end; ++k) {
    stage_controls(k, ws);
    const auto xk = z.segment(k * nx_, nx_);
    ws.lambda_x = lambda.segment(k * nx_, nx_);
    const double lq = ocp_->has_running_cost() ? sigma : 0.0;
    const int nsb = static_cast<int>(stage_bounded_.size());
    if (nsb > 0) {
      ws.stage_lambda.setZero(nx_, 3);
      for (int st = 1; st <= 3; ++st)
        for (int j = 0; j < nsb; ++j)
          ws.stage_lambda(stage_bounded_[j], st - 1) =
              lambda(stage_row() + (3 * k + st - 1) * nsb + j);
    }
    rk4_.step_hessian(k, ws.tf, xk, ws.ua, ws.ub, ws.uc, ws.p, ws.lambda_x, lq, hw, ws.scratch,
                      &ws.step, nsb > 0 ? &ws.stage_lambda : nullptr);
    gw = ws.step.jacobian.topRows(nx_).transpose() * ws.lambda_x;
    if (lq != 0.0) gw += lq * ws.step.jacobian.row(nx_).transpose();
    if (nsb > 0) {
      for (int st = 1; st <= 3; ++st) {
        Matrix& stage_jac = ws.stage_jacs[st - 1];
        stage_jac.resize(nx_, sl.size);
        rk4_.stage_state_jacobian(ws.tf, st, ws.scratch, stage_jac);
        gw.noalias() += stage_jac.transpose() * ws.stage_lambda.col(st - 1);
      }
    }
    add_block_hessian(step_blocks_[k], hw, gw, ws, values, cursor);  // leaves the block's jin
    if (jacobian != nullptr) {
      add_step_jacobian(step_blocks_[k], ws, *jacobian, jacobian_cursor, true);
      add_stage_jacobian(k, ws, *jacobian, true);
    }
  }
}

void MultipleShooting::rest_hessian_values(const ConstVectorRef& z, double sigma,
                                           const ConstVectorRef& lambda, VectorRef values,
                                           Workspace& ws) const {
  unpack(z, ws);
  fill_boundary_point(z, ws);
  int cursor = step_hessian_offset_.back();
  {
    const int nzb = static_cast<int>(ws.zb.size());
    Matrix hb(nzb, nzb), htmp(nzb, nzb);
    Vector gb(nzb), bv(nb_);
    ocp_->boundary_cost_hessian(ws.zb, hb);
    hb *= sigma;
    ocp_->boundary_cost_gradient(ws.zb, gb);
    gb *= sigma;
    if (nb_ > 0) {
      const auto mu = lambda.segment(boundary_row(), nb_);
      ocp_->boundary_constraints_hessian(ws.zb, mu, htmp);
      hb += htmp;
      ws.jb.resize(nb_, nzb);
      ocp_->boundary_constraints_jacobian(ws.zb, bv, ws.jb);
      gb += ws.jb.transpose() * mu;
    }
    add_block_hessian(boundary_block_, hb, gb, ws, values, cursor);
  }
  if (nc_ > 0) {
    const double n = steps_;
    const int nz = static_cast<int>(ws.zs.size());
    Vector c(nc_), u(nu_), gc(nz);
    Matrix jc(nc_, nz), hc(nz, nz);
    for (int k = 0; k <= steps_; ++k) {
      controls_.evaluate(ws.theta, ws.tf, k / n, k < steps_ ? (k + 0.5) / n : (n - 0.5) / n, u);
      ws.zs << ws.tf * k / n, z.segment(k * nx_, nx_), u, ws.p;
      const auto mu = lambda.segment(path_row(k), nc_);
      ocp_->path_constraints_hessian(ws.zs, mu, hc);
      ocp_->path_constraints_jacobian(ws.zs, c, jc);
      gc = jc.transpose() * mu;
      add_block_hessian(path_blocks_[k], hc, gc, ws, values, cursor);
    }
  }
  ControlBoundConstraints::RowDerivatives d;
  for (int r = 0; r < control_rows_.size(); ++r) {
    const double mu = lambda(control_row() + r);
    const std::vector<int>& cols = control_cols_[r];
    const int nl = static_cast<int>(cols.size());
    if (mu != 0.0) control_rows_.derivatives(r, ws.theta, ws.tf, true, d);
    for (int i = 0; i < nl; ++i)
      for (int j = 0; j < nl; ++j)
        if (cols[i] >= cols[j]) values(cursor++) = mu != 0.0 ? mu * d.hessian[i * nl + j] : 0.0;
  }
}

}  // namespace updraft
