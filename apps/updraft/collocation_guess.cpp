#include "collocation_guess.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "command.hpp"
#include "input_files.hpp"
#include "solve_common.hpp"
#include "updraft/core/collocation.hpp"
#include "updraft/core/parameterized_collocation.hpp"
#include "updraft/core/single_shooting.hpp"

namespace updraft::cli {

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The scenario's own guess, simulated: the parameters p of a trajectory.csv guess (it has none).
Trajectory scenario_guess(const ScenarioProblem& problem) {
  return SingleShooting(problem.ocp, problem.controls, problem.steps).simulate(problem.guess);
}

Trajectory from_csv(const std::string& text, const std::string& path,
                    const ScenarioProblem& problem) {
  auto fail = [&path](const std::string& why) {
    return UsageError(fmt::format("--guess {}: {}", path, why));
  };
  TrajectoryColumns c;
  try {
    c = parse_trajectory_csv(text, path);
  } catch (const UsageError& e) {
    throw UsageError(std::string("--guess ") + e.what());
  }
  const OcpInfo& info = problem.ocp->info();
  const std::vector<std::string> states = {"x", "y", "h", "V", "gamma", "psi"};
  const std::vector<std::string> controls = {"phi", "CL"};
  if (info.state_names != states || info.control_names != controls)
    throw fail(
        "a trajectory.csv guess needs the glider's states x, y, h, V, gamma, psi and "
        "controls phi, CL");
  const int n = static_cast<int>(c.t.size());
  if (c.t[0] != 0.0) throw fail(fmt::format("t starts at {}, not at 0", c.t[0]));
  for (int i = 1; i < n; ++i)
    if (!(c.t[i] > c.t[i - 1]))
      throw fail(fmt::format("t is not increasing at data row {} ({} after {})", i + 1, c.t[i],
                             c.t[i - 1]));
  Trajectory tr;
  tr.t = Eigen::Map<const Vector>(c.t.data(), n);
  tr.tf = c.t.back();
  tr.x.resize(n, 6);
  tr.u.resize(n, 2);
  const std::vector<double>* columns[] = {&c.x, &c.y, &c.h, &c.v, &c.gamma, &c.psi, &c.phi, &c.cl};
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 6; ++k) tr.x(i, k) = (*columns[k])[i];
    for (int k = 0; k < 2; ++k) tr.u(i, k) = (*columns[6 + k])[i];
  }
  tr.p = scenario_guess(problem).p;
  return tr;
}

// The trajectory of a collocation's "solution" array (Collocation or ParameterizedCollocation).
template <class Transcription>
Trajectory solution_trajectory(const Transcription& other, const nlohmann::json& sol,
                               const std::string& path) {
  auto fail = [&path](const std::string& why) {
    return UsageError(fmt::format("--guess {}: {}", path, why));
  };
  const int n = other.num_variables();
  if (sol.size() != static_cast<std::size_t>(n))
    throw fail(
        fmt::format("\"solution\" has {} numbers, its mesh of this scenario has {} "
                    "variables (is it a result of another scenario?)",
                    sol.size(), n));
  Vector z(n);
  for (int i = 0; i < n; ++i) {
    if (!sol[i].is_number() || !std::isfinite(sol[i].get<double>()))
      throw fail(fmt::format("\"solution\"[{}] ({}) is {}, not a finite number", i,
                             other.variable_names()[i], sol[i].dump()));
    z(i) = sol[i].get<double>();
  }
  if (!(z(other.tf_index()) > 0.0))
    throw fail(fmt::format("\"solution\" has tf = {}, not > 0", z(other.tf_index())));
  return other.trajectory(z);
}

Trajectory from_collocation_json(const nlohmann::json& j, const std::string& path,
                                 const ScenarioProblem& problem) {
  auto fail = [&path](const std::string& why) {
    return UsageError(fmt::format("--guess {}: {}", path, why));
  };
  const nlohmann::json& mesh = j["mesh"];
  if (!mesh.is_object() || !mesh.contains("method") || !mesh["method"].is_string())
    throw fail("\"mesh\" has no \"method\" string");
  CollocationMethod method;
  try {
    method = parse_collocation_method(mesh["method"].get<std::string>());
  } catch (const std::invalid_argument& e) {
    throw fail(std::string("\"mesh\": ") + e.what());
  }
  if (!mesh.contains("breaks") || !mesh["breaks"].is_array())
    throw fail(
        "\"mesh\" has no \"breaks\" array (the collocation's mesh is needed to read its "
        "solution)");
  CollocationMesh m;
  for (const auto& b : mesh["breaks"]) {
    if (!b.is_number()) throw fail("\"mesh\".\"breaks\" holds " + b.dump() + ", not a number");
    m.breaks.push_back(b.get<double>());
  }
  if (method == CollocationMethod::kRadau) {
    if (!mesh.contains("points") || !mesh["points"].is_array())
      throw fail("a Radau \"mesh\" has no \"points\" array");
    for (const auto& p : mesh["points"]) {
      if (!p.is_number_integer())
        throw fail("\"mesh\".\"points\" holds " + p.dump() + ", not an integer");
      m.points.push_back(p.get<int>());
    }
  }
  try {
    m.validate(method);
  } catch (const std::invalid_argument& e) {
    throw fail(std::string("\"mesh\": ") + e.what());
  }
  const nlohmann::json& sol = j["solution"];
  if (!sol.is_array()) throw fail("\"solution\" is not an array of numbers");
  const bool scenario_controls = mesh.contains("controls") && mesh["controls"].is_string() &&
                                 mesh["controls"].get<std::string>() == "scenario";
  if (scenario_controls) {
    try {
      return solution_trajectory(ParameterizedCollocation(problem.ocp, problem.controls, method, m),
                                 sol, path);
    } catch (const std::invalid_argument& e) {
      throw fail(std::string("\"mesh\": ") + e.what());
    }
  }
  return solution_trajectory(Collocation(problem.ocp, method, m), sol, path);
}

}  // namespace

Trajectory parse_collocation_guess(const std::string& text, const std::string& path,
                                   const ScenarioProblem& problem) {
  if (ends_with(path, ".csv")) return from_csv(text, path, problem);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    // The shooting reader names the JSON error (and a number that is not finite).
    parse_guess_json(text, path, problem);
  }
  const bool collocation = j.is_object() && j.contains("transcription") &&
                           j["transcription"].is_string() &&
                           j["transcription"].get<std::string>() != "multiple-shooting";
  if (collocation) {
    if (!j.contains("solution"))
      throw UsageError(fmt::format("--guess {}: has no \"solution\"", path));
    return from_collocation_json(j, path, problem);
  }
  const Vector v = parse_guess_json(text, path, problem);
  return SingleShooting(problem.ocp, problem.controls, problem.steps).simulate(v);
}

Trajectory read_collocation_guess(const std::string& path, const ScenarioProblem& problem) {
  return parse_collocation_guess(read_guess_text(path), path, problem);
}

}  // namespace updraft::cli
