#pragma once
// Box-constrained nonlinear programs: the generic interface every updraft solver consumes.
//
//   minimize    J(v)            v in R^n
//   subject to  lower <= v <= upper   (component-wise; -inf / +inf mark a free side)
//
// A BoxProblem is what an OCP transcription (or any other model) hands to a solver. Solvers only
// evaluate J (and, if available, its exact gradient) at points inside the bounds.

#include <functional>
#include <string>

#include "updraft/core/ocp.hpp"

namespace updraft {

// Abstract box-constrained problem.
//
// THREAD SAFETY: value() and value_and_gradient() are called concurrently from several threads
// (PSO evaluates its particles in parallel). Implementations must therefore be safe to call at the
// same time on the same object, e.g. by keeping no mutable state, by allocating their scratch
// space per call, or by using per-thread workspaces (thread_local or a pool guarded by a mutex).
// All other methods are called from the solving thread only but must not change between calls.
//
// Evaluation may throw; solvers catch the exception and return SolverStatus::kEvaluationError.
// A non-finite value is not an error: solvers treat it as "worse than any finite value" (PSO) or
// as a failed trial step (line searches).
class BoxProblem {
 public:
  virtual ~BoxProblem() = default;

  // Number of decision variables n (>= 1).
  virtual int num_variables() const = 0;
  // Bounds of size n with lower <= upper; must stay the same object/values during a solve.
  virtual const Bounds& bounds() const = 0;
  // J(v). Precondition: v.size() == n and v is inside the bounds.
  virtual double value(const ConstVectorRef& v) const = 0;
  // J(v) and its exact gradient g = dJ/dv (g.size() == n). Only called if has_gradient() is true.
  // The default implementation throws std::logic_error.
  virtual double value_and_gradient(const ConstVectorRef& v, VectorRef g) const;
  // True if value_and_gradient() is implemented. Gradient-based solvers (DS, hybrid) require it;
  // wrap a value-only problem in NumericDiffProblem to use them.
  virtual bool has_gradient() const { return false; }
  // Human-readable name of variable i (0 <= i < n), used in reports. Default: "v[i]".
  virtual std::string variable_name(int i) const;
};

// A BoxProblem assembled from callables; handy for tests and small scripts. The callables must be
// thread-safe (see BoxProblem).
class FunctionProblem : public BoxProblem {
 public:
  using ValueFunction = std::function<double(const ConstVectorRef& v)>;
  using GradientFunction = std::function<double(const ConstVectorRef& v, VectorRef g)>;

  // `value_and_gradient` may be empty: has_gradient() is then false.
  FunctionProblem(Bounds bounds, ValueFunction value, GradientFunction value_and_gradient = {});

  int num_variables() const override { return bounds_.size(); }
  const Bounds& bounds() const override { return bounds_; }
  double value(const ConstVectorRef& v) const override { return value_(v); }
  double value_and_gradient(const ConstVectorRef& v, VectorRef g) const override;
  bool has_gradient() const override { return static_cast<bool>(value_and_gradient_); }

 private:
  Bounds bounds_;
  ValueFunction value_;
  GradientFunction value_and_gradient_;
};

// Adds a finite-difference gradient to a value-only problem (or replaces an existing one).
// Central differences with step h_i = relative_step * max(1, |v_i|); one-sided (forward or
// backward) where the central stencil would leave the bounds. Costs 2n (or n + 1 one-sided) value
// evaluations per gradient. The wrapped problem must outlive this object.
class NumericDiffProblem : public BoxProblem {
 public:
  explicit NumericDiffProblem(const BoxProblem& inner, double relative_step = 1e-6);

  int num_variables() const override { return inner_.num_variables(); }
  const Bounds& bounds() const override { return inner_.bounds(); }
  double value(const ConstVectorRef& v) const override { return inner_.value(v); }
  double value_and_gradient(const ConstVectorRef& v, VectorRef g) const override;
  bool has_gradient() const override { return true; }
  std::string variable_name(int i) const override { return inner_.variable_name(i); }

 private:
  const BoxProblem& inner_;
  double relative_step_;
};

// Component-wise projection of v onto the box [lower, upper] (eq 84).
Vector project_onto_bounds(const Bounds& bounds, const ConstVectorRef& v);

}  // namespace updraft
