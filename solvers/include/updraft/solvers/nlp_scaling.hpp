#pragma once
// A diagonally scaled view of an NlpProblem, and the solve through it.
//
// With the scales Sx (variables), Sg (constraints) and sf (objective) of an NlpScaling
// (updraft/core/collocation_scaling.hpp), the view has the variables y = Sx x and
//   minimize sf f(y / Sx)   subject to   Sg cl <= Sg g(y / Sx) <= Sg cu,   Sx xl <= y <= Sx xu
// with exact derivatives: gradient sf Sx^-1 grad f, Jacobian entries Sg_i J_ij / Sx_j, and the
// Hessian of its Lagrangian sigma sf f + lambda_y' Sg g, entries H_ij / (Sx_i Sx_j) of the
// problem's Hessian at sigma sf and Sg lambda_y. Same structures as the problem's.
//
// Usage (any NlpSolver, unchanged):
//   SolverResult r = updraft::solve_scaled(*solver, nlp, collocation.scaling(), z0);
//   // r.solution, r.objective, r.constraint_multipliers: in nlp's units

#include <vector>

#include "updraft/core/collocation_scaling.hpp"
#include "updraft/solvers/nlp.hpp"

namespace updraft {

// The problem must outlive the view; one thread at a time (mutable buffers).
class ScaledNlp : public NlpProblem {
 public:
  // Precondition: scaling sizes n and m, every factor finite and > 0 (std::invalid_argument).
  ScaledNlp(const NlpProblem& problem, const NlpScaling& scaling);

  // y = Sx x and back.
  Vector scale_point(const ConstVectorRef& x) const;
  Vector unscale_point(const ConstVectorRef& y) const;
  // The problem's multipliers (of f + lambda' g) from the view's: lambda = Sg lambda_y / sf.
  Vector unscale_multipliers(const ConstVectorRef& lambda_y) const;

  int num_variables() const override { return p_.num_variables(); }
  int num_constraints() const override { return p_.num_constraints(); }
  const Bounds& variable_bounds() const override { return variable_bounds_; }
  const Bounds& constraint_bounds() const override { return constraint_bounds_; }
  double objective(const ConstVectorRef& y) const override;
  double objective_gradient(const ConstVectorRef& y, VectorRef gradient) const override;
  void constraints(const ConstVectorRef& y, VectorRef g) const override;
  const std::vector<int>& jacobian_rows() const override { return p_.jacobian_rows(); }
  const std::vector<int>& jacobian_cols() const override { return p_.jacobian_cols(); }
  void jacobian_values(const ConstVectorRef& y, VectorRef values) const override;
  bool has_hessian() const override { return p_.has_hessian(); }
  const std::vector<int>& hessian_rows() const override { return p_.hessian_rows(); }
  const std::vector<int>& hessian_cols() const override { return p_.hessian_cols(); }
  void hessian_values(const ConstVectorRef& y, double sigma, const ConstVectorRef& lambda,
                      VectorRef values) const override;
  void jacobian_and_hessian_values(const ConstVectorRef& y, double sigma,
                                   const ConstVectorRef& lambda, VectorRef jacobian,
                                   VectorRef hessian) const override;
  std::string variable_name(int i) const override { return p_.variable_name(i); }
  std::string constraint_name(int i) const override { return p_.constraint_name(i); }

 private:
  const Vector& unscaled(const ConstVectorRef& y) const;
  const Vector& problem_lambda(const ConstVectorRef& lambda) const;

  const NlpProblem& p_;
  NlpScaling s_;
  Bounds variable_bounds_, constraint_bounds_;
  Vector jacobian_factor_, hessian_factor_;  // per structure entry
  mutable Vector x_, lambda_;
};

// Solves `problem` from `guess` through its scaled view (directly when scaling.identity()), and
// returns the result in the problem's units: the solution (projected onto the problem's variable
// bounds, so a fixed variable keeps its exact value), the objective and constraint violation
// recomputed there, the constraint multipliers of f + lambda' g. The feasibility verdict of
// NlpSolver::solve is applied again in the problem's units (a point the scaled view accepts but
// whose scaled_constraint_violation exceeds CommonOptions::feasibility_tolerance is kInfeasible).
// The iteration history stays in the view's units.
SolverResult solve_scaled(const NlpSolver& solver, const NlpProblem& problem,
                          const NlpScaling& scaling, const Vector& guess);

}  // namespace updraft
