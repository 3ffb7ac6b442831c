#pragma once
// The linear algebra of the sparse SQP (sparse_sqp.hpp), private to solvers/sqp: the KKT matrix of
// its barrier problem with a structure fixed for the whole solve, CHOLMOD's LDL' of it (the
// inertia from D's signs) and UMFPACK's LU of the same matrix as the fallback for inaccurate LDL'
// solves. SuiteSparse stays inside sparse_kkt.cpp.

#include <Eigen/SparseCore>
#include <memory>
#include <vector>

#include "updraft/solvers/nlp.hpp"

namespace updraft::sqp::internal {

// The KKT matrix of the barrier problem with its fixed structure, and the position of every
// source entry (Hessian and Jacobian triplets, diagonals, slack columns) in its CSC values.
class KktMatrix {
 public:
  KktMatrix(const NlpProblem& p, int n, const std::vector<int>& slack_row,
            const std::vector<bool>& fixed);

  // hessian: the problem's Hessian values (or nullptr for none); jacobian: the scaled Jacobian
  // values; slack_value: the slack columns' entries (-row scale); diagonal: added to the primal
  // diagonal (fixed variables get 1); dc: subtracted on the constraint diagonal.
  void assemble(const Vector* hessian, const Vector& jacobian, const Vector& slack_value,
                const Vector& diagonal, const std::vector<bool>& fixed, double dc);

  const Eigen::SparseMatrix<double>& matrix() const { return matrix_; }

 private:
  int position(int row, int col) const;

  int nw_, m_;
  Eigen::SparseMatrix<double> matrix_;
  std::vector<int> hess_lower_, hess_upper_, diagonal_, jac_, jac_t_, slack_, slack_t_;
};

// CHOLMOD's simplicial LDL' of the symmetric KKT matrix (its lower triangle is read): AMD
// ordering once, then numeric factorizations without pivoting. D's signs give the inertia
// (Sylvester); a zero or non-finite pivot is reported as a failed factorization.
class LdlFactor {
 public:
  LdlFactor();
  ~LdlFactor();
  LdlFactor(const LdlFactor&) = delete;
  LdlFactor& operator=(const LdlFactor&) = delete;

  // The AMD ordering of `a` and the symbolic factor of P a P'; false if CHOLMOD fails.
  bool analyze(const Eigen::SparseMatrix<double>& a);
  // False on a zero or non-finite pivot (a singular matrix).
  bool factorize(const Eigen::SparseMatrix<double>& a);
  int negative_pivots() const;
  // False if CHOLMOD fails or the solution is not finite.
  bool solve(const Vector& rhs, Vector& out);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

// UMFPACK LU (with pivoting) of the same KKT matrix, for the steps whose LDL' solve is not
// accurate (small pivots): the symbolic analysis on first use, numeric factorizations after.
class LuFactor {
 public:
  LuFactor();
  ~LuFactor();
  LuFactor(const LuFactor&) = delete;
  LuFactor& operator=(const LuFactor&) = delete;

  // Factorizes `a`, which must stay alive and unchanged for the solves that follow.
  bool factorize(const Eigen::SparseMatrix<double>& a);
  bool solve(const Vector& rhs, Vector& out);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace updraft::sqp::internal
