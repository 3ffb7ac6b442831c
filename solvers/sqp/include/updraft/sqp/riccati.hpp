#pragma once
// The Riccati recursion (seed paper 3, eqs 135-140) for the quadratic program QP1 (Table 3-3):
//
//   minimize   sum_{i=0}^{N-1} [ qx_i' dx_i + qu_i' du_i + 0.5 dx_i' Q_i dx_i + du_i' M_i dx_i
//                               + 0.5 du_i' R_i du_i ] + qx_N' dx_N + 0.5 dx_N' Q_N dx_N
//   subject to dx_0 = 0,  dx_{i+1} = A_i dx_i + B_i du_i.
//
// Backward (with S_N = Q_N, s_N = qx_N):
//   Quu = R + B'SB,  Qux = M + B'SA,  Qxx = Q + A'SA,  qu~ = qu + B's,  qx~ = qx + A's
//   K = -Quu^{-1} Qux,  k = -Quu^{-1} qu~,  S_i = Qxx + Qux' K,  s_i = qx~ + Qux' k
// Forward: du_i = K_i dx_i + k_i, dx_{i+1} = A_i dx_i + B_i du_i.
// (s_i is the QP co-state of eq 139 at dx = 0; S_i the matrix of eq 140.)
//
// Positive-definite modification (paper 3 after eq 140: "adding a diagonal positive definite
// matrix" to R_i, Bertsekas): when the Cholesky factorization of R_i + B_i' S_{i+1} B_i (which the
// step needs anyway) meets a pivot below min_curvature at some node, the sweep is repeated with
// R_i + mu I at EVERY node, mu = mu_min, 10 mu_min, ... (Levenberg-Marquardt), until all are
// positive definite; the SQP starts each iteration from the previous mu / 10. (A pivot is a
// Schur complement of the matrix, so every pivot is at least its smallest eigenvalue: the test
// accepts every matrix whose eigenvalues are all >= min_curvature, and only positive-definite
// ones.) A per-node shift (only where the test fails) was tried first and rejected:
// the glider's reduced Hessian is strongly indefinite away from the optimum (the energy cost is
// concave in V, and P' F_xx is large), and shifting one node to a small positive curvature makes
// -Qux' Quu^-1 Qux huge, so S explodes backward through the horizon (1e50 at N = 200). With one mu
// for all nodes S stays bounded (as mu grows it tends to the gradient method's cost-to-go). The
// recursion then solves the QP with R_i + mu I exactly, so a sparse KKT solve of that QP
// reproduces it (tested).
//
// Active control bounds (eqs 123-124): a component j of node i flagged active gets the diagonal
// Hessian of eq 123: column j of B_i and row j of M_i are taken as zero, row and column j of R_i
// as zero except R_jj = max(R_jj + B_j' S_{i+1} B_j, min_curvature) (the exact diagonal curvature
// of the reduced problem), and its linear term becomes the full reduced gradient g_ij = dJ/du_ij.
// The step of an active component is therefore the scaled-gradient step -g_ij / R_jj, decoupled
// from the rest, as in Bertsekas' projected Newton method.
//
// In place: the recursion reads a stage's data (a, b, q, m, r, qx, qu) and writes only its
// outputs (gains, mu, the active set and the active components' R_jj and g_ij); the modifications
// are applied to its own temporaries, so a repeated sweep (a larger mu) needs no copy of the
// stages. solved_qp_stage() spells out the QP that was solved (for cross-checks).
//
// No heap allocation: fixed-size Eigen types on the stack and workspaces sized at construction.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

namespace updraft::sqp {

template <int Nx, int Nu>
struct LqStage {
  using VectorX = Eigen::Matrix<double, Nx, 1>;
  using VectorU = Eigen::Matrix<double, Nu, 1>;
  Eigen::Matrix<double, Nx, Nx> a = Eigen::Matrix<double, Nx, Nx>::Zero();
  Eigen::Matrix<double, Nx, Nu> b = Eigen::Matrix<double, Nx, Nu>::Zero();
  Eigen::Matrix<double, Nx, Nx> q = Eigen::Matrix<double, Nx, Nx>::Zero();
  Eigen::Matrix<double, Nu, Nx> m = Eigen::Matrix<double, Nu, Nx>::Zero();
  Eigen::Matrix<double, Nu, Nu> r = Eigen::Matrix<double, Nu, Nu>::Zero();
  VectorX qx = VectorX::Zero();
  VectorU qu = VectorU::Zero();
  // Outputs of the recursion.
  Eigen::Matrix<double, Nu, Nx> gain_k = Eigen::Matrix<double, Nu, Nx>::Zero();  // K_i
  VectorU gain_ff = VectorU::Zero();                                             // k_i
  double regularization = 0.0;  // mu added to R's diagonal (0 if Quu was positive definite)
  Eigen::Matrix<bool, Nu, 1> active = Eigen::Matrix<bool, Nu, 1>::Constant(false);
  VectorU active_curvature = VectorU::Zero();  // R_jj of eq 123 where active (before mu), else 0
  VectorU active_gradient = VectorU::Zero();   // g_ij where active, else 0
};

// The data of the QP that the recursion solved at a stage (after backward()): the eq-123
// modification of its active components and mu on R's diagonal applied to the stage's data.
template <int Nx, int Nu>
LqStage<Nx, Nu> solved_qp_stage(const LqStage<Nx, Nu>& st) {
  LqStage<Nx, Nu> q = st;
  for (int j = 0; j < Nu; ++j) {
    if (!st.active(j)) continue;
    q.b.col(j).setZero();
    q.m.row(j).setZero();
    q.r.row(j).setZero();
    q.r.col(j).setZero();
    q.r(j, j) = st.active_curvature(j);
    q.qu(j) = st.active_gradient(j);
  }
  q.r.diagonal().array() += st.regularization;
  q.regularization = 0.0;
  return q;
}

template <int Nx, int Nu>
struct LqTerminal {
  Eigen::Matrix<double, Nx, Nx> q = Eigen::Matrix<double, Nx, Nx>::Zero();
  Eigen::Matrix<double, Nx, 1> qx = Eigen::Matrix<double, Nx, 1>::Zero();
};

template <int Nx, int Nu>
class RiccatiRecursion {
 public:
  using VectorX = Eigen::Matrix<double, Nx, 1>;
  using VectorU = Eigen::Matrix<double, Nu, 1>;
  using MatrixXX = Eigen::Matrix<double, Nx, Nx>;
  using MatrixUX = Eigen::Matrix<double, Nu, Nx>;
  using MatrixUU = Eigen::Matrix<double, Nu, Nu>;
  using MatrixXU = Eigen::Matrix<double, Nx, Nu>;
  using Mask = Eigen::Matrix<bool, Nu, 1>;

  explicit RiccatiRecursion(double min_curvature = 1e-8) : min_curvature_(min_curvature) {}
  void set_min_curvature(double c) { min_curvature_ = c; }

  // Starts the backward sweep: (S, s) = (Q_N, qx_N).
  void begin(const LqTerminal<Nx, Nu>& t) {
    s_mat_ = 0.5 * (t.q + t.q.transpose());
    s_vec_ = t.qx;
  }

  // One backward step at a stage with R_i <- R_i + mu I; (S, s) become S_i, s_i. Components
  // flagged in `active` get the eq-123 modification, with reduced_gradient supplying g_ij. Reads
  // the stage's data, writes its outputs. Returns false (and leaves S, s unchanged) if the
  // Cholesky factorization of R + mu I + B'SB meets a pivot below min_curvature.
  bool backward(LqStage<Nx, Nu>& st, const Mask& active, const VectorU& reduced_gradient,
                double mu = 0.0) {
    st.active = active;
    st.regularization = mu;
    // lazyProduct: coefficient-based, unrolled products for the small fixed sizes (Eigen's
    // default sends 8 x 8 x 8 products to its blocked GEMM kernel, several times slower here).
    // B' is materialized so that every product runs down contiguous columns (a lazy product
    // with a transposed left factor reduces each coefficient horizontally instead); products
    // with A' are dot products of A's columns.
    bt_ = st.b.transpose();
    sa_.noalias() = s_mat_.lazyProduct(st.a);
    sb_.noalias() = s_mat_.lazyProduct(st.b);
    quu_ = st.r;
    quu_.noalias() += bt_.lazyProduct(sb_);
    quu_ = 0.5 * (quu_ + quu_.transpose()).eval();
    qux_ = st.m;
    qux_.noalias() += bt_.lazyProduct(sa_);
    if constexpr (Nx <= kFullProductMaxNx) {
      // Up to 8 states a column of A'SA is one vector register (AVX-512): the full product.
      at_ = st.a.transpose();
      qxx_ = st.q;
      qxx_.noalias() += at_.lazyProduct(sa_);
    } else {
      // Q + A'SA is symmetric: its lower triangle only, each entry a dot product of two
      // contiguous columns (half the flops of the full product; the upper triangle is not read).
      for (int j = 0; j < Nx; ++j) {
        for (int i = j; i < Nx; ++i) qxx_(i, j) = st.q(i, j) + st.a.col(i).dot(sa_.col(j));
      }
    }
    qu_ = st.qu;
    qu_.noalias() += bt_.lazyProduct(s_vec_);
    for (int i = 0; i < Nx; ++i) qx_(i) = st.qx(i) + st.a.col(i).dot(s_vec_);
    st.active_curvature.setZero();
    st.active_gradient.setZero();
    if (active.any()) {
      for (int j = 0; j < Nu; ++j) {
        if (!active(j)) continue;
        double h = quu_(j, j);
        if (!(h >= min_curvature_)) h = min_curvature_ > 0.0 ? min_curvature_ : 1.0;
        quu_.row(j).setZero();
        quu_.col(j).setZero();
        quu_(j, j) = h;
        qux_.row(j).setZero();
        qu_(j) = reduced_gradient(j);
        st.active_curvature(j) = h;
        st.active_gradient(j) = reduced_gradient(j);
      }
    }
    if (mu > 0.0) quu_.diagonal().array() += mu;
    if (!cholesky_in_place(quu_)) return false;
    // K' = -Qux' Quu^-1: the substitutions run on the Nx-vectors of Qux' (columns), vectorized.
    quxt_ = qux_.transpose();
    kt_ = quxt_;
    cholesky_solve_columns(kt_);
    st.gain_k = -kt_.transpose();
    st.gain_ff = qu_;
    cholesky_solve(st.gain_ff);
    st.gain_ff = -st.gain_ff;
    // S_i = Qxx + Qux' K (symmetric: the lower triangle is kept and mirrored).
    s_mat_ = qxx_;
    s_mat_.noalias() += quxt_.lazyProduct(st.gain_k);
    for (int j = 1; j < Nx; ++j) {
      for (int i = 0; i < j; ++i) s_mat_(i, j) = s_mat_(j, i);
    }
    s_vec_ = qx_;
    s_vec_.noalias() += quxt_.lazyProduct(st.gain_ff);
    return true;
  }

  const MatrixXX& s_matrix() const { return s_mat_; }
  const VectorX& s_vector() const { return s_vec_; }

  // The backward sweep with the positive-definite modification: sweeps with mu = 0 (or mu0), then
  // mu = mu_min, growing by `factor`, until every pivot of R_i + mu I + B_i' S_{i+1} B_i is >=
  // min_curvature (at most max_sweeps sweeps). Writes the stages' outputs (solved_qp_stage()
  // gives the QP solved). Returns mu, or -1 if no sweep succeeded.
  double regularized_backward(std::vector<LqStage<Nx, Nu>>& stages,
                              const LqTerminal<Nx, Nu>& terminal, const std::vector<Mask>& active,
                              const std::vector<VectorU>& reduced_gradient, double mu0,
                              double mu_min, double factor, int max_sweeps, int* sweeps) {
    const int n = static_cast<int>(stages.size());
    double mu = mu0 >= mu_min ? mu0 : 0.0;
    for (int sweep = 1; sweep <= max_sweeps; ++sweep) {
      if (sweeps) *sweeps = sweep;
      begin(terminal);
      bool ok = true;
      for (int i = n - 1; i >= 0 && ok; --i) {
        ok = backward(stages[i], active[i], reduced_gradient[i], mu);
      }
      if (ok) return mu;
      mu = mu <= 0.0 ? mu_min : mu * factor;
    }
    return -1.0;
  }

  // A whole solve for data already assembled (tests, the KKT cross-check): the regularized sweep
  // (mu from 0, then 1e-6 growing by 10) and the forward sweep. du has N entries and dx N + 1.
  // Returns mu (-1 on failure).
  double solve(std::vector<LqStage<Nx, Nu>>& stages, const LqTerminal<Nx, Nu>& terminal,
               const std::vector<Mask>& active, const std::vector<VectorU>& reduced_gradient,
               std::vector<VectorU>& du, std::vector<VectorX>& dx) {
    const double mu = regularized_backward(stages, terminal, active, reduced_gradient, 0.0, 1e-6,
                                           10.0, 40, nullptr);
    if (mu >= 0.0) forward(stages, du, dx);
    return mu;
  }
  double solve(std::vector<LqStage<Nx, Nu>>& stages, const LqTerminal<Nx, Nu>& terminal,
               std::vector<VectorU>& du, std::vector<VectorX>& dx) {
    const std::vector<Mask> none(stages.size(), Mask::Constant(false));
    const std::vector<VectorU> zero(stages.size(), VectorU::Zero());
    return solve(stages, terminal, none, zero, du, dx);
  }

  // du_i = K_i dx_i + k_i, dx_{i+1} = A_i dx_i + B_i du_i with the active columns of B_i taken
  // as zero (eq 123).
  static void forward(const std::vector<LqStage<Nx, Nu>>& stages, std::vector<VectorU>& du,
                      std::vector<VectorX>& dx) {
    const int n = static_cast<int>(stages.size());
    dx[0].setZero();
    for (int i = 0; i < n; ++i) {
      const LqStage<Nx, Nu>& st = stages[i];
      du[i] = st.gain_ff;
      du[i].noalias() += st.gain_k * dx[i];
      dx[i + 1].noalias() = st.a * dx[i];
      if (st.active.any()) {
        dx[i + 1].noalias() += st.b * st.active.select(VectorU::Zero(), du[i]);
      } else {
        dx[i + 1].noalias() += st.b * du[i];
      }
    }
  }

  // The Cholesky factorization m = L L' in place (L in the lower triangle; the strict upper
  // triangle is left as it was). Returns false at the first pivot L_jj^2 below min_curvature
  // (or not finite).
  bool cholesky_in_place(MatrixUU& m) const {
    for (int j = 0; j < Nu; ++j) {
      double d = m(j, j);
      for (int k = 0; k < j; ++k) d -= m(j, k) * m(j, k);
      if (!(d >= min_curvature_) || !std::isfinite(d)) return false;
      const double l = std::sqrt(d);
      m(j, j) = l;
      for (int i = j + 1; i < Nu; ++i) {
        double v = m(i, j);
        for (int k = 0; k < j; ++k) v -= m(i, k) * m(j, k);
        m(i, j) = v / l;
      }
    }
    return true;
  }

  // x <- x quu^-1 (x: Nx x Nu) with the Cholesky factor in quu_: the substitutions of
  // cholesky_solve on the columns of x, each step one vector operation over the Nx rows.
  void cholesky_solve_columns(MatrixXU& x) const {
    const MatrixUU& l = quu_;  // L in the lower triangle
    for (int i = 0; i < Nu; ++i) {
      for (int k = 0; k < i; ++k) x.col(i) -= l(i, k) * x.col(k);
      x.col(i) /= l(i, i);
    }
    for (int i = Nu - 1; i >= 0; --i) {
      for (int k = i + 1; k < Nu; ++k) x.col(i) -= l(k, i) * x.col(k);
      x.col(i) /= l(i, i);
    }
  }

  // x <- quu^-1 x with the Cholesky factor in quu_, by forward and back substitution spelled out
  // (Eigen's triangular solve takes its blocked, dynamically sized path even for Nu x Nu).
  template <int Cols>
  void cholesky_solve(Eigen::Matrix<double, Nu, Cols>& x) const {
    const MatrixUU& l = quu_;  // L in the lower triangle
    for (int c = 0; c < Cols; ++c) {
      for (int i = 0; i < Nu; ++i) {
        double v = x(i, c);
        for (int k = 0; k < i; ++k) v -= l(i, k) * x(k, c);
        x(i, c) = v / l(i, i);
      }
      for (int i = Nu - 1; i >= 0; --i) {
        double v = x(i, c);
        for (int k = i + 1; k < Nu; ++k) v -= l(k, i) * x(k, c);
        x(i, c) = v / l(i, i);
      }
    }
  }

 private:
  double min_curvature_;
  MatrixXX s_mat_ = MatrixXX::Zero(), qxx_ = MatrixXX::Zero(), sa_ = MatrixXX::Zero();
  MatrixUX bt_ = MatrixUX::Zero();
  VectorX s_vec_ = VectorX::Zero(), qx_ = VectorX::Zero();
  MatrixXU sb_ = MatrixXU::Zero();
  MatrixUU quu_ = MatrixUU::Zero();
  MatrixXU quxt_ = MatrixXU::Zero(), kt_ = MatrixXU::Zero();
  MatrixXX at_ = MatrixXX::Zero();
  // Largest state dimension for which Q + A'SA is formed as one full lazy product (measured:
  // faster up to 8 states, the lower triangle by dot products from 12; sqp_bench BM_Riccati).
  static constexpr int kFullProductMaxNx = 8;
  MatrixUX qux_ = MatrixUX::Zero();
  VectorU qu_ = VectorU::Zero();
};

}  // namespace updraft::sqp
