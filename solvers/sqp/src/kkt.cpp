#include "updraft/sqp/kkt.hpp"

#include <Eigen/SparseCore>
#include <Eigen/UmfPackSupport>
#include <stdexcept>

namespace updraft::sqp {

KktSolution solve_lq_kkt(const LqProblemData& d) {
  const int n = d.horizon(), nx = d.nx, nu = d.nu;
  auto check = [&](const Eigen::MatrixXd& m, int rows, int cols, const char* what) {
    if (m.rows() != rows || m.cols() != cols)
      throw std::invalid_argument(std::string("solve_lq_kkt: ") + what + " has the wrong size");
  };
  if (n < 1 || nx < 1 || nu < 1) throw std::invalid_argument("solve_lq_kkt: empty problem");
  if (static_cast<int>(d.b.size()) != n || static_cast<int>(d.q.size()) != n ||
      static_cast<int>(d.m.size()) != n || static_cast<int>(d.r.size()) != n ||
      static_cast<int>(d.qx.size()) != n || static_cast<int>(d.qu.size()) != n ||
      static_cast<int>(d.regularization.size()) != n)
    throw std::invalid_argument("solve_lq_kkt: stage arrays differ in length");
  for (int i = 0; i < n; ++i) {
    check(d.a[i], nx, nx, "A");
    check(d.b[i], nx, nu, "B");
    check(d.q[i], nx, nx, "Q");
    check(d.m[i], nu, nx, "M");
    check(d.r[i], nu, nu, "R");
  }
  check(d.q_terminal, nx, nx, "Q_N");

  const int block = nu + nx;
  const int nprimal = n * block;
  const int dim = nprimal + n * nx;
  auto iu = [&](int i) { return i * block; };               // du_i
  auto ix = [&](int i) { return (i - 1) * block + nu; };    // dx_i, i >= 1
  auto il = [&](int i) { return nprimal + (i - 1) * nx; };  // lambda_i, i >= 1

  std::vector<Eigen::Triplet<double>> t;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(dim);
  auto add_block = [&](int r0, int c0, const Eigen::MatrixXd& m, bool sym) {
    for (int r = 0; r < m.rows(); ++r)
      for (int c = 0; c < m.cols(); ++c) {
        if (m(r, c) == 0.0) continue;
        t.emplace_back(r0 + r, c0 + c, m(r, c));
        if (sym) t.emplace_back(c0 + c, r0 + r, m(r, c));
      }
  };
  for (int i = 0; i < n; ++i) {
    Eigen::MatrixXd r = d.r[i];
    r.diagonal().array() += d.regularization[i];
    add_block(iu(i), iu(i), r, false);
    rhs.segment(iu(i), nu) = -d.qu[i];
    if (i >= 1) {
      add_block(ix(i), ix(i), d.q[i], false);
      add_block(iu(i), ix(i), d.m[i], true);  // M at (u, x) and M' at (x, u)
      rhs.segment(ix(i), nx) = -d.qx[i];
    }
    // Constraint i+1: A_i dx_i + B_i du_i - dx_{i+1} = 0 (rows il(i+1)), and its transpose.
    add_block(il(i + 1), iu(i), d.b[i], true);
    if (i >= 1) add_block(il(i + 1), ix(i), d.a[i], true);
    add_block(il(i + 1), ix(i + 1), -Eigen::MatrixXd::Identity(nx, nx), true);
  }
  add_block(ix(n), ix(n), d.q_terminal, false);
  rhs.segment(ix(n), nx) = -d.qx_terminal;

  Eigen::SparseMatrix<double> k(dim, dim);
  k.setFromTriplets(t.begin(), t.end());
  k.makeCompressed();

  KktSolution out;
  out.dimension = dim;
  out.nonzeros = k.nonZeros();
  Eigen::UmfPackLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(k);
  out.umfpack_status = lu.umfpackFactorizeReturncode();
  if (lu.info() != Eigen::Success) return out;
  const Eigen::VectorXd sol = lu.solve(rhs);
  if (lu.info() != Eigen::Success) return out;
  out.residual_norm = (k * sol - rhs).lpNorm<Eigen::Infinity>();
  out.ok = sol.allFinite();
  out.du.resize(n);
  out.dx.assign(n + 1, Eigen::VectorXd::Zero(nx));
  out.lambda.resize(n);
  for (int i = 0; i < n; ++i) {
    out.du[i] = sol.segment(iu(i), nu);
    out.dx[i + 1] = sol.segment(ix(i + 1), nx);
    out.lambda[i] = sol.segment(il(i + 1), nx);
  }
  return out;
}

}  // namespace updraft::sqp
