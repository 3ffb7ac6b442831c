#include "scenario_toml.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>

namespace updraft::scenario_detail {

std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, res.ptr);
}

namespace {
std::string one_line(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  return s;
}
}  // namespace

std::string describe_node(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string: {
      std::string s(1, '"');
      s.append(one_line(std::string(*node.as_string())));
      s.push_back('"');
      return s;
    }
    case toml::node_type::integer:
      return std::to_string(node.as_integer()->get());
    case toml::node_type::floating_point: {
      const double v = node.as_floating_point()->get();
      std::string s = format_number(v);
      // Show that the file holds a float even when it is integral ("200.0").
      if (std::isfinite(v) && s.find_first_of(".e") == std::string::npos) s += ".0";
      return s;
    }
    case toml::node_type::boolean:
      return node.as_boolean()->get() ? "true" : "false";
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    default:
      return "a date/time";
  }
}

namespace {

std::string join_path(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

// The other unit's spelling of an angle key ("bank_max_deg" for "bank_max_rad"), or "".
std::string other_angle_spelling(const std::string& key) {
  const auto ends_with = [&](const std::string& suffix) {
    return key.size() > suffix.size() &&
           key.compare(key.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  for (const auto& [from, to] : {std::pair{"_rad_s", "_deg_s"}, std::pair{"_deg_s", "_rad_s"},
                                 std::pair{"_rad", "_deg"}, std::pair{"_deg", "_rad"}}) {
    const std::string suffix(from);
    if (ends_with(suffix)) return key.substr(0, key.size() - suffix.size()) + to;
  }
  return "";
}

// Tables that select one of several forms: stated at all, they replace the base's whole.
bool replaced_whole(const std::string& path) {
  return path == "closed_cycle.guess.phi" || path == "closed_cycle.guess.CL";
}

void collect_values(const toml::node& node, const std::string& path,
                    std::vector<std::string>* out) {
  if (const toml::table* t = node.as_table()) {
    for (const auto& [k, v] : *t) collect_values(v, join_path(path, std::string(k.str())), out);
  } else {
    out->push_back(path);
  }
}

void merge_into(toml::table& into, const toml::table& over, const std::string& path,
                std::set<std::string>& stated) {
  for (const auto& [k, v] : over) {
    const std::string key(k.str());
    const std::string key_path = join_path(path, key);
    toml::table* into_table = into[key].as_table();
    const toml::table* over_table = v.as_table();
    if (into_table && over_table && !(replaced_whole(key_path) && !over_table->empty())) {
      merge_into(*into_table, *over_table, key_path, stated);
      continue;
    }
    if (const std::string other = other_angle_spelling(key); !other.empty()) into.erase(other);
    into.insert_or_assign(key, v);
    std::vector<std::string> values;
    collect_values(v, key_path, &values);
    stated.insert(values.begin(), values.end());
  }
}

}  // namespace

toml::table merge_over_base(const toml::table& base, const toml::table& over,
                            std::vector<std::string>* inherited, std::set<std::string>* stated) {
  toml::table merged = base;
  merge_into(merged, over, "", *stated);
  std::vector<std::string> values;
  collect_values(merged, "", &values);
  const std::size_t first = inherited->size();
  for (const std::string& v : values) {
    if (!stated->count(v)) inherited->push_back(v);
  }
  // In the order the base's file writes them (a table's keys are held sorted).
  const auto line = [&base](const std::string& path) {
    const toml::node* n = toml::at_path(base, path).node();
    return n ? n->source().begin.line : 0u;
  };
  std::stable_sort(
      inherited->begin() + static_cast<std::ptrdiff_t>(first), inherited->end(),
      [&line](const std::string& a, const std::string& b) { return line(a) < line(b); });
  return merged;
}

bool ReaderContext::is_inherited(const std::string& key_path) const {
  if (inherited.empty()) return false;
  // The path itself or a prefix ending before '.' or '[' (a table or array holding it).
  for (std::size_t end = key_path.size(); end != 0;) {
    if (inherited.count(key_path.substr(0, end))) return true;
    const std::size_t cut = key_path.find_last_of(".[", end - 1);
    if (cut == std::string::npos) break;
    end = cut;
  }
  // A table: every value in it.
  const std::string prefix = key_path + ".";
  const auto under = [&prefix](const std::set<std::string>& set) {
    const auto it = set.lower_bound(prefix);
    return it != set.end() && it->rfind(prefix, 0) == 0;
  };
  return !key_path.empty() && under(inherited) && !under(stated);
}

TableReader::TableReader(const toml::table& table, std::string path, const ReaderContext* context)
    : table_(&table), path_(std::move(path)), context_(context) {}

std::string TableReader::key_path(const std::string& key) const {
  if (key.empty()) return path_;
  return path_.empty() ? key : path_ + "." + key;
}

bool TableReader::has(const std::string& key) const { return table_->contains(key); }

void TableReader::fail(const std::string& key, const std::string& problem,
                       const std::string& got) const {
  const std::string at = key_path(key);
  std::string msg = context_->source + ": " + at + ": " + problem;
  if (!got.empty()) msg += ", got " + got;
  if (context_->is_inherited(at)) msg += " (from base " + context_->base + ")";
  throw ScenarioError(one_line(msg));
}

const toml::node* TableReader::get(const std::string& key) {
  used_.insert(key);
  return table_->get(key);
}

std::optional<double> TableReader::number(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  double v = 0.0;
  if (n->is_integer()) {
    v = static_cast<double>(n->as_integer()->get());
  } else if (n->is_floating_point()) {
    v = n->as_floating_point()->get();
  } else {
    fail(key, "must be a number", describe_node(*n));
  }
  if (!std::isfinite(v)) fail(key, "must be finite", describe_node(*n));
  return v;
}

double TableReader::required_number(const std::string& key) {
  return present(number(key), key, "a number");
}

std::optional<int> TableReader::integer(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_integer()) fail(key, "must be an integer", describe_node(*n));
  const int64_t v = n->as_integer()->get();
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
    fail(key, "is out of the integer range", describe_node(*n));
  }
  return static_cast<int>(v);
}

int TableReader::required_integer(const std::string& key) {
  return present(integer(key), key, "an integer");
}

std::optional<bool> TableReader::boolean(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_boolean()) fail(key, "must be true or false", describe_node(*n));
  return n->as_boolean()->get();
}

bool TableReader::required_boolean(const std::string& key) {
  return present(boolean(key), key, "true or false");
}

std::optional<std::string> TableReader::string(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_string()) fail(key, "must be a string", describe_node(*n));
  return std::string(*n->as_string());
}

std::string TableReader::required_string(const std::string& key) {
  return present(string(key), key, "a string");
}

std::optional<std::vector<double>> TableReader::numbers(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_array()) fail(key, "must be an array of numbers", describe_node(*n));
  std::vector<double> out;
  const toml::array& a = *n->as_array();
  for (std::size_t i = 0; i < a.size(); ++i) {
    const toml::node& e = a[i];
    const std::string item = key + "[" + std::to_string(i) + "]";
    double v = 0.0;
    if (e.is_integer()) {
      v = static_cast<double>(e.as_integer()->get());
    } else if (e.is_floating_point()) {
      v = e.as_floating_point()->get();
    } else {
      fail(item, "must be a number", describe_node(e));
    }
    if (!std::isfinite(v)) fail(item, "must be finite", describe_node(e));
    out.push_back(v);
  }
  return out;
}

namespace {
constexpr double kDegree = std::numbers::pi / 180.0;
}

std::string TableReader::angle_key(const std::string& base, bool rate, std::string* used_key,
                                   bool* in_degrees) {
  const std::string rad = base + (rate ? "_rad_s" : "_rad");
  const std::string deg = base + (rate ? "_deg_s" : "_deg");
  if (has(rad) && has(deg)) fail(deg, "give either " + rad + " or " + deg + ", not both", "");
  *in_degrees = !has(rad);
  if (*in_degrees) used_.insert(rad);
  const std::string& key = *in_degrees ? deg : rad;
  if (used_key) *used_key = key;
  return key;
}

std::optional<double> TableReader::angle(const std::string& base, bool rate,
                                         std::string* used_key) {
  bool in_degrees = false;
  const std::optional<double> v = number(angle_key(base, rate, used_key, &in_degrees));
  if (!v || !in_degrees) return v;
  return *v * kDegree;
}

std::optional<std::vector<double>> TableReader::angles(const std::string& base, bool rate,
                                                       std::string* used_key) {
  bool in_degrees = false;
  std::optional<std::vector<double>> v = numbers(angle_key(base, rate, used_key, &in_degrees));
  if (v && in_degrees) {
    for (double& x : *v) x *= kDegree;
  }
  return v;
}

double TableReader::required_angle(const std::string& base, bool rate, std::string* used_key) {
  const std::optional<double> v = angle(base, rate, used_key);
  if (!v) {
    fail(base + (rate ? "_rad_s" : "_rad"),
         "missing required key (or " + base + (rate ? "_deg_s" : "_deg") + ")", "");
  }
  return *v;
}

std::optional<TableReader> TableReader::table(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_table()) fail(key, "must be a table", describe_node(*n));
  return TableReader(*n->as_table(), key_path(key), context_);
}

TableReader TableReader::required_table(const std::string& key) {
  std::optional<TableReader> t = table(key);
  if (!t) fail(key, "missing required table", "");
  return *t;
}

std::optional<std::vector<TableReader>> TableReader::table_array(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_array())
    fail(key, "must be an array of tables ([[" + key_path(key) + "]])", describe_node(*n));
  std::vector<TableReader> out;
  const toml::array& a = *n->as_array();
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string item = key + "[" + std::to_string(i) + "]";
    if (!a[i].is_table()) fail(item, "must be a table", describe_node(a[i]));
    out.emplace_back(*a[i].as_table(), key_path(item), context_);
  }
  return out;
}

void TableReader::finish() const {
  for (const auto& [k, v] : *table_) {
    const std::string key(k.str());
    if (!used_.count(key)) fail(key, "unknown key", describe_node(v));
  }
}

}  // namespace updraft::scenario_detail
