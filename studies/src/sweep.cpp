#include "updraft/studies/sweep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "updraft/problems/scenario.hpp"

namespace updraft::studies {

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& key, const std::string& why) {
  throw SweepError(key.empty() ? fmt::format("{}: {}", file, why)
                               : fmt::format("{}: {}: {}", file, key, why));
}

std::string one_line(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return s;
}

const char* type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "table";
    case toml::node_type::array: return "list";
    case toml::node_type::string: return "string";
    case toml::node_type::integer: return "integer";
    case toml::node_type::floating_point: return "number";
    case toml::node_type::boolean: return "boolean";
    default: return "date or time";
  }
}

// A TOML number (integer or float) as a double; fails for anything else or a non-finite value.
double number(const toml::node& node, const std::string& file, const std::string& key) {
  double v = 0.0;
  if (const auto* i = node.as_integer()) {
    v = static_cast<double>(i->get());
  } else if (const auto* f = node.as_floating_point()) {
    v = f->get();
  } else {
    fail(file, key, fmt::format("expected a number, got a {}", type_name(node)));
  }
  if (!std::isfinite(v)) fail(file, key, fmt::format("must be finite, got {}", v));
  return v;
}

std::int64_t integer(const toml::node& node, const std::string& file, const std::string& key) {
  const auto* i = node.as_integer();
  if (i == nullptr) fail(file, key, fmt::format("expected an integer, got a {}", type_name(node)));
  return i->get();
}

std::string text(const toml::node& node, const std::string& file, const std::string& key) {
  const auto* s = node.as_string();
  if (s == nullptr) fail(file, key, fmt::format("expected a string, got a {}", type_name(node)));
  if (s->get().empty()) fail(file, key, "must not be empty");
  return s->get();
}

// The table's entries in the file's order (toml++ keeps them sorted by key).
std::vector<std::pair<std::string, const toml::node*>> in_file_order(const toml::table& t) {
  std::vector<std::pair<std::string, const toml::node*>> entries;
  for (const auto& [k, v] : t) entries.emplace_back(std::string(k.str()), &v);
  std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    const auto& sa = a.second->source().begin;
    const auto& sb = b.second->source().begin;
    return std::pair(sa.line, sa.column) < std::pair(sb.line, sb.column);
  });
  return entries;
}

void check_keys(const toml::table& t, const std::vector<std::string>& known,
                const std::string& file, const std::string& where) {
  for (const auto& [k, v] : t) {
    const std::string key(k.str());
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string list;
    for (const std::string& n : known) list += (list.empty() ? "" : ", ") + n;
    fail(file, where.empty() ? key : where + "." + key,
         fmt::format("unknown key (expected {})", list));
  }
}

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

double unit_uniform(std::uint64_t& state) {  // [0, 1)
  return static_cast<double>(splitmix64(state) >> 11) * 0x1.0p-53;
}

std::string fnv1a64(const std::string& s) {
  std::uint64_t h = 14695981039346656037ull;
  for (const char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

std::string normalized(const SweepSpec& s) {
  std::string n = "base=" + s.base + "\nsolver=" + s.solver + "\nbudget=" + s.budget +
                  "\nstarts=" + std::to_string(s.starts) +
                  "\nseed=" + (s.seed ? std::to_string(*s.seed) : std::string("-")) + "\n";
  for (const auto& [k, v] : s.options) n += "option " + k + "=" + v + "\n";
  for (const SweepAxis& a : s.axes) {
    n += "axis " + a.key + ":";
    for (const double v : a.values) n += " " + sweep_number(v);
    n += "\n";
  }
  for (const SweepLhsKey& l : s.lhs)
    n += "lhs " + l.key + ": " + sweep_number(l.from) + " " + sweep_number(l.to) + "\n";
  if (!s.lhs.empty())
    n += fmt::format("lhs samples={} seed={}\n", s.lhs_samples, s.lhs_seed);
  return n;
}

// The values of a range table {from, to, count} or {from, to, step}.
std::vector<double> range_values(const toml::table& t, const std::string& file,
                                 const std::string& key) {
  check_keys(t, {"from", "to", "count", "step"}, file, key);
  const double from = number(*t.get("from"), file, key + ".from");
  const double to = number(*t.get("to"), file, key + ".to");
  if (from > to) fail(file, key, fmt::format("empty range: from = {} > to = {}", from, to));
  const bool has_count = t.contains("count"), has_step = t.contains("step");
  if (has_count == has_step) fail(file, key, "a range takes exactly one of count and step");
  std::vector<double> values;
  if (has_count) {
    const std::int64_t count = integer(*t.get("count"), file, key + ".count");
    if (count < 1) fail(file, key + ".count", fmt::format("must be >= 1, got {}", count));
    if (count > 100000) fail(file, key + ".count", fmt::format("must be <= 100000, got {}", count));
    if (count == 1 && from != to)
      fail(file, key, fmt::format("count = 1 needs from = to, got from = {}, to = {}", from, to));
    if (count > 1 && from == to)
      fail(file, key, fmt::format("degenerate range: from = to = {} with count = {}", from, count));
    for (std::int64_t i = 0; i < count; ++i) {
      values.push_back(i == count - 1 ? to
                                      : from + (to - from) * static_cast<double>(i) /
                                                   static_cast<double>(count - 1));
    }
  } else {
    const double step = number(*t.get("step"), file, key + ".step");
    if (!(step > 0.0)) fail(file, key + ".step", fmt::format("must be > 0, got {}", step));
    const double n = std::floor((to - from) / step + 1e-9);
    if (n > 100000) fail(file, key, fmt::format("more than 100000 values ({} steps)", n));
    for (int i = 0; i <= static_cast<int>(n); ++i) values.push_back(from + step * i);
  }
  return values;
}

}  // namespace

std::vector<std::string> SweepSpec::parameters() const {
  std::vector<std::string> p;
  for (const SweepAxis& a : axes) p.push_back(a.key);
  for (const SweepLhsKey& l : lhs) p.push_back(l.key);
  return p;
}

const std::vector<std::string>& reserved_sweep_options() {
  static const std::vector<std::string> kReserved = {
      "solver", "budget", "starts", "seed", "set",     "out",
      "plot",   "no-plot", "quiet", "verbose", "help", "scenario"};
  return kReserved;
}

SweepSpec parse_sweep(const std::string& content, const std::string& file,
                      const std::vector<std::string>& allowed_options) {
  toml::table doc;
  try {
    doc = toml::parse(content, file);
  } catch (const toml::parse_error& e) {
    fail(file, "", fmt::format("line {}: {}", e.source().begin.line,
                               one_line(std::string(e.description()))));
  }
  check_keys(doc,
             {"base", "solver", "budget", "starts", "seed", "options", "case_timeout_s", "vary",
              "latin_hypercube"},
             file, "");
  SweepSpec s;
  s.file = file;
  if (!doc.contains("base")) fail(file, "base", "missing (a builtin scenario id or a file)");
  s.base = text(*doc.get("base"), file, "base");
  s.base_resolved = s.base;
  const std::vector<std::string> builtins = builtin_scenario_ids();
  if (std::find(builtins.begin(), builtins.end(), s.base) == builtins.end()) {
    const std::filesystem::path p(s.base);
    if (!p.is_absolute()) {
      const std::filesystem::path dir = std::filesystem::path(file).parent_path();
      s.base_resolved = (dir / p).lexically_normal().string();
    }
  }
  if (!doc.contains("solver")) fail(file, "solver", "missing (any `updraft solve --solver` name)");
  s.solver = text(*doc.get("solver"), file, "solver");
  if (doc.contains("budget")) s.budget = text(*doc.get("budget"), file, "budget");
  if (doc.contains("starts")) {
    const std::int64_t starts = integer(*doc.get("starts"), file, "starts");
    if (starts < 1 || starts > 10000)
      fail(file, "starts", fmt::format("must be in 1..10000, got {}", starts));
    s.starts = static_cast<int>(starts);
  }
  if (doc.contains("seed")) {
    const std::int64_t seed = integer(*doc.get("seed"), file, "seed");
    if (seed < 0) fail(file, "seed", fmt::format("must be >= 0, got {}", seed));
    s.seed = static_cast<std::uint64_t>(seed);
  }
  if (doc.contains("case_timeout_s")) {
    const double t = number(*doc.get("case_timeout_s"), file, "case_timeout_s");
    if (!(t > 0.0)) fail(file, "case_timeout_s", fmt::format("must be > 0, got {}", t));
    s.case_timeout_s = t;
  }
  if (doc.contains("options")) {
    const toml::table* opts = doc.get("options")->as_table();
    if (opts == nullptr) fail(file, "options", "expected a table of `updraft solve` flags");
    const auto& reserved = reserved_sweep_options();
    for (const auto& [k, v] : *opts) {
      const std::string name(k.str());
      const std::string key = "options." + name;
      if (std::find(reserved.begin(), reserved.end(), name) != reserved.end())
        fail(file, key, "is set by the sweep itself (a top-level key, or not settable)");
      if (!allowed_options.empty() &&
          std::find(allowed_options.begin(), allowed_options.end(), name) ==
              allowed_options.end()) {
        fail(file, key, "not a flag of `updraft solve` (see 'updraft help solve')");
      }
      std::string value;
      if (v.is_boolean()) {
        if (!v.as_boolean()->get())
          fail(file, key, "false: leave the flag out instead (true gives a flag without a value)");
      } else if (v.is_string()) {
        value = text(v, file, key);
      } else if (v.is_integer()) {
        value = std::to_string(v.as_integer()->get());
      } else if (v.is_floating_point()) {
        value = sweep_number(number(v, file, key));
      } else {
        fail(file, key, fmt::format("expected a number, a string or true, got a {}", type_name(v)));
      }
      s.options.emplace_back(name, value);
    }
    std::sort(s.options.begin(), s.options.end());
  }
  if (!doc.contains("vary")) fail(file, "vary", "missing (the table of swept scenario keys)");
  const toml::table* vary = doc.get("vary")->as_table();
  if (vary == nullptr) fail(file, "vary", "expected a table of scenario keys");
  for (const auto& [key_text, node] : in_file_order(*vary)) {
    const std::string key = "vary." + key_text;
    if (const toml::array* list = node->as_array()) {
      if (list->empty()) fail(file, key, "empty list");
      SweepAxis axis{key_text, {}};
      for (std::size_t i = 0; i < list->size(); ++i)
        axis.values.push_back(number(*list->get(i), file, fmt::format("{}[{}]", key, i)));
      std::set<double> distinct(axis.values.begin(), axis.values.end());
      if (distinct.size() != axis.values.size()) fail(file, key, "a value is listed twice");
      s.axes.push_back(std::move(axis));
    } else if (const toml::table* t = node->as_table()) {
      if (!t->contains("from") || !t->contains("to"))
        fail(file, key, "a range or Latin hypercube table needs from and to");
      if (t->contains("count") || t->contains("step")) {
        s.axes.push_back({key_text, range_values(*t, file, key)});
      } else {
        check_keys(*t, {"from", "to"}, file, key);
        const double from = number(*t->get("from"), file, key + ".from");
        const double to = number(*t->get("to"), file, key + ".to");
        if (!(from < to))
          fail(file, key, fmt::format("Latin hypercube range needs from < to, got {} and {}", from,
                                      to));
        s.lhs.push_back({key_text, from, to});
      }
    } else {
      fail(file, key,
           fmt::format("expected a list of numbers, {{ from, to, count }} or {{ from, to }}, got a "
                       "{}",
                       type_name(*node)));
    }
  }
  if (s.axes.empty() && s.lhs.empty()) fail(file, "vary", "no parameter to vary");
  if (doc.contains("latin_hypercube")) {
    const toml::table* lhs = doc.get("latin_hypercube")->as_table();
    if (lhs == nullptr) fail(file, "latin_hypercube", "expected a table (samples, seed)");
    check_keys(*lhs, {"samples", "seed"}, file, "latin_hypercube");
    if (s.lhs.empty())
      fail(file, "latin_hypercube", "no [vary] key is a Latin hypercube range { from, to }");
    if (!lhs->contains("samples")) fail(file, "latin_hypercube.samples", "missing");
    const std::int64_t n = integer(*lhs->get("samples"), file, "latin_hypercube.samples");
    if (n < 1 || n > 100000)
      fail(file, "latin_hypercube.samples", fmt::format("must be in 1..100000, got {}", n));
    s.lhs_samples = static_cast<int>(n);
    if (lhs->contains("seed")) {
      const std::int64_t seed = integer(*lhs->get("seed"), file, "latin_hypercube.seed");
      if (seed < 0) fail(file, "latin_hypercube.seed", fmt::format("must be >= 0, got {}", seed));
      s.lhs_seed = static_cast<std::uint64_t>(seed);
    }
  } else if (!s.lhs.empty()) {
    fail(file, "vary." + s.lhs.front().key,
         "a Latin hypercube range { from, to } needs [latin_hypercube] samples = N");
  }
  double cases = s.lhs.empty() ? 1.0 : s.lhs_samples;
  for (const SweepAxis& a : s.axes) cases *= static_cast<double>(a.values.size());
  if (cases > 1e6) fail(file, "vary", fmt::format("{:.0f} cases, more than 1000000", cases));
  s.hash = fnv1a64(normalized(s));
  return s;
}

SweepSpec load_sweep(const std::filesystem::path& path,
                     const std::vector<std::string>& allowed_options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SweepError(fmt::format("{}: cannot read the sweep file", path.string()));
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_sweep(ss.str(), path.string(), allowed_options);
}

std::string sweep_case_id(std::size_t index) { return fmt::format("c{:04d}", index); }

std::vector<SweepCase> sweep_cases(const SweepSpec& spec) {
  // The Latin hypercube samples: samples x keys.
  const std::size_t n = spec.lhs.empty() ? 1 : static_cast<std::size_t>(spec.lhs_samples);
  std::vector<std::vector<double>> samples(n, std::vector<double>(spec.lhs.size()));
  std::uint64_t state = spec.lhs_seed;
  for (std::size_t k = 0; k < spec.lhs.size(); ++k) {
    std::vector<std::size_t> strata(n);
    for (std::size_t i = 0; i < n; ++i) strata[i] = i;
    for (std::size_t i = n; i > 1; --i) std::swap(strata[i - 1], strata[splitmix64(state) % i]);
    const SweepLhsKey& l = spec.lhs[k];
    for (std::size_t i = 0; i < n; ++i) {
      const double u = (static_cast<double>(strata[i]) + unit_uniform(state)) / n;
      samples[i][k] = l.from + (l.to - l.from) * u;
    }
  }
  std::size_t grid = 1;
  for (const SweepAxis& a : spec.axes) grid *= a.values.size();
  std::vector<SweepCase> cases;
  cases.reserve(grid * n);
  for (std::size_t g = 0; g < grid; ++g) {
    std::vector<double> point(spec.axes.size());
    std::size_t rest = g;
    for (std::size_t a = spec.axes.size(); a-- > 0;) {
      const std::size_t m = spec.axes[a].values.size();
      point[a] = spec.axes[a].values[rest % m];
      rest /= m;
    }
    for (std::size_t i = 0; i < n; ++i) {
      SweepCase c;
      c.index = cases.size();
      c.id = sweep_case_id(c.index);
      c.values = point;
      c.values.insert(c.values.end(), samples[i].begin(), samples[i].end());
      cases.push_back(std::move(c));
    }
  }
  return cases;
}

std::string sweep_number(double value) { return fmt::format("{}", value); }

std::vector<std::string> sweep_settings(const SweepSpec& spec, const SweepCase& c) {
  const std::vector<std::string> keys = spec.parameters();
  std::vector<std::string> settings;
  for (std::size_t i = 0; i < keys.size(); ++i)
    settings.push_back(keys[i] + "=" + sweep_number(c.values[i]));
  return settings;
}

bool SweepRow::completed() const {
  return status != "failed" && status != "crashed" && status != "timed_out" &&
         status != "cancelled" && !status.empty();
}

namespace {

double json_number(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return std::numeric_limits<double>::quiet_NaN();
  return it->get<double>();
}

nlohmann::ordered_json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (const char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return q + "\"";
}

std::string csv_number(double v) { return std::isfinite(v) ? sweep_number(v) : std::string(); }

}  // namespace

SweepRow sweep_row_from_result(const SweepCase& c, const nlohmann::json& result) {
  SweepRow r;
  r.id = c.id;
  r.index = c.index;
  r.values = c.values;
  r.dir = "cases/" + c.id;
  r.status = result.value("status", std::string("unknown"));
  r.feasible = result.value("feasible", false);
  r.gain_m = json_number(result, "altitude_gain_m");
  r.climb_rate_mps = json_number(result, "climb_rate_mps");
  r.tf_s = json_number(result, "tf_s");
  const double best = json_number(result, "best_start");  // 1-based in result.json
  r.best_start = std::isfinite(best) ? static_cast<int>(best) - 1 : -1;
  if (!result.value("usable", true)) r.reason = one_line(result.value("message", std::string()));
  return r;
}

nlohmann::ordered_json sweep_row_json(const SweepSpec& spec, const SweepRow& row) {
  nlohmann::ordered_json j;
  j["case"] = row.id;
  nlohmann::ordered_json params = nlohmann::ordered_json::object();
  const std::vector<std::string> keys = spec.parameters();
  for (std::size_t i = 0; i < keys.size() && i < row.values.size(); ++i)
    params[keys[i]] = row.values[i];
  j["parameters"] = params;
  j["status"] = row.status;
  j["feasible"] = row.feasible;
  j["gain_m"] = number_or_null(row.gain_m);
  j["climb_rate_mps"] = number_or_null(row.climb_rate_mps);
  j["tf_s"] = number_or_null(row.tf_s);
  j["wall_s"] = number_or_null(row.wall_s);
  j["best_start"] = row.best_start >= 0 ? nlohmann::ordered_json(row.best_start)
                                        : nlohmann::ordered_json(nullptr);
  j["reason"] = row.reason;
  j["dir"] = row.dir;
  j["worker"] = row.worker;
  j["host"] = row.host;
  return j;
}

SweepRow sweep_row_from_json(const SweepSpec& spec, const nlohmann::json& j) {
  try {
    SweepRow r;
    r.id = j.at("case").get<std::string>();
    if (r.id.size() < 2 || r.id[0] != 'c') throw SweepError("bad case id '" + r.id + "'");
    r.index = std::stoul(r.id.substr(1));
    for (const std::string& key : spec.parameters())
      r.values.push_back(j.at("parameters").at(key).get<double>());
    r.status = j.at("status").get<std::string>();
    r.feasible = j.at("feasible").get<bool>();
    r.gain_m = json_number(j, "gain_m");
    r.climb_rate_mps = json_number(j, "climb_rate_mps");
    r.tf_s = json_number(j, "tf_s");
    r.wall_s = json_number(j, "wall_s");
    const double best = json_number(j, "best_start");
    r.best_start = std::isfinite(best) ? static_cast<int>(best) : -1;
    r.reason = j.value("reason", std::string());
    r.dir = j.value("dir", "cases/" + r.id);
    r.worker = j.value("worker", -1);
    r.host = j.value("host", std::string());
    return r;
  } catch (const SweepError&) {
    throw;
  } catch (const std::exception& e) {
    throw SweepError(std::string("malformed row: ") + e.what());
  }
}

std::string sweep_csv(const SweepSpec& spec, const std::vector<SweepRow>& rows) {
  std::string csv = "case";
  for (const std::string& k : spec.parameters()) csv += "," + csv_cell(k);
  csv +=
      ",status,feasible,gain_m,climb_rate_mps,tf_s,wall_s,best_start,reason,dir,worker,host\n";
  for (const SweepRow& r : rows) {
    csv += r.id;
    for (const double v : r.values) csv += "," + sweep_number(v);
    csv += fmt::format(",{},{},{},{},{},{},{},{},{},{},{}\n", csv_cell(r.status),
                       r.feasible ? "true" : "false", csv_number(r.gain_m),
                       csv_number(r.climb_rate_mps), csv_number(r.tf_s), csv_number(r.wall_s),
                       r.best_start >= 0 ? std::to_string(r.best_start) : std::string(),
                       csv_cell(r.reason), csv_cell(r.dir), r.worker, csv_cell(r.host));
  }
  return csv;
}

nlohmann::ordered_json sweep_json(const SweepSpec& spec, const std::vector<SweepRow>& rows,
                                  std::size_t total_cases) {
  nlohmann::ordered_json j;
  j["sweep_hash"] = spec.hash;
  j["base"] = spec.base;
  j["solver"] = spec.solver;
  j["budget"] = spec.budget;
  j["starts"] = spec.starts;
  j["seed"] = spec.seed ? nlohmann::ordered_json(*spec.seed) : nlohmann::ordered_json(nullptr);
  j["parameters"] = spec.parameters();
  j["cases"] = total_cases;
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const SweepRow& r : rows) list.push_back(sweep_row_json(spec, r));
  j["rows"] = std::move(list);
  return j;
}

std::string sweep_journal_header(const SweepSpec& spec) {
  nlohmann::ordered_json h;
  h["sweep_hash"] = spec.hash;
  h["parameters"] = spec.parameters();
  return h.dump() + "\n";
}

SweepJournal read_sweep_journal(const SweepSpec& spec, const std::string& content) {
  SweepJournal journal;
  std::map<std::size_t, SweepRow> latest;
  std::istringstream in(content);
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (first) {
      first = false;
      if (j.is_object() && j.contains("sweep_hash") && j["sweep_hash"].is_string()) {
        journal.hash = j["sweep_hash"].get<std::string>();
        if (journal.hash != spec.hash) return journal;  // another sweep: rows not read
        continue;
      }
    }
    if (j.is_discarded() || !j.is_object()) {
      ++journal.ignored_lines;
      continue;
    }
    try {
      SweepRow r = sweep_row_from_json(spec, j);
      latest[r.index] = std::move(r);
    } catch (const SweepError&) {
      ++journal.ignored_lines;
    }
  }
  for (auto& [index, row] : latest) journal.rows.push_back(std::move(row));
  return journal;
}

}  // namespace updraft::studies
