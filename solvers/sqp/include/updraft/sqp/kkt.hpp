#pragma once
// The cross-check of the Riccati recursion: the same QP1 (riccati.hpp) assembled as one sparse
// KKT system and solved by SuiteSparse UMFPACK (through Eigen's UmfPackSupport).
//
// Unknowns w = [du_0, dx_1, du_1, dx_2, ..., du_{N-1}, dx_N] (dx_0 = 0) and multipliers
// lambda_1 .. lambda_N of the constraints A_i dx_i + B_i du_i - dx_{i+1} = 0:
//     [ H  C' ] [ w      ]   [ -g ]
//     [ C  0  ] [ lambda ] = [  0 ]
// H holds R_i (with the recorded regularization added to its diagonal), M_i, Q_i and Q_N; g the
// linear terms. Not for use inside solver loops: it allocates.

#include <Eigen/Core>
#include <vector>

#include "updraft/sqp/riccati.hpp"

namespace updraft::sqp {

// QP1 with run-time sizes.
struct LqProblemData {
  int nx = 0, nu = 0;
  std::vector<Eigen::MatrixXd> a, b, q, m, r;  // N each (q_0 unused: dx_0 = 0)
  std::vector<Eigen::VectorXd> qx, qu;          // N each
  std::vector<double> regularization;           // N, added to R_i's diagonal
  Eigen::MatrixXd q_terminal;
  Eigen::VectorXd qx_terminal;
  int horizon() const { return static_cast<int>(a.size()); }
};

struct KktSolution {
  std::vector<Eigen::VectorXd> du;      // N
  std::vector<Eigen::VectorXd> dx;      // N + 1 (dx_0 = 0)
  std::vector<Eigen::VectorXd> lambda;  // N: lambda_1 .. lambda_N
  double residual_norm = 0.0;           // ||K sol - rhs||_inf
  int dimension = 0;
  long nonzeros = 0;
  int umfpack_status = 0;  // UMFPACK's factorization status (0 = UMFPACK_OK)
  bool ok = false;  // factorization and solve succeeded
};

// Throws std::invalid_argument on inconsistent sizes.
KktSolution solve_lq_kkt(const LqProblemData& data);

// The QP of a Riccati sweep's stages (after the sweep: with its eq-123 and PD modifications).
template <int Nx, int Nu>
LqProblemData to_lq_problem_data(const std::vector<LqStage<Nx, Nu>>& stages,
                                 const LqTerminal<Nx, Nu>& terminal) {
  LqProblemData d;
  d.nx = Nx;
  d.nu = Nu;
  for (const auto& stage : stages) {
    const LqStage<Nx, Nu> s = solved_qp_stage(stage);  // the QP the recursion solved
    d.a.emplace_back(s.a);
    d.b.emplace_back(s.b);
    d.q.emplace_back(s.q);
    d.m.emplace_back(s.m);
    d.r.emplace_back(s.r);
    d.qx.emplace_back(s.qx);
    d.qu.emplace_back(s.qu);
    d.regularization.push_back(0.0);  // folded into s.r by solved_qp_stage
  }
  d.q_terminal = terminal.q;
  d.qx_terminal = terminal.qx;
  return d;
}

}  // namespace updraft::sqp
