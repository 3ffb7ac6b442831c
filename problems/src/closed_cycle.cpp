#include "updraft/problems/closed_cycle.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "updraft/core/single_shooting.hpp"

namespace updraft {

void CycleTolerances::validate() const {
  auto check = [](double v, const char* field) {
    if (!(std::isfinite(v) && v > 0.0)) {
      std::ostringstream os;
      os << "CycleTolerances." << field << " must be finite and > 0, got " << v;
      throw std::invalid_argument(os.str());
    }
  };
  check(position_m, "position_m");
  check(airspeed_mps, "airspeed_mps");
  check(angle_rad, "angle_rad");
}

std::string CycleAnalysis::summary() const {
  std::ostringstream os;
  os.precision(4);
  os << "gain " << altitude_gain_m << " m in " << tf_s << " s, closure [x " << closure[0]
     << " m, y " << closure[1] << " m, V " << closure[2] << " m/s, gamma " << closure[3]
     << " rad, psi " << closure[4] << " rad], V " << min_airspeed_mps << ".." << max_airspeed_mps
     << " m/s, " << (feasible ? "feasible" : "INFEASIBLE (" + violation + ")");
  return os.str();
}

ClosedCycleModel with_wind_smoothing(ClosedCycleModel model, double smoothing_m) {
  std::vector<WindComponent> components = model.wind.components();
  for (WindComponent& c : components) {
    std::visit(
        [&](auto& m) {
          if constexpr (requires { m.smoothing_m; }) m.smoothing_m = smoothing_m;
        },
        c);
  }
  model.wind = WindField(std::move(components));
  return model;
}

std::shared_ptr<const ClosedCycleOcp> with_wind_smoothing(const ClosedCycleOcp& ocp,
                                                          double smoothing_m) {
  return std::make_shared<ClosedCycleOcp>(with_wind_smoothing(ocp.model(), smoothing_m),
                                          ocp.info());
}

double wind_smoothing(const ClosedCycleModel& model) {
  double w = 0.0;
  for (const WindComponent& c : model.wind.components()) {
    std::visit(
        [&](const auto& m) {
          if constexpr (requires { m.smoothing_m; }) w = std::max(w, m.smoothing_m);
        },
        c);
  }
  return w;
}

CycleAnalysis analyze_cycle(const ClosedCycleOcp& ocp, const ControlParameterization& controls,
                            int steps, const ConstVectorRef& v, const CycleTolerances& tolerances) {
  tolerances.validate();
  std::shared_ptr<const ClosedCycleOcp> exact;
  if (wind_smoothing(ocp.model()) > 0.0) {
    exact = with_wind_smoothing(ocp, 0.0);
  } else {
    exact = std::shared_ptr<const ClosedCycleOcp>(&ocp, [](const ClosedCycleOcp*) {});
  }
  const SingleShooting shooting(exact, controls, steps);
  if (v.size() != shooting.num_variables()) {
    throw std::invalid_argument("analyze_cycle: decision vector has size " +
                                std::to_string(v.size()) + ", expected " +
                                std::to_string(shooting.num_variables()));
  }
  const Trajectory tr = shooting.simulate(v);
  const ClosedCycleModel& m = exact->model();
  const int n = steps;
  CycleAnalysis a;
  a.tf_s = tr.tf;
  a.altitude_gain_m = tr.x(n, kH) - tr.x(0, kH);
  a.climb_rate_mps = a.altitude_gain_m / a.tf_s;
  a.closure[0] = tr.x(n, kX) - tr.x(0, kX);
  a.closure[1] = tr.x(n, kY) - tr.x(0, kY);
  a.closure[2] = tr.x(n, kV) - tr.x(0, kV);
  a.closure[3] = tr.x(n, kGamma) - tr.x(0, kGamma);
  a.closure[4] = tr.x(n, kPsi) - tr.x(0, kPsi) - m.heading_change_rad;
  a.min_airspeed_mps = tr.x.col(kV).minCoeff();
  a.max_airspeed_mps = tr.x.col(kV).maxCoeff();
  a.airspeed_lower_mps = ocp.info().state_bounds.lower(kV);
  a.airspeed_upper_mps = ocp.info().state_bounds.upper(kV);

  static const char* kNames[5] = {"dx", "dy", "dV", "dgamma", "dpsi"};
  static const char* kUnits[5] = {"m", "m", "m/s", "rad", "rad"};
  std::ostringstream why;
  why.precision(4);
  for (int i = 0; i < 5; ++i) {
    const double ratio = std::abs(a.closure[i]) / tolerances.of(i);
    a.max_closure_ratio = std::max(a.max_closure_ratio, ratio);
    if (!(ratio <= 1.0) && why.tellp() == 0) {
      why << "|" << kNames[i] << "| = " << std::abs(a.closure[i]) << " " << kUnits[i] << " > "
          << tolerances.of(i) << " " << kUnits[i];
    }
  }
  if (why.tellp() == 0 && !(a.min_airspeed_mps >= a.airspeed_lower_mps)) {
    why << "min V = " << a.min_airspeed_mps << " m/s < " << a.airspeed_lower_mps << " m/s";
  }
  if (why.tellp() == 0 && !(a.max_airspeed_mps <= a.airspeed_upper_mps)) {
    why << "max V = " << a.max_airspeed_mps << " m/s > " << a.airspeed_upper_mps << " m/s";
  }
  a.violation = why.str();
  a.feasible = a.violation.empty() && std::isfinite(a.altitude_gain_m);
  if (!a.feasible && a.violation.empty()) a.violation = "non-finite trajectory";
  return a;
}

double cycle_objective(const ClosedCycleOcp& ocp, const CycleAnalysis& cycle) {
  return ocp.model().objective == CycleObjective::kClimbRate ? -cycle.climb_rate_mps
                                                             : -cycle.altitude_gain_m;
}

}  // namespace updraft
