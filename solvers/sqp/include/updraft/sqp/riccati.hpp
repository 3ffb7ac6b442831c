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
// matrix" to R_i, Bertsekas): when R_i + B_i' S_{i+1} B_i has an eigenvalue below min_curvature at
// some node, the sweep is repeated with R_i + mu I at EVERY node, mu = mu_min, 10 mu_min, ...
// (Levenberg-Marquardt), until all are positive definite; the SQP starts each iteration from the
// previous mu / 10. A per-node shift (only where the test fails) was tried first and rejected:
// the glider's reduced Hessian is strongly indefinite away from the optimum (the energy cost is
// concave in V, and P' F_xx is large), and shifting one node to a small positive curvature makes
// -Qux' Quu^-1 Qux huge, so S explodes backward through the horizon (1e50 at N = 200). With one mu
// for all nodes S stays bounded (as mu grows it tends to the gradient method's cost-to-go). The
// recursion then solves the QP with R_i + mu I exactly, so a sparse KKT solve of that QP
// reproduces it (tested).
//
// Active control bounds (eqs 123-124): a component j of node i flagged active gets the diagonal
// Hessian of eq 123: column j of B_i and row j of M_i are zeroed, row and column j of R_i are
// zeroed except R_jj = max(R_jj + B_j' S_{i+1} B_j, min_curvature) (the exact diagonal curvature
// of the reduced problem), and its linear term becomes the full reduced gradient g_ij = dJ/du_ij.
// The step of an active component is therefore the scaled-gradient step -g_ij / R_jj, decoupled
// from the rest, as in Bertsekas' projected Newton method. The modification is written into the
// stage data, which then describe exactly the QP that was solved.
//
// No heap allocation: fixed-size Eigen types on the stack and workspaces sized at construction.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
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
  VectorU gain_ff = VectorU::Zero();                                              // k_i
  double regularization = 0.0;  // mu added to R's diagonal (0 if Quu was positive definite)
  Eigen::Matrix<bool, Nu, 1> active = Eigen::Matrix<bool, Nu, 1>::Constant(false);
};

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

  // One backward step at a stage with R_i <- R_i + mu I; (S, s) become S_i, s_i. If active has
  // any true entry, the stage's data are modified as described above with reduced_gradient
  // supplying g_ij. Returns false (and leaves S, s unchanged) if R + mu I + B'SB has an
  // eigenvalue below min_curvature.
  bool backward(LqStage<Nx, Nu>& st, const Mask& active, const VectorU& reduced_gradient,
                double mu = 0.0) {
    st.active = active;
    if (active.any()) {
      for (int j = 0; j < Nu; ++j) {
        if (!active(j)) continue;
        const auto bj = st.b.col(j);
        double h = st.r(j, j) + bj.dot(s_mat_ * bj);
        if (!(h >= min_curvature_)) h = min_curvature_ > 0.0 ? min_curvature_ : 1.0;
        st.b.col(j).setZero();
        st.m.row(j).setZero();
        st.r.row(j).setZero();
        st.r.col(j).setZero();
        st.r(j, j) = h;
        st.qu(j) = reduced_gradient(j);
      }
    }
    // lazyProduct: coefficient-based, unrolled products for the small fixed sizes (Eigen's
    // default sends 8 x 8 x 8 products to its blocked GEMM kernel, several times slower here).
    // A' and B' are materialized so that every product runs down contiguous columns (a lazy
    // product with a transposed left factor reduces each coefficient horizontally instead).
    at_ = st.a.transpose();
    bt_ = st.b.transpose();
    sa_.noalias() = s_mat_.lazyProduct(st.a);
    sb_.noalias() = s_mat_.lazyProduct(st.b);
    quu_ = st.r;
    quu_.noalias() += bt_.lazyProduct(sb_);
    quu_ = 0.5 * (quu_ + quu_.transpose()).eval();
    qux_ = st.m;
    qux_.noalias() += bt_.lazyProduct(sa_);
    qxx_ = st.q;
    qxx_.noalias() += at_.lazyProduct(sa_);
    qu_ = st.qu;
    qu_.noalias() += bt_.lazyProduct(s_vec_);
    qx_ = st.qx;
    qx_.noalias() += at_.lazyProduct(s_vec_);

    if (mu > 0.0) {
      quu_.diagonal().array() += mu;
      st.r.diagonal().array() += mu;
    }
    st.regularization = mu;
    if (!(min_eigenvalue(quu_) >= min_curvature_)) return false;
    llt_.compute(quu_);
    st.gain_k = qux_;
    cholesky_solve(st.gain_k);
    st.gain_k = -st.gain_k;
    st.gain_ff = qu_;
    cholesky_solve(st.gain_ff);
    st.gain_ff = -st.gain_ff;
    quxt_ = qux_.transpose();
    s_mat_ = qxx_;
    s_mat_.noalias() += quxt_.lazyProduct(st.gain_k);
    s_mat_ = 0.5 * (s_mat_ + s_mat_.transpose()).eval();
    s_vec_ = qx_;
    s_vec_.noalias() += quxt_.lazyProduct(st.gain_ff);
    return true;
  }

  const MatrixXX& s_matrix() const { return s_mat_; }
  const VectorX& s_vector() const { return s_vec_; }

  // The backward sweep with the positive-definite modification: sweeps with mu = 0 (or mu0), then
  // mu = mu_min, growing by `factor`, until R_i + mu I + B_i' S_{i+1} B_i >= min_curvature at
  // every node (at most max_sweeps sweeps). `work` receives the data of the QP solved (original
  // plus the active-bound modification and mu I). Returns mu, or -1 if no sweep succeeded.
  double regularized_backward(const std::vector<LqStage<Nx, Nu>>& original,
                              std::vector<LqStage<Nx, Nu>>& work,
                              const LqTerminal<Nx, Nu>& terminal, const std::vector<Mask>& active,
                              const std::vector<VectorU>& reduced_gradient, double mu0,
                              double mu_min, double factor, int max_sweeps, int* sweeps) {
    const int n = static_cast<int>(original.size());
    double mu = mu0 >= mu_min ? mu0 : 0.0;
    for (int sweep = 1; sweep <= max_sweeps; ++sweep) {
      if (sweeps) *sweeps = sweep;
      begin(terminal);
      bool ok = true;
      for (int i = n - 1; i >= 0 && ok; --i) {
        work[i] = original[i];
        ok = backward(work[i], active[i], reduced_gradient[i], mu);
      }
      if (ok) return mu;
      mu = mu <= 0.0 ? mu_min : mu * factor;
    }
    return -1.0;
  }

  // A whole solve for data already assembled (tests, the KKT cross-check): the regularized sweep
  // (mu from 0, then 1e-6 growing by 10) and the forward sweep. The stage data are replaced by
  // those of the QP solved. du has N entries and dx N + 1. Returns mu (-1 on failure).
  double solve(std::vector<LqStage<Nx, Nu>>& stages, const LqTerminal<Nx, Nu>& terminal,
               const std::vector<Mask>& active, const std::vector<VectorU>& reduced_gradient,
               std::vector<VectorU>& du, std::vector<VectorX>& dx) {
    const std::vector<LqStage<Nx, Nu>> original = stages;
    const double mu = regularized_backward(original, stages, terminal, active, reduced_gradient,
                                           0.0, 1e-6, 10.0, 40, nullptr);
    if (mu >= 0.0) forward(stages, du, dx);
    return mu;
  }
  double solve(std::vector<LqStage<Nx, Nu>>& stages, const LqTerminal<Nx, Nu>& terminal,
               std::vector<VectorU>& du, std::vector<VectorX>& dx) {
    const std::vector<Mask> none(stages.size(), Mask::Constant(false));
    const std::vector<VectorU> zero(stages.size(), VectorU::Zero());
    return solve(stages, terminal, none, zero, du, dx);
  }

  static void forward(const std::vector<LqStage<Nx, Nu>>& stages, std::vector<VectorU>& du,
                      std::vector<VectorX>& dx) {
    const int n = static_cast<int>(stages.size());
    dx[0].setZero();
    for (int i = 0; i < n; ++i) {
      const LqStage<Nx, Nu>& st = stages[i];
      du[i] = st.gain_ff;
      du[i].noalias() += st.gain_k * dx[i];
      dx[i + 1].noalias() = st.a * dx[i];
      dx[i + 1].noalias() += st.b * du[i];
    }
  }

  // x <- quu^-1 x with the Cholesky factor in llt_, by forward and back substitution spelled out
  // (Eigen's triangular solve takes its blocked, dynamically sized path even for Nu x Nu).
  template <int Cols>
  void cholesky_solve(Eigen::Matrix<double, Nu, Cols>& x) const {
    const MatrixUU& l = llt_.matrixLLT();  // L in the lower triangle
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

  static double min_eigenvalue(const MatrixUU& m) {
    if constexpr (Nu == 1) {
      return m(0, 0);
    } else if constexpr (Nu == 2) {
      const double tr = 0.5 * (m(0, 0) + m(1, 1));
      const double d = 0.5 * (m(0, 0) - m(1, 1));
      return tr - std::sqrt(d * d + m(0, 1) * m(1, 0));
    } else {
      Eigen::SelfAdjointEigenSolver<MatrixUU> es;
      if constexpr (Nu == 3) {
        es.computeDirect(m, Eigen::EigenvaluesOnly);
      } else {
        es.compute(m, Eigen::EigenvaluesOnly);
      }
      return es.eigenvalues().minCoeff();
    }
  }

 private:
  double min_curvature_;
  MatrixXX s_mat_ = MatrixXX::Zero(), qxx_ = MatrixXX::Zero(), sa_ = MatrixXX::Zero();
  MatrixXX at_ = MatrixXX::Zero();
  MatrixUX bt_ = MatrixUX::Zero();
  MatrixXU quxt_ = MatrixXU::Zero();
  VectorX s_vec_ = VectorX::Zero(), qx_ = VectorX::Zero();
  MatrixXU sb_ = MatrixXU::Zero();
  MatrixUU quu_ = MatrixUU::Zero();
  MatrixUX qux_ = MatrixUX::Zero();
  VectorU qu_ = VectorU::Zero();
  Eigen::LLT<MatrixUU> llt_{Nu};
};

}  // namespace updraft::sqp
