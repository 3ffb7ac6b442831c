#pragma once
// Scaling of a collocation NLP: the solver sees y = Sx z, Sg g(z) and sf J(z) instead of z, g and
// J (diagonal Sx, Sg > 0, sf > 0), so that a state of magnitude 1000 (an altitude in m) and one of
// magnitude 0.1 (an angle in rad) both move by O(1) in the solver's units. The optimum is the same
// point: z* = y* / Sx, the multipliers of J + lambda' g are lambda = Sg lambda_y / sf, and the
// derivatives the solver sees are exact (Jacobian Sg J Sx^-1, Hessian Sx^-1 H Sx^-1 of the
// Lagrangian sf J + lambda_y' Sg g). solve_scaled (updraft/solvers/nlp_scaling.hpp) solves the
// scaled view and returns the solution and multipliers in the problem's units.
//
// The automatic rule (ScalingMode::kAutomatic), per quantity q with bounds B (the finite values
// among its lower and upper bounds):
//   s_q = 2^(-round(log2 max_{b in B} |b|))       if B holds a nonzero value, else 1
// (the reciprocal of its largest finite bound magnitude, rounded to a power of two, so that the
// scaling and its inverse are exact in floating point). Per quantity:
//   state i        the path box and the initial box of state i (h(0) = 1000 m: 1/1024)
//   control c      the control box of channel c
//   parameter i    its box;   tf: [tf_lower, tf_upper]
//   defect rows    the scale of their state (a defect is in the state's units)
//   boundary row   its bounds bl, bu;   path row: its bounds cl, cu
//   control rows   the scale of their channel (the Bernstein value and rate rows and the periodic
//                  control rows are in the control's units)
//   objective      1 (the bounds say nothing about it; Ipopt's own gradient-based scaling still
//                  applies on top)
// ScalingMode::kNone makes every scale 1. In both modes the overrides below replace the scale of
// the quantities they name (a constraint override applies to the boundary or path rows of that
// name at every point; a state override also to its defect rows, a control override to its
// control rows).

#include <map>
#include <optional>
#include <string>

#include "updraft/core/ocp.hpp"

namespace updraft {

enum class ScalingMode { kAutomatic, kNone };

// Parses "auto" (or "automatic") and "none"; throws std::invalid_argument naming the text.
ScalingMode parse_scaling_mode(const std::string& text);
std::string to_string(ScalingMode mode);

struct ScalingOptions {
  // How the scales not overridden below are chosen. Default kNone: the automatic scaling is
  // opt-in (docs/collocation.md measures it: fewer iterations on most catalogue problems, but the
  // sparse SQP stalls on the scaled moon lander and Ipopt lands on another local optimum of S1).
  ScalingMode mode = ScalingMode::kNone;
  // Overrides by the OCP's names (OcpInfo): the factor s multiplies the quantity (s = 1e-3 turns
  // metres into kilometres). Every value finite and > 0; every name must exist in the OCP (the
  // collocation refuses unknown names when it is built).
  std::map<std::string, double> states;
  std::map<std::string, double> controls;
  std::map<std::string, double> parameters;
  std::map<std::string, double> constraints;  // boundary or path constraint names
  std::optional<double> tf;
  std::optional<double> objective;

  // Throws std::invalid_argument "ScalingOptions.<field>[<name>] must be finite and > 0, got v".
  void validate() const;
  // Throws std::invalid_argument naming the field and the name the OCP does not have.
  void validate_names(const OcpInfo& info) const;
};

// Sets one override from "KIND.NAME=VALUE" (KIND: state, control, parameter, constraint) or
// "tf=VALUE", "objective=VALUE"; throws std::invalid_argument naming the text on a bad kind, a
// missing name or value, or a value that is not a finite number > 0.
void parse_scaling_override(const std::string& text, ScalingOptions& options);

// The scales of an NLP: variables (size n), constraints (size m) and the objective, all > 0.
struct NlpScaling {
  Vector variables;
  Vector constraints;
  double objective = 1.0;
  // True when every factor is 1 (the scaled NLP is the problem itself).
  bool identity() const;
};

// The automatic scale of a quantity with these two bounds (either may be infinite), by the rule
// above: a power of two; `none` when neither bound is finite and nonzero.
double scale_from_bounds(double lower, double upper, double none = 1.0);

}  // namespace updraft
