// A scenario as an Ocp with its control parameterization and initial guess (build_problem).

#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/closed_cycle.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft {

ScenarioProblem build_problem(const Scenario& s) {
  ClosedCycleModel model;
  model.glider = s.glider;
  model.wind = s.wind;
  OcpInfo info;
  info.name = s.id;
  info.state_names = glider_state_names();
  info.control_names = glider_control_names();
  info.boundary_names = {"x(tf) - x(0)", "y(tf) - y(0)", "V(tf) - V(0)", "gamma(tf) - gamma(0)",
                         "psi(tf) - psi(0) - dpsi"};
  info.state_bounds = Bounds::unbounded(6);
  info.state_bounds.lower(kV) = s.airspeed_min_mps;
  info.state_bounds.upper(kV) = s.airspeed_max_mps;
  info.control_bounds = s.control_bounds;
  info.control_rate_bounds = s.control_rate_bounds;
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = Bounds::fixed(Vector::Zero(5));
  info.path_bounds = Bounds::unbounded(0);

  ScenarioProblem out;
  Vector x0;
  Vector theta;
  double tf = 0.0;
  if (s.kind == ScenarioKind::kClosedCycle) {
    const ClosedCycleSpec& cc = s.closed_cycle;
    model.heading_change_rad = cc.heading_change_rad;
    model.objective = cc.objective;
    info.initial_state_bounds = cc.initial_state_bounds;
    info.tf_lower = cc.tf_min_s;
    info.tf_upper = cc.tf_max_s;
    out.controls = ControlParameterization(cc.channels, s.control_bounds, s.control_rate_bounds);
    out.steps = cc.steps;
    x0 = cc.guess_x0;
    theta = cc.guess_theta;
    tf = cc.guess_tf_s;
  } else {
    const RecedingHorizonSpec& rh = s.receding_horizon;
    model.heading_change_rad = 0.0;
    info.name += " (one horizon)";
    info.initial_state_bounds = Bounds::fixed(rh.start_state);
    info.tf_lower = info.tf_upper = rh.horizon_s;
    const ControlChannelSpec pc{ControlKind::kPiecewiseConstant, rh.steps, false};
    out.controls = ControlParameterization({pc, pc}, s.control_bounds, s.control_rate_bounds);
    out.steps = rh.steps;
    x0 = rh.start_state;
    theta = out.controls.constant(rh.guess_controls);
    tf = rh.horizon_s;
  }
  auto ocp = std::make_shared<ClosedCycleOcp>(model, std::move(info));
  out.ocp = ocp;
  const SingleShooting ss(out.ocp, out.controls, out.steps);
  out.guess = ss.layout().pack(x0, theta, Vector(), tf);
  return out;
}

}  // namespace updraft
