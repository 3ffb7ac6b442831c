// Scaling of a collocation NLP (updraft/core/collocation_scaling.hpp) and Collocation's scales.

#include "updraft/core/collocation_scaling.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "updraft/core/collocation.hpp"

namespace updraft {

ScalingMode parse_scaling_mode(const std::string& text) {
  if (text == "auto" || text == "automatic") return ScalingMode::kAutomatic;
  if (text == "none") return ScalingMode::kNone;
  throw std::invalid_argument("expected a scaling mode auto or none, got '" + text + "'");
}

std::string to_string(ScalingMode mode) {
  return mode == ScalingMode::kAutomatic ? "auto" : "none";
}

namespace {

bool valid_scale(double v) { return std::isfinite(v) && v > 0.0; }

std::string scale_error(const std::string& field, double value) {
  std::ostringstream os;
  os.precision(17);
  os << "ScalingOptions." << field << " must be finite and > 0, got " << value;
  return os.str();
}

void check_names(const char* field, const std::map<std::string, double>& overrides,
                 const std::vector<std::string>& names, const std::vector<std::string>& more,
                 const char* kind) {
  for (const auto& [name, value] : overrides) {
    bool found = false;
    for (const std::string& n : names) found = found || n == name;
    for (const std::string& n : more) found = found || n == name;
    if (found) continue;
    std::string list;
    for (const auto* v : {&names, &more})
      for (const std::string& n : *v) list += (list.empty() ? "" : ", ") + n;
    throw std::invalid_argument(
        std::string("ScalingOptions.") + field + ": the OCP has no " + kind + " named '" + name +
        "' (" + (list.empty() ? std::string("it has none") : "it has " + list) + ")");
  }
}

}  // namespace

void ScalingOptions::validate() const {
  for (const auto& [field, map] :
       {std::pair<const char*, const std::map<std::string, double>*>{"states", &states},
        {"controls", &controls},
        {"parameters", &parameters},
        {"constraints", &constraints}})
    for (const auto& [name, value] : *map)
      if (!valid_scale(value))
        throw std::invalid_argument(scale_error(std::string(field) + "[" + name + "]", value));
  if (tf && !valid_scale(*tf)) throw std::invalid_argument(scale_error("tf", *tf));
  if (objective && !valid_scale(*objective))
    throw std::invalid_argument(scale_error("objective", *objective));
}

void ScalingOptions::validate_names(const OcpInfo& info) const {
  check_names("states", states, info.state_names, {}, "state");
  check_names("controls", controls, info.control_names, {}, "control");
  check_names("parameters", parameters, info.parameter_names, {}, "parameter");
  check_names("constraints", constraints, info.boundary_names, info.path_names,
              "boundary or path constraint");
}

void parse_scaling_override(const std::string& text, ScalingOptions& options) {
  const auto eq = text.find('=');
  if (eq == std::string::npos)
    throw std::invalid_argument("expected KIND.NAME=VALUE, tf=VALUE or objective=VALUE, got '" +
                                text + "'");
  const std::string key = text.substr(0, eq), value_text = text.substr(eq + 1);
  double value = 0.0;
  try {
    std::size_t used = 0;
    value = std::stod(value_text, &used);
    if (used != value_text.size()) throw std::invalid_argument("trailing characters");
  } catch (const std::exception&) {
    throw std::invalid_argument("'" + text + "': the scale '" + value_text + "' is not a number");
  }
  if (!valid_scale(value))
    throw std::invalid_argument("'" + text + "': the scale must be finite and > 0");
  if (key == "tf") {
    options.tf = value;
    return;
  }
  if (key == "objective") {
    options.objective = value;
    return;
  }
  const auto dot = key.find('.');
  const std::string kind = key.substr(0, dot);
  const std::string name = dot == std::string::npos ? "" : key.substr(dot + 1);
  std::map<std::string, double>* target = nullptr;
  if (kind == "state") target = &options.states;
  if (kind == "control") target = &options.controls;
  if (kind == "parameter") target = &options.parameters;
  if (kind == "constraint") target = &options.constraints;
  if (!target)
    throw std::invalid_argument("'" + text +
                                "': expected state., control., parameter., constraint., tf or "
                                "objective before '='");
  if (name.empty()) throw std::invalid_argument("'" + text + "': no name after '" + kind + ".'");
  (*target)[name] = value;
}

bool NlpScaling::identity() const {
  return objective == 1.0 && (variables.array() == 1.0).all() && (constraints.array() == 1.0).all();
}

double scale_from_bounds(double lower, double upper, double none) {
  double m = 0.0;
  if (std::isfinite(lower)) m = std::max(m, std::abs(lower));
  if (std::isfinite(upper)) m = std::max(m, std::abs(upper));
  if (!(m > 0.0)) return none;
  return std::ldexp(1.0, -static_cast<int>(std::lround(std::log2(m))));
}

void Collocation::build_scaling() {
  const ScalingOptions& so = options_.scaling;
  so.validate();
  const OcpInfo& info = ocp_->info();
  so.validate_names(info);
  const bool automatic = so.mode == ScalingMode::kAutomatic;
  auto pick = [&](const std::map<std::string, double>& overrides,
                  const std::vector<std::string>& names, int i, double lower, double upper) {
    // (Names may be fewer than the quantities: the unnamed ones take no override.)
    const auto it = i < static_cast<int>(names.size()) ? overrides.find(names[i]) : overrides.end();
    if (it != overrides.end()) return it->second;
    return automatic ? scale_from_bounds(lower, upper) : 1.0;
  };
  const double kNone = std::numeric_limits<double>::infinity();
  Vector sx(nx_), su(nu_), sp(np_), sb(nb_), sc(nc_);
  for (int i = 0; i < nx_; ++i) {
    // The largest finite magnitude of the path box and the initial box.
    double s =
        std::min(scale_from_bounds(info.state_bounds.lower(i), info.state_bounds.upper(i), kNone),
                 scale_from_bounds(info.initial_state_bounds.lower(i),
                                   info.initial_state_bounds.upper(i), kNone));
    if (s == kNone) s = 1.0;
    const auto it = i < static_cast<int>(info.state_names.size())
                        ? so.states.find(info.state_names[i])
                        : so.states.end();
    sx(i) = it != so.states.end() ? it->second : automatic ? s : 1.0;
  }
  for (int c = 0; c < nu_; ++c)
    su(c) = pick(so.controls, info.control_names, c, info.control_bounds.lower(c),
                 info.control_bounds.upper(c));
  for (int i = 0; i < np_; ++i)
    sp(i) = pick(so.parameters, info.parameter_names, i, info.parameter_bounds.lower(i),
                 info.parameter_bounds.upper(i));
  for (int i = 0; i < nb_; ++i)
    sb(i) = pick(so.constraints, info.boundary_names, i, info.boundary_bounds.lower(i),
                 info.boundary_bounds.upper(i));
  for (int i = 0; i < nc_; ++i)
    sc(i) = pick(so.constraints, info.path_names, i, info.path_bounds.lower(i),
                 info.path_bounds.upper(i));

  scaling_.variables.resize(num_variables_);
  for (int j = 0; j < num_points_; ++j) {
    scaling_.variables.segment(state_index(j), nx_) = sx;
    scaling_.variables.segment(control_index(j), nu_) = su;
  }
  scaling_.variables.segment(p_offset(), np_) = sp;
  scaling_.variables(tf_index()) = so.tf       ? *so.tf
                                   : automatic ? scale_from_bounds(info.tf_lower, info.tf_upper)
                                               : 1.0;

  scaling_.constraints.resize(num_constraints_);
  for (int r = 0; r < defect_rows_; ++r) scaling_.constraints(r) = sx(r % nx_);
  scaling_.constraints.segment(boundary_row(), nb_) = sb;
  for (int j = 0; j < num_points_; ++j) scaling_.constraints.segment(path_row(j), nc_) = sc;
  for (std::size_t i = 0; i < control_rows_.size(); ++i)
    scaling_.constraints(control_row() + static_cast<int>(i)) = su(control_rows_[i].channel);
  scaling_.objective = so.objective ? *so.objective : 1.0;
}

}  // namespace updraft
