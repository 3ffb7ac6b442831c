#pragma once
// The reference catalogue: optimal-control problems with a known optimum, built through the public
// OCP interface (AutoDiffOcp models), for conformance tests of the NLP backends.
//
// Every problem uses piecewise-constant controls with one segment per RK4 step, so the
// transcriptions (SingleShooting / MultipleShooting with `steps` steps) share one control grid.

#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/core/multiple_shooting.hpp"
#include "updraft/core/single_shooting.hpp"

namespace updraft::reference {

struct ReferenceProblem {
  std::string name;
  std::shared_ptr<const Ocp> ocp;
  ControlParameterization controls;
  int steps = 0;
  // Guess for SingleShooting(ocp, controls, steps): v = [free x0, theta, free p, tf if free].
  Vector single_shooting_guess;
  // Node-state guess for multiple shooting, (steps + 1) x nx; empty: simulate the SS guess.
  Matrix node_state_guess;
  // The optimum of the objective J (the OCP minimizes; maximizations are negated) and the
  // relative tolerance within which a solution counts as the optimum on this mesh.
  double reference_objective = 0.0;
  double relative_tolerance = 1e-4;
  std::string reference_kind;  // what the reference is: continuous optimum, exact discrete, ...
  // False when the reference is the optimum of the RK4-discretized problem on `steps` steps (then
  // another transcription, e.g. collocation, has no reference value to meet).
  bool reference_is_continuous = true;
  std::string source;          // published source of the reference value

  double relative_error(double objective) const {
    return std::abs(objective - reference_objective) / std::max(1.0, std::abs(reference_objective));
  }
  bool check(double objective) const { return relative_error(objective) <= relative_tolerance; }
};

// Model parts the catalogue shares (AutoDiffOcp's model interface, core/autodiff_ocp.hpp).

// The path constraints of a model without any (kNc = 0), which the interface asks for all the
// same.
struct NoPathConstraints {
  template <class T, class X, class U, class P, class C>
  void path_constraints(const T&, const X&, const U&, const P&, C&) const {}
};

// The double integrator x' = v, v' = u: states [x, v], control [u], no parameters.
struct DoubleIntegratorDynamics {
  template <class T>
  void dynamics(const T&, const Vec<T, 2>& x, const Vec<T, 1>& u, const Vec<T, 0>&,
                Vec<T, 2>& xdot) const {
    xdot(0) = x(1);
    xdot(1) = u(0);
  }
};

// Piecewise-constant channels with `steps` segments each.
inline ControlParameterization piecewise_constant_controls(const OcpInfo& info, int steps) {
  std::vector<ControlChannelSpec> channels(
      info.control_bounds.size(),
      ControlChannelSpec{ControlKind::kPiecewiseConstant, steps, false});
  return ControlParameterization(channels, info.control_bounds, info.control_rate_bounds);
}

// The OcpInfo of a catalogue problem with these names: the state and control bounds, the controls'
// rate bounds, the parameter bounds (no parameters), the boundary and path bounds (no rows)
// unbounded and sized by the names, tf 1; the problem then sets what it constrains.
inline OcpInfo reference_info(std::string name, std::vector<std::string> state_names,
                              std::vector<std::string> control_names) {
  OcpInfo info;
  info.name = std::move(name);
  info.state_names = std::move(state_names);
  info.control_names = std::move(control_names);
  const int nx = static_cast<int>(info.state_names.size());
  const int nu = static_cast<int>(info.control_names.size());
  info.state_bounds = Bounds::unbounded(nx);
  info.control_bounds = Bounds::unbounded(nu);
  info.control_rate_bounds = Bounds::unbounded(nu);
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = Bounds::unbounded(0);
  info.path_bounds = Bounds::unbounded(0);
  return info;
}

// The catalogue entry of `model` under `info` (named info.name) on `steps` RK4 steps, with
// piecewise-constant controls; its guesses and reference are the problem's to set.
template <class Model>
ReferenceProblem reference_problem(Model model, const OcpInfo& info, int steps) {
  ReferenceProblem p;
  p.name = info.name;
  p.ocp = std::make_shared<AutoDiffOcp<Model>>(std::move(model), info);
  p.controls = piecewise_constant_controls(info, steps);
  p.steps = steps;
  return p;
}

// The multiple-shooting guess z: node states from node_state_guess (or the simulated SS guess),
// control parameters, p and tf from the single-shooting guess.
inline Vector multiple_shooting_guess(const MultipleShooting& ms, const ReferenceProblem& p) {
  SingleShooting ss(p.ocp, p.controls, p.steps);
  Vector z = ms.from_single_shooting(ss, p.single_shooting_guess);
  if (p.node_state_guess.size() > 0) {
    const int nx = p.ocp->dimensions().nx;
    for (int k = 0; k <= p.steps; ++k)
      z.segment(ms.state_index(k), nx) = p.node_state_guess.row(k).transpose();
  }
  return z;
}

// Node states interpolated linearly from `start` to `end` (steps + 1 rows).
inline Matrix linear_node_states(const Vector& start, const Vector& end, int steps) {
  Matrix x(steps + 1, start.size());
  for (int k = 0; k <= steps; ++k) {
    const double s = static_cast<double>(k) / steps;
    x.row(k) = ((1.0 - s) * start + s * end).transpose();
  }
  return x;
}

}  // namespace updraft::reference
