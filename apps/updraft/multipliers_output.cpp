#include "multipliers_output.hpp"

#include <string>

#include "updraft/studies/bench.hpp"

namespace updraft::cli {

namespace {

nlohmann::ordered_json numbers(const Vector& v) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(studies::number_or_null(v(i)));
  return a;
}

std::string name_or(const std::vector<std::string>& names, int i, const char* prefix) {
  return i < static_cast<int>(names.size()) && !names[i].empty() ? names[i]
                                                                 : prefix + std::to_string(i);
}

}  // namespace

nlohmann::ordered_json multipliers_json(const CollocationMultipliers& m, const OcpInfo& info) {
  nlohmann::ordered_json j;
  j["available"] = m.available;
  if (!m.available) return j;
  j["convention"] =
      "H = L + p'f, p' = -dH/dx - mu'dc/dx, p(tf) = dPhi/dx(tf) + nu'db/dx(tf); free tf: H(tf) = "
      "-(dPhi/dtf + nu'db/dtf); NLP Lagrangian J + lambda'g (docs/collocation.md)";
  j["tf_free"] = m.tf_free;
  j["tf_at_bound"] = m.tf_at_bound;
  j["hamiltonian_transversality"] = studies::number_or_null(m.hamiltonian_transversality);
  if (m.hamiltonian.size() > 0) {
    j["hamiltonian_min"] = studies::number_or_null(m.hamiltonian.minCoeff());
    j["hamiltonian_max"] = studies::number_or_null(m.hamiltonian.maxCoeff());
    j["hamiltonian_spread"] = studies::number_or_null(m.hamiltonian_spread());
  }
  nlohmann::ordered_json boundary = nlohmann::ordered_json::object();
  for (int i = 0; i < m.boundary.size(); ++i)
    boundary[name_or(info.boundary_names, i, "b")] = studies::number_or_null(m.boundary(i));
  j["boundary"] = std::move(boundary);
  if (m.periodic_controls.size() > 0) j["periodic_controls"] = numbers(m.periodic_controls);
  nlohmann::ordered_json points;
  points["t"] = numbers(m.t);
  points["hamiltonian"] = numbers(m.hamiltonian);
  nlohmann::ordered_json costate = nlohmann::ordered_json::object();
  for (int i = 0; i < m.costate.cols(); ++i)
    costate[name_or(info.state_names, i, "x")] = numbers(m.costate.col(i));
  points["costate"] = std::move(costate);
  nlohmann::ordered_json path = nlohmann::ordered_json::object();
  for (int i = 0; i < m.path.cols(); ++i)
    path[name_or(info.path_names, i, "c")] = numbers(m.path.col(i));
  points["path"] = std::move(path);
  points["point_weight"] = numbers(m.point_weight);
  j["points"] = std::move(points);
  return j;
}

}  // namespace updraft::cli
