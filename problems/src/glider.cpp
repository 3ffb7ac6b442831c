#include "updraft/problems/glider.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace updraft {

void GliderParameters::validate() const {
  auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || !(v > 0.0)) {
      std::ostringstream os;
      os << "GliderParameters." << name << " must be finite and > 0, got " << v;
      throw std::invalid_argument(os.str());
    }
  };
  positive(mass_kg, "mass_kg");
  positive(wing_area_m2, "wing_area_m2");
  positive(cd0, "cd0");
  positive(lift_to_drag_max, "lift_to_drag_max");
  positive(air_density_kgpm3, "air_density_kgpm3");
  positive(gravity_mps2, "gravity_mps2");
}

GliderEnergy glider_energy(const GliderParameters& g, const WindField& wind, double t,
                           const Eigen::Matrix<double, 6, 1>& x,
                           const Eigen::Matrix<double, 2, 1>& u) {
  const double V = x(kV);
  const double cg = std::cos(x(kGamma)), sg = std::sin(x(kGamma));
  const Eigen::Vector3d e(cg * std::cos(x(kPsi)), cg * std::sin(x(kPsi)), sg);
  const WindSample<double> w = wind.evaluate<double>(x.head<3>(), t);
  const Eigen::Vector3d rdot = V * e + w.velocity;
  const Eigen::Vector3d wdot = w.jacobian * rdot + w.time_derivative;
  const double drag = 0.5 * g.air_density_kgpm3 * V * V * g.wing_area_m2 *
                      (g.cd0 + g.induced_drag_factor() * u(kCL) * u(kCL));
  GliderEnergy out;
  out.energy = g.gravity_mps2 * x(kH) + 0.5 * V * V;
  out.rate_by_identity =
      -drag * V / g.mass_kg + g.gravity_mps2 * w.velocity(2) - V * wdot.dot(e);
  return out;
}

const std::vector<std::string>& glider_state_names() {
  static const std::vector<std::string> names{"x", "y", "h", "V", "gamma", "psi"};
  return names;
}

const std::vector<std::string>& glider_control_names() {
  static const std::vector<std::string> names{"phi", "CL"};
  return names;
}

}  // namespace updraft
