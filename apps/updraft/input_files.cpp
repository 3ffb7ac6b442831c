#include "input_files.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "command.hpp"
#include "updraft/core/single_shooting.hpp"

namespace updraft::cli {

Vector parse_guess_json(const std::string& text, const std::string& path,
                        const ScenarioProblem& problem) {
  auto fail = [&path](const std::string& why) {
    return UsageError(fmt::format("--guess {}: {}", path, why));
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    std::string why = e.what();
    std::replace(why.begin(), why.end(), '\n', ' ');
    // out_of_range: a number too large for a double (e.g. 1e999), i.e. not finite.
    const bool overflow = dynamic_cast<const nlohmann::json::out_of_range*>(&e) != nullptr;
    throw fail((overflow ? "has a number that is not finite (" : "not a JSON result file (") + why +
               ")");
  }
  if (!j.is_object() || !j.contains("solution")) {
    throw fail("has no \"solution\" (expected the result.json of an earlier solve)");
  }
  const nlohmann::json& sol = j["solution"];
  if (!sol.is_array()) throw fail("\"solution\" is not an array of numbers");
  const SingleShooting ss(problem.ocp, problem.controls, problem.steps);
  const int n = ss.num_variables();
  if (sol.size() != static_cast<std::size_t>(n)) {
    throw fail(fmt::format(
        "\"solution\" has {} numbers, this scenario has {} decision variables (is it a result of "
        "another scenario?)",
        sol.size(), n));
  }
  const Bounds& b = ss.variable_bounds();
  const std::vector<std::string>& names = ss.layout().names();
  Vector v(n);
  for (int i = 0; i < n; ++i) {
    const std::string name = i < static_cast<int>(names.size()) ? " (" + names[i] + ")" : "";
    if (!sol[i].is_number() || !std::isfinite(sol[i].get<double>())) {
      throw fail(
          fmt::format("\"solution\"[{}]{} is {}, not a finite number", i, name, sol[i].dump()));
    }
    v[i] = sol[i].get<double>();
    const double lo = b.lower[i], hi = b.upper[i];
    const double slack = std::isfinite(hi - lo) ? std::max(1e-6, 1e-6 * (hi - lo))
                                                : 1e-6 * std::max(1.0, std::abs(v[i]));
    if (v[i] < lo - slack || v[i] > hi + slack) {
      throw fail(fmt::format("\"solution\"[{}]{} = {} is outside its bounds [{}, {}]", i, name,
                             v[i], lo, hi));
    }
    v[i] = std::clamp(v[i], lo, hi);
  }
  return v;
}

TrajectoryColumns parse_trajectory_csv(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) throw UsageError(fmt::format("{}: empty file", path));
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) header.push_back(cell);
  }
  const std::vector<std::string> needed = {"t",   "x",   "y",  "h",  "V",  "gamma",
                                           "psi", "phi", "CL", "Wx", "Wy", "Wz"};
  std::map<std::string, std::size_t> index;
  for (const std::string& name : needed) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) {
      throw UsageError(
          fmt::format("{}:1: the header has no column '{}' (got '{}')", path, name, line));
    }
    index[name] = static_cast<std::size_t>(it - header.begin());
  }
  TrajectoryColumns c;
  std::vector<std::vector<double>*> targets = {&c.t,   &c.x,   &c.y,  &c.h,  &c.v,  &c.gamma,
                                               &c.psi, &c.phi, &c.cl, &c.wx, &c.wy, &c.wz};
  int line_number = 1;
  std::vector<std::string> cells;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    cells.clear();
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() != header.size()) {
      throw UsageError(fmt::format("{}:{}: expected {} columns, got {}", path, line_number,
                                   header.size(), cells.size()));
    }
    for (std::size_t k = 0; k < needed.size(); ++k) {
      const std::string& cell_text = cells[index[needed[k]]];
      char* end = nullptr;
      const double v = std::strtod(cell_text.c_str(), &end);
      if (cell_text.empty() || end != cell_text.c_str() + cell_text.size() || !std::isfinite(v)) {
        throw UsageError(fmt::format("{}:{}: column '{}' must be a finite number, got '{}'", path,
                                     line_number, needed[k], cell_text));
      }
      targets[k]->push_back(v);
    }
  }
  if (c.t.size() < 2) {
    throw UsageError(fmt::format("{}: needs at least 2 rows, got {}", path, c.t.size()));
  }
  return c;
}

std::optional<std::string> describe_run_json(const std::string& text) {
  const auto j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return std::nullopt;
  // A member of another type than the writers give it (json::value would throw) is shown as '?'.
  auto string_member = [&j](const char* key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : std::string("?");
  };
  std::string s = string_member("scenario");
  if (j.contains("solver")) {
    s += fmt::format(", {} seed {}", string_member("solver"),
                     j.contains("seed") ? j["seed"].dump() : "?");
  } else if (j.contains("updates")) {
    s += ", receding-horizon flight";  // the closed loop of `updraft mpc`
  } else {
    s += ", initial guess";
  }
  if (j.contains("altitude_gain_m") && j["altitude_gain_m"].is_number()) {
    s += fmt::format(", gain {:.2f} m", j["altitude_gain_m"].get<double>());
  }
  if (j.contains("tf_s") && j["tf_s"].is_number()) {
    s += fmt::format(" in {:.2f} s", j["tf_s"].get<double>());
  }
  if (j.contains("feasible") && j["feasible"].is_boolean()) {
    s += j["feasible"].get<bool>() ? ", feasible" : ", infeasible";
  }
  // One line: the title goes into a line of the gnuplot script.
  std::replace_if(
      s.begin(), s.end(), [](char c) { return c >= 0 && c < ' '; }, ' ');
  return s;
}

namespace {

// Rows of N finite numbers below the header `expected` (empty lines skipped).
template <std::size_t N>
std::vector<std::array<double, N>> parse_numeric_csv(const std::string& text,
                                                     const std::string& path,
                                                     const std::string& expected) {
  std::vector<std::array<double, N>> rows;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  if (line != expected) {
    throw UsageError(fmt::format("{}:1: expected the header '{}', got '{}'", path, expected,
                                 line.substr(0, 80)));
  }
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::array<double, N> row{};
    std::stringstream ss(line);
    std::string cell;
    std::size_t k = 0;
    for (; k < N && std::getline(ss, cell, ','); ++k) {
      char* end = nullptr;
      row[k] = std::strtod(cell.c_str(), &end);
      if (cell.empty() || end != cell.c_str() + cell.size() || !std::isfinite(row[k])) {
        throw UsageError(fmt::format("{}:{}: cell {} must be a finite number, got '{}'", path,
                                     number, k + 1, cell.substr(0, 40)));
      }
    }
    if (k != N || std::getline(ss, cell, ',')) {
      throw UsageError(fmt::format("{}:{}: expected {} columns", path, number, N));
    }
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

std::vector<std::array<double, 6>> parse_plans_csv(const std::string& text,
                                                   const std::string& path) {
  return parse_numeric_csv<6>(text, path, "plan,t,x,y,h,V");
}

std::vector<std::array<double, 10>> parse_estimate_csv(const std::string& text,
                                                       const std::string& path) {
  auto rows = parse_numeric_csv<10>(
      text, path,
      "t,x_center_est,y_center_est,strength_est,radius_est,x_center,y_center,strength,radius,"
      "centre_error");
  if (rows.empty()) throw UsageError(fmt::format("{}: needs at least 1 row, got 0", path));
  return rows;
}

}  // namespace updraft::cli
