// The trajectory library's files: build_library (sweep.json + cases/ -> library/) and
// load_library (strict validation). The layout is documented in docs/trajectory_library.md.

#include "updraft/studies/trajectory_library.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "updraft/control/mpc.hpp"
#include "updraft/core/single_shooting.hpp"

namespace updraft::studies {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using OJson = nlohmann::ordered_json;

namespace {

constexpr const char* kIndexFormat = "updraft-trajectory-library";
constexpr const char* kCaseFormat = "updraft-trajectory-library-case";
constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t{64} << 20;

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}

// Strict reads of one JSON file: every error names the file and the field.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& why) const {
    throw LibraryError(one_line(field.empty() ? fmt::format("{}: {}", file_, why)
                                              : fmt::format("{}: {}: {}", file_, field, why)));
  }

  Json parse() const {
    std::error_code ec;
    if (!fs::is_regular_file(file_, ec)) {
      fail("", fs::exists(file_, ec) ? "not a regular file" : "no such file");
    }
    const std::uintmax_t size = fs::file_size(file_, ec);
    if (ec) fail("", "cannot be read (" + ec.message() + ")");
    if (size > kMaxFileBytes) fail("", fmt::format("too large ({} bytes)", size));
    std::ifstream in(file_, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in || in.bad()) fail("", "cannot be read");
    try {
      return Json::parse(text.str());
    } catch (const Json::exception& e) {
      fail("", std::string("not valid JSON (") + e.what() + ")");
    }
  }

  const Json& member(const Json& obj, const std::string& key, const std::string& field) const {
    if (!obj.is_object()) fail(field.empty() ? key : field, "the parent is not an object");
    const auto it = obj.find(key);
    if (it == obj.end()) fail(field.empty() ? key : field, "missing");
    return *it;
  }
  double number(const Json& j, const std::string& field) const {
    if (!j.is_number()) fail(field, "is " + j.dump() + ", not a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(field, "is not finite");
    return v;
  }
  int integer(const Json& j, const std::string& field, int min) const {
    if (!j.is_number_integer()) fail(field, "is " + j.dump() + ", not an integer");
    const auto v = j.get<long long>();
    if (v < min || v > 100000000) fail(field, fmt::format("must be >= {}, got {}", min, v));
    return static_cast<int>(v);
  }
  std::string string(const Json& j, const std::string& field) const {
    if (!j.is_string()) fail(field, "is " + j.dump() + ", not a string");
    return j.get<std::string>();
  }
  bool boolean(const Json& j, const std::string& field) const {
    if (!j.is_boolean()) fail(field, "is " + j.dump() + ", not true or false");
    return j.get<bool>();
  }
  Vector numbers(const Json& j, const std::string& field, int size = -1) const {
    if (!j.is_array()) fail(field, "is not an array of numbers");
    if (size >= 0 && j.size() != static_cast<std::size_t>(size)) {
      fail(field, fmt::format("has {} numbers, expected {}", j.size(), size));
    }
    Vector v(static_cast<int>(j.size()));
    for (std::size_t i = 0; i < j.size(); ++i) {
      v[static_cast<int>(i)] = number(j[i], fmt::format("{}[{}]", field, i));
    }
    return v;
  }
  std::vector<std::string> strings(const Json& j, const std::string& field) const {
    if (!j.is_array()) fail(field, "is not an array of strings");
    std::vector<std::string> s;
    for (std::size_t i = 0; i < j.size(); ++i) {
      s.push_back(string(j[i], fmt::format("{}[{}]", field, i)));
    }
    return s;
  }
  Matrix rows(const Json& j, const std::string& field, int rows, int cols) const {
    if (!j.is_array()) fail(field, "is not an array of rows");
    if (j.size() != static_cast<std::size_t>(rows)) {
      fail(field, fmt::format("has {} rows, expected {}", j.size(), rows));
    }
    Matrix m(rows, cols);
    for (int r = 0; r < rows; ++r) m.row(r) = numbers(j[r], fmt::format("{}[{}]", field, r), cols);
    return m;
  }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

std::string control_kind_name(ControlKind kind) { return to_string(kind); }

int channel_parameters(const LibraryControlChannel& c) {
  return channel_parameter_count(ControlChannelSpec{c.kind, c.segments, c.periodic});
}

template <class V>
std::vector<double> as_vector(const V& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

OJson rows_json(const Matrix& m) {
  OJson rows = OJson::array();
  for (int r = 0; r < m.rows(); ++r) {
    Vector row = m.row(r).transpose();
    rows.push_back(as_vector(row));
  }
  return rows;
}

OJson parameters_json(const std::vector<std::string>& names, const std::vector<double>& values) {
  OJson j = OJson::object();
  for (std::size_t i = 0; i < names.size(); ++i) j[names[i]] = values[i];
  return j;
}

OJson case_json(const LibraryCase& c, const std::vector<std::string>& parameter_names) {
  OJson j;
  j["format"] = kCaseFormat;
  j["version"] = kTrajectoryLibraryVersion;
  j["case"] = c.id;
  j["parameters"] = parameters_json(parameter_names, c.parameters);
  j["gain_m"] = c.gain_m;
  j["tf_s"] = c.tf_s;
  j["steps"] = c.steps;
  OJson controls = OJson::array();
  for (const LibraryControlChannel& ch : c.controls) {
    controls.push_back({{"name", ch.name},
                        {"kind", control_kind_name(ch.kind)},
                        {"segments", ch.segments},
                        {"periodic", ch.periodic}});
  }
  j["controls"] = std::move(controls);
  j["decision"] = {{"names", c.decision_names},
                   {"values", as_vector(c.decision)},
                   {"theta_offset", c.theta_offset},
                   {"num_theta", c.num_theta}};
  j["x0"] = as_vector(c.x0);
  j["p"] = as_vector(c.p);
  j["state_names"] = c.state_names;
  j["tau"] = as_vector(c.tau);
  j["states"] = rows_json(c.states);
  j["control_values"] = rows_json(c.control_values);
  return j;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw LibraryError(fmt::format("{}: cannot be written", path.string()));
}

// Resolves the sweep's base scenario: a builtin id or a file (as given, else relative to the
// sweep folder).
Scenario load_base(const std::string& base, const fs::path& sweep_dir, const Reader& r) {
  std::string what = base;
  std::error_code ec;
  if (!fs::exists(base, ec) && fs::exists(sweep_dir / base, ec)) what = (sweep_dir / base).string();
  try {
    return load_scenario(what);
  } catch (const std::exception& e) {
    r.fail("base", std::string("cannot load the base scenario: ") + e.what());
  }
}

Scenario with_parameters(const Scenario& base, const std::vector<std::string>& names,
                         const std::vector<double>& values, const Reader& r,
                         const std::string& field) {
  control::PlantModel plant{base.glider, base.wind};
  for (std::size_t i = 0; i < names.size(); ++i) {
    try {
      control::apply_plant_setting(plant, names[i], values[i]);
    } catch (const std::invalid_argument& e) {
      r.fail(field + "." + names[i], e.what());
    }
  }
  Scenario s = base;
  s.glider = plant.glider;
  s.wind = plant.wind;
  return s;
}

std::vector<double> read_parameters(const Reader& r, const Json& obj,
                                    const std::vector<std::string>& names,
                                    const std::string& field) {
  if (!obj.is_object()) r.fail(field, "is not an object of parameter values");
  if (obj.size() != names.size()) {
    r.fail(field,
           fmt::format("has {} values, the library has {} parameters", obj.size(), names.size()));
  }
  std::vector<double> v;
  for (const std::string& n : names)
    v.push_back(r.number(r.member(obj, n, field + "." + n), field + "." + n));
  return v;
}

}  // namespace

TrajectoryLibrary build_library(const std::string& sweep_dir) {
  const fs::path dir(sweep_dir);
  const Reader sweep((dir / "sweep.json").string());
  const Json j = sweep.parse();
  TrajectoryLibrary lib;
  lib.base = sweep.string(sweep.member(j, "base", "base"), "base");
  lib.solver = sweep.string(sweep.member(j, "solver", "solver"), "solver");
  lib.parameter_names = sweep.strings(sweep.member(j, "parameters", "parameters"), "parameters");
  if (lib.parameter_names.empty()) sweep.fail("parameters", "is empty");
  const Json& rows = sweep.member(j, "rows", "rows");
  if (!rows.is_array()) sweep.fail("rows", "is not an array");
  const Scenario base = load_base(lib.base, dir, sweep);
  const std::size_t np = lib.parameter_names.size();
  std::vector<double> lo(np, INFINITY), hi(np, -INFINITY);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string field = fmt::format("rows[{}].parameters", i);
    const std::vector<double> v = read_parameters(sweep, sweep.member(rows[i], "parameters", field),
                                                  lib.parameter_names, field);
    for (std::size_t k = 0; k < np; ++k) {
      lo[k] = std::min(lo[k], v[k]);
      hi[k] = std::max(hi[k], v[k]);
    }
  }
  for (std::size_t k = 0; k < np; ++k) {
    const double range = rows.empty() ? 0.0 : hi[k] - lo[k];
    lib.scales.push_back(range > 0.0 ? range : rows.empty() || lo[k] == 0 ? 1.0 : std::abs(lo[k]));
  }
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Json& row = rows[i];
    const std::string f = fmt::format("rows[{}]", i);
    if (!sweep.boolean(sweep.member(row, "feasible", f + ".feasible"), f + ".feasible")) continue;
    LibraryCase c;
    c.id = sweep.string(sweep.member(row, "case", f + ".case"), f + ".case");
    if (c.id.empty() || c.id.find_first_of("/\\.") != std::string::npos) {
      sweep.fail(f + ".case", "'" + c.id + "' is not a case id");
    }
    c.parameters =
        read_parameters(sweep, row["parameters"], lib.parameter_names, f + ".parameters");
    c.gain_m = sweep.number(sweep.member(row, "gain_m", f + ".gain_m"), f + ".gain_m");
    const std::string case_dir = sweep.string(sweep.member(row, "dir", f + ".dir"), f + ".dir");
    const Reader result((dir / case_dir / "result.json").string());
    const Json rj = result.parse();
    const Scenario scenario =
        with_parameters(base, lib.parameter_names, c.parameters, sweep, f + ".parameters");
    const ScenarioProblem problem = build_problem(scenario);
    const SingleShooting ss(problem.ocp, problem.controls, problem.steps);
    const ShootingLayout& layout = ss.layout();
    c.decision =
        result.numbers(result.member(rj, "solution", "solution"), "solution", layout.size());
    const OcpInfo& info = problem.ocp->info();
    c.steps = problem.steps;
    for (int k = 0; k < problem.controls.num_controls(); ++k) {
      const ControlChannelSpec& spec = problem.controls.channels()[k];
      const std::string name = k < static_cast<int>(info.control_names.size())
                                   ? info.control_names[k]
                                   : fmt::format("u{}", k);
      c.controls.push_back({name, spec.kind, spec.segments, spec.periodic});
    }
    c.decision_names = layout.names();
    c.theta_offset = layout.theta_offset();
    c.num_theta = layout.num_theta();
    c.x0.resize(problem.ocp->dimensions().nx);
    Vector theta(layout.num_theta());
    c.p.resize(problem.ocp->dimensions().np);
    double tf = 0.0;
    layout.unpack(c.decision, c.x0, theta, c.p, tf);
    c.tf_s = tf;
    const Trajectory tr = ss.simulate(c.decision);
    if (!tr.x.allFinite()) result.fail("solution", "its trajectory is not finite");
    c.state_names = info.state_names;
    if (static_cast<int>(c.state_names.size()) != c.x0.size()) {
      c.state_names.clear();
      for (int k = 0; k < c.x0.size(); ++k) c.state_names.push_back(fmt::format("x{}", k));
    }
    c.tau = tr.t / tf;
    c.tau[c.tau.size() - 1] = 1.0;
    c.states = tr.x;
    c.control_values = tr.u;
    c.file = c.id + ".json";
    lib.cases.push_back(std::move(c));
  }
  if (lib.cases.empty()) sweep.fail("rows", "no feasible case: the library would be empty");

  // Written whole or not at all: a temporary folder renamed over the old library.
  const fs::path final_dir = dir / "library";
  const fs::path tmp = dir / fmt::format(".library.tmp-{}", ::getpid());
  const fs::path old = dir / fmt::format(".library.old-{}", ::getpid());
  std::error_code ec;
  fs::remove_all(tmp, ec);
  try {
    fs::create_directories(tmp);
    OJson index;
    index["format"] = kIndexFormat;
    index["version"] = kTrajectoryLibraryVersion;
    index["base"] = lib.base;
    index["solver"] = lib.solver;
    if (j.contains("sweep_hash")) index["sweep_hash"] = j["sweep_hash"];
    index["parameters"] = lib.parameter_names;
    index["scales"] = lib.scales;
    index["distance"] = "sqrt(sum(((a_i - b_i) / scales_i)^2)), scales = the swept ranges";
    OJson cases = OJson::array();
    for (const LibraryCase& c : lib.cases) {
      write_text(tmp / c.file, case_json(c, lib.parameter_names).dump(1) + "\n");
      cases.push_back({{"case", c.id},
                       {"parameters", parameters_json(lib.parameter_names, c.parameters)},
                       {"gain_m", c.gain_m},
                       {"tf_s", c.tf_s},
                       {"file", c.file}});
    }
    index["cases"] = std::move(cases);
    write_text(tmp / "index.json", index.dump(1) + "\n");
    if (fs::exists(final_dir)) fs::rename(final_dir, old);
    fs::rename(tmp, final_dir);
    fs::remove_all(old, ec);
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(tmp, ec);
    if (!fs::exists(final_dir, ec) && fs::exists(old, ec)) fs::rename(old, final_dir, ec);
    throw LibraryError(
        one_line(fmt::format("{}: cannot write the library ({})", final_dir.string(), e.what())));
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  lib.dir = final_dir.string();
  return lib;
}

TrajectoryLibrary load_library(const std::string& dir_text) {
  fs::path dir(dir_text);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw LibraryError(one_line(
        fmt::format("{}: {}", dir_text,
                    fs::exists(dir, ec) ? "not a folder (expected a library or sweep folder)"
                                        : "no such folder (expected a library or sweep folder)")));
  }
  if (!fs::exists(dir / "index.json", ec) && fs::is_directory(dir / "library", ec)) {
    dir /= "library";
  }
  const Reader ri((dir / "index.json").string());
  const Json j = ri.parse();
  if (!j.is_object()) ri.fail("", "is not a JSON object");
  const std::string format = ri.string(ri.member(j, "format", "format"), "format");
  if (format != kIndexFormat)
    ri.fail("format", fmt::format("'{}', expected '{}'", format, kIndexFormat));
  TrajectoryLibrary lib;
  lib.dir = dir.string();
  lib.version = ri.integer(ri.member(j, "version", "version"), "version", 0);
  if (lib.version != kTrajectoryLibraryVersion) {
    ri.fail("version", fmt::format("{} is not supported (expected {})", lib.version,
                                   kTrajectoryLibraryVersion));
  }
  lib.base = ri.string(ri.member(j, "base", "base"), "base");
  lib.solver = ri.string(ri.member(j, "solver", "solver"), "solver");
  lib.parameter_names = ri.strings(ri.member(j, "parameters", "parameters"), "parameters");
  if (lib.parameter_names.empty()) ri.fail("parameters", "is empty");
  for (std::size_t i = 0; i < lib.parameter_names.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (lib.parameter_names[k] == lib.parameter_names[i]) {
        ri.fail(fmt::format("parameters[{}]", i),
                "'" + lib.parameter_names[i] + "' is listed twice");
      }
    }
  }
  const int np = static_cast<int>(lib.parameter_names.size());
  const Vector scales = ri.numbers(ri.member(j, "scales", "scales"), "scales", np);
  for (int i = 0; i < np; ++i) {
    if (!(scales[i] > 0.0))
      ri.fail(fmt::format("scales[{}]", i), fmt::format("must be > 0, got {}", scales[i]));
    lib.scales.push_back(scales[i]);
  }
  const Json& cases = ri.member(j, "cases", "cases");
  if (!cases.is_array()) ri.fail("cases", "is not an array");
  const LibraryCase* first = nullptr;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string f = fmt::format("cases[{}]", i);
    const Json& e = cases[i];
    LibraryCase c;
    c.id = ri.string(ri.member(e, "case", f + ".case"), f + ".case");
    for (const LibraryCase& other : lib.cases) {
      if (other.id == c.id) ri.fail(f + ".case", "'" + c.id + "' is listed twice");
    }
    c.parameters = read_parameters(ri, ri.member(e, "parameters", f + ".parameters"),
                                   lib.parameter_names, f + ".parameters");
    c.gain_m = ri.number(ri.member(e, "gain_m", f + ".gain_m"), f + ".gain_m");
    c.tf_s = ri.number(ri.member(e, "tf_s", f + ".tf_s"), f + ".tf_s");
    if (!(c.tf_s > 0.0)) ri.fail(f + ".tf_s", fmt::format("must be > 0, got {}", c.tf_s));
    c.file = ri.string(ri.member(e, "file", f + ".file"), f + ".file");
    if (c.file.empty() || c.file.find('/') != std::string::npos ||
        c.file.find("..") != std::string::npos) {
      ri.fail(f + ".file", "'" + c.file + "' is not a file name in the library folder");
    }

    const Reader rc((dir / c.file).string());
    const Json cj = rc.parse();
    if (!cj.is_object()) rc.fail("", "is not a JSON object");
    const std::string cf = rc.string(rc.member(cj, "format", "format"), "format");
    if (cf != kCaseFormat) rc.fail("format", fmt::format("'{}', expected '{}'", cf, kCaseFormat));
    if (rc.integer(rc.member(cj, "version", "version"), "version", 0) !=
        kTrajectoryLibraryVersion) {
      rc.fail("version", fmt::format("is not {}", kTrajectoryLibraryVersion));
    }
    if (rc.string(rc.member(cj, "case", "case"), "case") != c.id) {
      rc.fail("case", fmt::format("is {}, the index says '{}'", cj["case"].dump(), c.id));
    }
    const std::vector<double> params = read_parameters(
        rc, rc.member(cj, "parameters", "parameters"), lib.parameter_names, "parameters");
    for (int k = 0; k < np; ++k) {
      if (params[k] != c.parameters[k]) {
        rc.fail("parameters." + lib.parameter_names[k],
                fmt::format("is {}, the index says {}", params[k], c.parameters[k]));
      }
    }
    const double tf = rc.number(rc.member(cj, "tf_s", "tf_s"), "tf_s");
    if (std::abs(tf - c.tf_s) > 1e-9 * std::max(1.0, c.tf_s)) {
      rc.fail("tf_s", fmt::format("is {}, the index says {}", tf, c.tf_s));
    }
    c.steps = rc.integer(rc.member(cj, "steps", "steps"), "steps", 1);
    const Json& controls = rc.member(cj, "controls", "controls");
    if (!controls.is_array() || controls.empty()) rc.fail("controls", "is not a non-empty array");
    int num_theta = 0;
    for (std::size_t k = 0; k < controls.size(); ++k) {
      const std::string cf2 = fmt::format("controls[{}]", k);
      LibraryControlChannel ch;
      ch.name = rc.string(rc.member(controls[k], "name", cf2 + ".name"), cf2 + ".name");
      const std::string kind =
          rc.string(rc.member(controls[k], "kind", cf2 + ".kind"), cf2 + ".kind");
      try {
        ch.kind = parse_control_kind(kind);
      } catch (const std::invalid_argument&) {
        rc.fail(cf2 + ".kind",
                "'" + kind + "' is not constant, piecewise_constant or cubic_hermite");
      }
      ch.segments =
          rc.integer(rc.member(controls[k], "segments", cf2 + ".segments"), cf2 + ".segments", 1);
      ch.periodic =
          rc.boolean(rc.member(controls[k], "periodic", cf2 + ".periodic"), cf2 + ".periodic");
      if (ch.periodic && ch.kind != ControlKind::kCubicHermite) {
        rc.fail(cf2 + ".periodic", "applies to cubic_hermite only");
      }
      num_theta += channel_parameters(ch);
      c.controls.push_back(ch);
    }
    const Json& d = rc.member(cj, "decision", "decision");
    c.decision_names = rc.strings(rc.member(d, "names", "decision.names"), "decision.names");
    const int n = static_cast<int>(c.decision_names.size());
    c.decision = rc.numbers(rc.member(d, "values", "decision.values"), "decision.values", n);
    c.theta_offset = rc.integer(rc.member(d, "theta_offset", "decision.theta_offset"),
                                "decision.theta_offset", 0);
    c.num_theta =
        rc.integer(rc.member(d, "num_theta", "decision.num_theta"), "decision.num_theta", 0);
    if (c.num_theta != num_theta) {
      rc.fail("decision.num_theta",
              fmt::format("is {}, the controls have {} parameters", c.num_theta, num_theta));
    }
    if (c.theta_offset + c.num_theta > n) {
      rc.fail("decision.theta_offset",
              fmt::format("{} + {} control parameters exceed the {} values", c.theta_offset,
                          c.num_theta, n));
    }
    c.state_names = rc.strings(rc.member(cj, "state_names", "state_names"), "state_names");
    const int nx = static_cast<int>(c.state_names.size());
    if (nx == 0) rc.fail("state_names", "is empty");
    c.x0 = rc.numbers(rc.member(cj, "x0", "x0"), "x0", nx);
    c.p = rc.numbers(rc.member(cj, "p", "p"), "p");
    c.tau = rc.numbers(rc.member(cj, "tau", "tau"), "tau", c.steps + 1);
    if (c.tau[0] != 0.0 || c.tau[c.steps] != 1.0) rc.fail("tau", "must run from 0 to 1");
    for (int k = 1; k <= c.steps; ++k) {
      if (!(c.tau[k] > c.tau[k - 1])) rc.fail(fmt::format("tau[{}]", k), "must increase strictly");
    }
    c.states = rc.rows(rc.member(cj, "states", "states"), "states", c.steps + 1, nx);
    c.control_values = rc.rows(rc.member(cj, "control_values", "control_values"), "control_values",
                               c.steps + 1, static_cast<int>(c.controls.size()));
    if (first != nullptr) {
      auto differs = [&](const char* field) {
        rc.fail(field, fmt::format("differs from {}'s (every case of a library shares one "
                                   "transcription)",
                                   first->file));
      };
      if (c.steps != first->steps) differs("steps");
      if (c.decision_names != first->decision_names) differs("decision.names");
      if (c.theta_offset != first->theta_offset) differs("decision.theta_offset");
      if (c.state_names != first->state_names) differs("state_names");
      if (c.p.size() != first->p.size()) differs("p");
      for (std::size_t k = 0; k < c.controls.size(); ++k) {
        const auto& a = c.controls[k];
        const auto& b = k < first->controls.size() ? first->controls[k] : a;
        if (c.controls.size() != first->controls.size() || a.name != b.name || a.kind != b.kind ||
            a.segments != b.segments || a.periodic != b.periodic) {
          differs("controls");
        }
      }
    }
    lib.cases.push_back(std::move(c));
    first = &lib.cases.front();
  }
  return lib;
}

}  // namespace updraft::studies
