#include "updraft/core/ocp.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace updraft {

Bounds Bounds::unbounded(int n) {
  const double inf = std::numeric_limits<double>::infinity();
  return Bounds{Vector::Constant(n, -inf), Vector::Constant(n, inf)};
}

Bounds Bounds::fixed(const Vector& value) { return Bounds{value, value}; }

bool Bounds::consistent() const {
  if (lower.size() != upper.size()) return false;
  for (int i = 0; i < lower.size(); ++i) {
    if (std::isnan(lower(i)) || std::isnan(upper(i)) || lower(i) > upper(i)) return false;
  }
  return true;
}

namespace {
void check_bounds(const Bounds& b, int n, const std::string& field,
                  const std::vector<std::string>& names) {
  if (b.lower.size() != n || b.upper.size() != n) {
    std::ostringstream os;
    os << "OcpInfo." << field << " must have size " << n << ", got " << b.lower.size() << "/"
       << b.upper.size();
    throw std::invalid_argument(os.str());
  }
  for (int i = 0; i < n; ++i) {
    if (std::isnan(b.lower(i)) || std::isnan(b.upper(i)) || b.lower(i) > b.upper(i)) {
      std::ostringstream os;
      os << "OcpInfo." << field << "[" << i;
      if (i < static_cast<int>(names.size())) os << " " << names[i];
      os << "]: lower bound " << b.lower(i) << " is above upper bound " << b.upper(i);
      throw std::invalid_argument(os.str());
    }
  }
}
}  // namespace

void OcpInfo::validate(const OcpDimensions& d) const {
  const std::vector<std::string> none;
  check_bounds(state_bounds, d.nx, "state_bounds", state_names);
  check_bounds(initial_state_bounds, d.nx, "initial_state_bounds", state_names);
  check_bounds(control_bounds, d.nu, "control_bounds", control_names);
  check_bounds(control_rate_bounds, d.nu, "control_rate_bounds", control_names);
  check_bounds(parameter_bounds, d.np, "parameter_bounds", parameter_names);
  check_bounds(boundary_bounds, d.nb, "boundary_bounds", boundary_names);
  check_bounds(path_bounds, d.nc, "path_bounds", path_names);
  if (!(tf_lower > 0.0) || !std::isfinite(tf_upper) || tf_lower > tf_upper) {
    std::ostringstream os;
    os << "OcpInfo.tf bounds must satisfy 0 < tf_lower <= tf_upper < inf, got [" << tf_lower
       << ", " << tf_upper << "]";
    throw std::invalid_argument(os.str());
  }
  auto check_names = [](const std::vector<std::string>& n, int size, const char* field) {
    if (!n.empty() && static_cast<int>(n.size()) != size) {
      std::ostringstream os;
      os << "OcpInfo." << field << " must have " << size << " entries, got " << n.size();
      throw std::invalid_argument(os.str());
    }
  };
  check_names(state_names, d.nx, "state_names");
  check_names(control_names, d.nu, "control_names");
  check_names(parameter_names, d.np, "parameter_names");
  check_names(boundary_names, d.nb, "boundary_names");
  check_names(path_names, d.nc, "path_names");
}

Vector make_stage_point(double t, const Vector& x, const Vector& u, const Vector& p) {
  Vector z(1 + x.size() + u.size() + p.size());
  z << t, x, u, p;
  return z;
}

Vector make_boundary_point(const Vector& x0, const Vector& xf, const Vector& u0, const Vector& uf,
                           const Vector& p, double tf) {
  Vector zb(2 * x0.size() + 2 * u0.size() + p.size() + 1);
  zb << x0, xf, u0, uf, p, tf;
  return zb;
}

}  // namespace updraft
