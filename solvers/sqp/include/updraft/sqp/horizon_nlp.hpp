#pragma once
// HorizonNlp<Nx, Nu>: a StageProblem (OP2) as a multiple-shooting NlpProblem, for solving the
// same horizon problem with a general NLP solver (Ipopt) and comparing with RiccatiSqp.
//
// Variables w = [u_0, z_1, u_1, z_2, ..., u_{N-1}, z_N] (N (Nu + Nx), interleaved so the KKT
// matrix is banded); z_0 is the problem's initial state. Constraints c_i = z_{i+1} - F_i(z_i, u_i)
// = 0, i = 0 .. N-1 (N Nx rows). Objective sum_i l_i(z_i, u_i) + l_N(z_N), the problem's own
// costs (including its interior-point boundary function). Control bounds are simple bounds;
// `state_bounds` (optional) adds simple bounds on every z_i (use the boundary function's domain,
// e.g. the airspeed limits, so that an interior-point solver never evaluates the cost outside it).
// Exact first and second derivatives: dynamics_hessian() and stage_cost_derivatives(); the
// Hessian of the Lagrangian is sigma * Hess(l) - Hess(lambda_i' F_i) per stage.
//
// Header-only; needs the updraft_solvers target (NlpProblem). Not thread-safe (mutable scratch).

#include <limits>
#include <vector>

#include "updraft/core/stage_problem.hpp"
#include "updraft/solvers/nlp.hpp"

namespace updraft::sqp {

template <int Nx, int Nu>
class HorizonNlp : public NlpProblem {
 public:
  using Problem = StageProblem<Nx, Nu>;
  using VectorX = typename Problem::VectorX;
  using VectorU = typename Problem::VectorU;
  static constexpr int kBlock = Nx + Nu;

  // state_lower / state_upper: bounds on z_1 .. z_N (may be +-inf).
  HorizonNlp(const Problem& problem, const VectorX& state_lower, const VectorX& state_upper)
      : problem_(&problem), n_(problem.horizon()) {
    const int nv = n_ * kBlock, nc = n_ * Nx;
    vb_.lower.resize(nv);
    vb_.upper.resize(nv);
    for (int i = 0; i < n_; ++i) {
      vb_.lower.segment(u_index(i), Nu) = problem.control_lower();
      vb_.upper.segment(u_index(i), Nu) = problem.control_upper();
      vb_.lower.segment(z_index(i + 1), Nx) = state_lower;
      vb_.upper.segment(z_index(i + 1), Nx) = state_upper;
    }
    cb_.lower = Vector::Zero(nc);
    cb_.upper = Vector::Zero(nc);
    // Jacobian: block row i: I on z_{i+1}, -A_i on z_i (i >= 1), -B_i on u_i.
    for (int i = 0; i < n_; ++i) {
      for (int r = 0; r < Nx; ++r) {
        const int row = i * Nx + r;
        if (i >= 1)
          for (int c = 0; c < Nx; ++c) push_jac(row, z_index(i) + c);
        for (int c = 0; c < Nu; ++c) push_jac(row, u_index(i) + c);
        push_jac(row, z_index(i + 1) + r);
      }
    }
    // Hessian: lower triangle of each stage block over (z_i, u_i) and of z_N.
    for (int i = 0; i < n_; ++i) {
      for (int a = 0; a < kBlock; ++a) {
        for (int b = 0; b < kBlock; ++b) {
          if (i == 0 && (a < Nx || b < Nx)) continue;  // z_0 is not a variable
          const int ga = stage_var(i, a), gb = stage_var(i, b);
          if (ga < gb) continue;
          hr_.push_back(ga);
          hc_.push_back(gb);
        }
      }
    }
    for (int a = 0; a < Nx; ++a)
      for (int b = 0; b <= a; ++b) {
        hr_.push_back(z_index(n_) + a);
        hc_.push_back(z_index(n_) + b);
      }
  }

  // Offsets of u_i (0 <= i < N) and z_i (1 <= i <= N) in w.
  static int u_index(int i) { return i * kBlock; }
  static int z_index(int i) { return (i - 1) * kBlock + Nu; }

  // w from controls and the states of their rollout (states[0] = z_0 is not stored).
  Vector pack(const std::vector<VectorU>& u, const std::vector<VectorX>& z) const {
    Vector w(n_ * kBlock);
    for (int i = 0; i < n_; ++i) {
      w.segment(u_index(i), Nu) = u[i];
      w.segment(z_index(i + 1), Nx) = z[i + 1];
    }
    return w;
  }
  VectorU control(const ConstVectorRef& w, int i) const { return w.segment(u_index(i), Nu); }

  int num_variables() const override { return n_ * kBlock; }
  int num_constraints() const override { return n_ * Nx; }
  const Bounds& variable_bounds() const override { return vb_; }
  const Bounds& constraint_bounds() const override { return cb_; }

  double objective(const ConstVectorRef& w) const override {
    double f = 0.0;
    for (int i = 0; i < n_; ++i) f += problem_->stage_cost(i, state(w, i), control(w, i));
    return f + problem_->terminal_cost(state(w, n_));
  }
  double objective_gradient(const ConstVectorRef& w, VectorRef g) const override {
    g.setZero();
    double f = 0.0;
    VectorX lx;
    VectorU lu;
    typename Problem::MatrixXX lxx;
    typename Problem::MatrixUX lux;
    typename Problem::MatrixUU luu;
    for (int i = 0; i < n_; ++i) {
      f += problem_->stage_cost_derivatives(i, state(w, i), control(w, i), lx, lu, lxx, lux, luu);
      if (i >= 1) g.segment(z_index(i), Nx) += lx;
      g.segment(u_index(i), Nu) += lu;
    }
    f += problem_->terminal_cost_derivatives(state(w, n_), lx, lxx);
    g.segment(z_index(n_), Nx) += lx;
    return f;
  }
  void constraints(const ConstVectorRef& w, VectorRef c) const override {
    VectorX zn;
    for (int i = 0; i < n_; ++i) {
      problem_->dynamics(i, state(w, i), control(w, i), zn);
      c.segment(i * Nx, Nx) = state(w, i + 1) - zn;
    }
  }
  const std::vector<int>& jacobian_rows() const override { return jr_; }
  const std::vector<int>& jacobian_cols() const override { return jc_; }
  void jacobian_values(const ConstVectorRef& w, VectorRef v) const override {
    VectorX zn;
    typename Problem::MatrixXX a;
    typename Problem::MatrixXU b;
    int k = 0;
    for (int i = 0; i < n_; ++i) {
      problem_->dynamics_jacobian(i, state(w, i), control(w, i), zn, a, b);
      for (int r = 0; r < Nx; ++r) {
        if (i >= 1)
          for (int c = 0; c < Nx; ++c) v(k++) = -a(r, c);
        for (int c = 0; c < Nu; ++c) v(k++) = -b(r, c);
        v(k++) = 1.0;
      }
    }
  }
  bool has_hessian() const override { return true; }
  const std::vector<int>& hessian_rows() const override { return hr_; }
  const std::vector<int>& hessian_cols() const override { return hc_; }
  void hessian_values(const ConstVectorRef& w, double sigma, const ConstVectorRef& lambda,
                      VectorRef v) const override {
    VectorX lx, zn, lam;
    VectorU lu;
    typename Problem::MatrixXX lxx, a, hxx;
    typename Problem::MatrixXU b;
    typename Problem::MatrixUX lux, hux;
    typename Problem::MatrixUU luu, huu;
    Eigen::Matrix<double, kBlock, kBlock> h;
    int k = 0;
    for (int i = 0; i < n_; ++i) {
      const VectorX zi = state(w, i);
      const VectorU ui = control(w, i);
      problem_->stage_cost_derivatives(i, zi, ui, lx, lu, lxx, lux, luu);
      lam = lambda.segment(i * Nx, Nx);
      problem_->dynamics_hessian(i, zi, ui, lam, zn, a, b, hxx, hux, huu);
      // c_i = z_{i+1} - F_i: the constraint's Hessian is -Hess(lambda' F).
      h.template topLeftCorner<Nx, Nx>() = sigma * lxx - hxx;
      h.template bottomLeftCorner<Nu, Nx>() = sigma * lux - hux;
      h.template topRightCorner<Nx, Nu>() = h.template bottomLeftCorner<Nu, Nx>().transpose();
      h.template bottomRightCorner<Nu, Nu>() = sigma * luu - huu;
      for (int p = 0; p < kBlock; ++p) {
        for (int q = 0; q < kBlock; ++q) {
          if (i == 0 && (p < Nx || q < Nx)) continue;
          if (stage_var(i, p) < stage_var(i, q)) continue;
          v(k++) = h(p, q);
        }
      }
    }
    problem_->terminal_cost_derivatives(state(w, n_), lx, lxx);
    for (int p = 0; p < Nx; ++p)
      for (int q = 0; q <= p; ++q) v(k++) = sigma * lxx(p, q);
  }

 private:
  // Global index of local variable a of stage i: a < Nx -> z_i(a), else u_i(a - Nx).
  static int stage_var(int i, int a) { return a < Nx ? z_index(i) + a : u_index(i) + (a - Nx); }
  VectorX state(const ConstVectorRef& w, int i) const {
    if (i == 0) return problem_->initial_state();
    return w.segment(z_index(i), Nx);
  }
  void push_jac(int r, int c) {
    jr_.push_back(r);
    jc_.push_back(c);
  }

  const Problem* problem_;
  int n_;
  Bounds vb_, cb_;
  std::vector<int> jr_, jc_, hr_, hc_;
};

}  // namespace updraft::sqp
