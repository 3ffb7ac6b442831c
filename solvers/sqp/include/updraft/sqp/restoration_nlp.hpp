#pragma once
// The feasibility restoration problem of an NLP (Waechter & Biegler 2006, section 3.3), which the
// sparse SQP (sparse_sqp.hpp) solves when its line search fails. For min f(x) s.t. cl <= g(x) <=
// cu, xl <= x <= xu and a reference point x_R:
//   min  rho sum(p + q) + zeta / 2 sum_i d_i^2 (x_i - x_R,i)^2,   d_i = min(1, 1 / |x_R,i|),
//   s.t. cl <= g(x) - p + q <= cu,  xl <= x <= xu,  p, q >= 0,
// in the variables (x, p, q) (n + 2m of them). At a solution with p = q = 0, x is feasible; with
// p + q > 0 it is a stationary point of the l1 infeasibility (near x_R). Its Hessian of the
// Lagrangian is the original constraints' part (f's is not used) plus the proximity diagonal.
// The wrapped problem must outlive this one and provide its Hessian.

#include "updraft/solvers/nlp.hpp"

namespace updraft::sqp {

class RestorationNlp : public NlpProblem {
 public:
  // Preconditions: x_ref.size() == problem.num_variables(), zeta >= 0, rho > 0.
  RestorationNlp(const NlpProblem& problem, const Vector& x_ref, double zeta, double rho);

  int num_variables() const override { return n_ + 2 * m_; }
  int num_constraints() const override { return m_; }
  const Bounds& variable_bounds() const override { return bounds_; }
  const Bounds& constraint_bounds() const override { return p_.constraint_bounds(); }
  double objective(const ConstVectorRef& v) const override;
  double objective_gradient(const ConstVectorRef& v, VectorRef gradient) const override;
  void constraints(const ConstVectorRef& v, VectorRef g) const override;
  const std::vector<int>& jacobian_rows() const override { return jr_; }
  const std::vector<int>& jacobian_cols() const override { return jc_; }
  void jacobian_values(const ConstVectorRef& v, VectorRef values) const override;
  bool has_hessian() const override { return true; }
  const std::vector<int>& hessian_rows() const override { return hr_; }
  const std::vector<int>& hessian_cols() const override { return hc_; }
  void hessian_values(const ConstVectorRef& v, double sigma, const ConstVectorRef& lambda,
                      VectorRef values) const override;

 private:
  const NlpProblem& p_;
  int n_, m_;
  double rho_;
  Vector x_ref_, weight_;  // weight_i = zeta d_i^2
  Bounds bounds_;
  std::vector<int> jr_, jc_, hr_, hc_;
};

}  // namespace updraft::sqp
