#include "updraft/solvers/nlp_scaling.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "solve_entry.hpp"
#include "updraft/solvers/problem.hpp"

namespace updraft {

namespace {

void check_scales(const char* what, const Vector& s, int size) {
  if (s.size() != size) {
    throw std::invalid_argument(std::string("ScaledNlp: ") + what + " scales have size " +
                                std::to_string(s.size()) + ", the problem " + std::to_string(size));
  }
  for (int i = 0; i < size; ++i)
    if (!(std::isfinite(s(i)) && s(i) > 0.0)) {
      std::ostringstream os;
      os << "ScaledNlp: " << what << " scale " << i << " must be finite and > 0, got " << s(i);
      throw std::invalid_argument(os.str());
    }
}

}  // namespace

ScaledNlp::ScaledNlp(const NlpProblem& problem, const NlpScaling& scaling)
    : p_(problem), s_(scaling) {
  const int n = p_.num_variables(), m = p_.num_constraints();
  check_scales("variable", s_.variables, n);
  check_scales("constraint", s_.constraints, m);
  if (!(std::isfinite(s_.objective) && s_.objective > 0.0))
    throw std::invalid_argument("ScaledNlp: the objective scale must be finite and > 0");
  variable_bounds_ = {p_.variable_bounds().lower.cwiseProduct(s_.variables),
                      p_.variable_bounds().upper.cwiseProduct(s_.variables)};
  constraint_bounds_ = {p_.constraint_bounds().lower.cwiseProduct(s_.constraints),
                        p_.constraint_bounds().upper.cwiseProduct(s_.constraints)};
  const std::vector<int>& jr = p_.jacobian_rows();
  const std::vector<int>& jc = p_.jacobian_cols();
  jacobian_factor_.resize(static_cast<int>(jr.size()));
  for (std::size_t k = 0; k < jr.size(); ++k)
    jacobian_factor_(k) = s_.constraints(jr[k]) / s_.variables(jc[k]);
  if (p_.has_hessian()) {
    const std::vector<int>& hr = p_.hessian_rows();
    const std::vector<int>& hc = p_.hessian_cols();
    hessian_factor_.resize(static_cast<int>(hr.size()));
    for (std::size_t k = 0; k < hr.size(); ++k)
      hessian_factor_(k) = 1.0 / (s_.variables(hr[k]) * s_.variables(hc[k]));
  }
  x_.resize(n);
  lambda_.resize(m);
}

Vector ScaledNlp::scale_point(const ConstVectorRef& x) const {
  return x.cwiseProduct(s_.variables);
}

Vector ScaledNlp::unscale_point(const ConstVectorRef& y) const {
  return y.cwiseQuotient(s_.variables);
}

Vector ScaledNlp::unscale_multipliers(const ConstVectorRef& lambda_y) const {
  return lambda_y.cwiseProduct(s_.constraints) / s_.objective;
}

const Vector& ScaledNlp::unscaled(const ConstVectorRef& y) const {
  x_ = y.cwiseQuotient(s_.variables);
  return x_;
}

const Vector& ScaledNlp::problem_lambda(const ConstVectorRef& lambda) const {
  lambda_ = lambda.cwiseProduct(s_.constraints);
  return lambda_;
}

double ScaledNlp::objective(const ConstVectorRef& y) const {
  return s_.objective * p_.objective(unscaled(y));
}

double ScaledNlp::objective_gradient(const ConstVectorRef& y, VectorRef gradient) const {
  const double f = p_.objective_gradient(unscaled(y), gradient);
  gradient.array() *= s_.objective / s_.variables.array();
  return s_.objective * f;
}

void ScaledNlp::constraints(const ConstVectorRef& y, VectorRef g) const {
  p_.constraints(unscaled(y), g);
  g.array() *= s_.constraints.array();
}

void ScaledNlp::jacobian_values(const ConstVectorRef& y, VectorRef values) const {
  p_.jacobian_values(unscaled(y), values);
  values.array() *= jacobian_factor_.array();
}

void ScaledNlp::hessian_values(const ConstVectorRef& y, double sigma, const ConstVectorRef& lambda,
                               VectorRef values) const {
  p_.hessian_values(unscaled(y), sigma * s_.objective, problem_lambda(lambda), values);
  values.array() *= hessian_factor_.array();
}

void ScaledNlp::jacobian_and_hessian_values(const ConstVectorRef& y, double sigma,
                                            const ConstVectorRef& lambda, VectorRef jacobian,
                                            VectorRef hessian) const {
  p_.jacobian_and_hessian_values(unscaled(y), sigma * s_.objective, problem_lambda(lambda),
                                 jacobian, hessian);
  jacobian.array() *= jacobian_factor_.array();
  hessian.array() *= hessian_factor_.array();
}

SolverResult solve_scaled(const NlpSolver& solver, const NlpProblem& problem,
                          const NlpScaling& scaling, const Vector& guess) {
  if (scaling.identity()) return solver.solve(problem, guess);
  const ScaledNlp scaled(problem, scaling);
  SolverResult r = solver.solve(scaled, scaled.scale_point(guess));
  if (r.solution.size() != problem.num_variables()) return r;
  r.solution = project_onto_bounds(problem.variable_bounds(), scaled.unscale_point(r.solution));
  if (r.constraint_multipliers.size() == problem.num_constraints())
    r.constraint_multipliers = scaled.unscale_multipliers(r.constraint_multipliers);
  // The objective, the violation and the verdict in the problem's units.
  internal::evaluate_and_judge(problem, solver.feasibility_tolerance(), "the unscaled solution",
                               "not feasible in the problem's units", r);
  return r;
}

}  // namespace updraft
