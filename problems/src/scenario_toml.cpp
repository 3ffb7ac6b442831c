#include "scenario_toml.hpp"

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

TableReader::TableReader(const toml::table& table, std::string path, const std::string* source)
    : table_(&table), path_(std::move(path)), source_(source) {}

std::string TableReader::key_path(const std::string& key) const {
  if (key.empty()) return path_;
  return path_.empty() ? key : path_ + "." + key;
}

bool TableReader::has(const std::string& key) const { return table_->contains(key); }

void TableReader::fail(const std::string& key, const std::string& problem,
                       const std::string& got) const {
  std::string msg = *source_ + ": " + key_path(key) + ": " + problem;
  if (!got.empty()) msg += ", got " + got;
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

double TableReader::number_or(const std::string& key, double fallback) {
  return number(key).value_or(fallback);
}

double TableReader::required_number(const std::string& key) {
  const std::optional<double> v = number(key);
  if (!v) fail(key, "missing required key (a number)", "");
  return *v;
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

std::optional<bool> TableReader::boolean(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_boolean()) fail(key, "must be true or false", describe_node(*n));
  return n->as_boolean()->get();
}

std::optional<std::string> TableReader::string(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_string()) fail(key, "must be a string", describe_node(*n));
  return std::string(*n->as_string());
}

std::string TableReader::required_string(const std::string& key) {
  const std::optional<std::string> v = string(key);
  if (!v) fail(key, "missing required key (a string)", "");
  return *v;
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

std::optional<double> TableReader::angle(const std::string& base, bool rate,
                                         std::string* used_key) {
  const std::string rad = base + (rate ? "_rad_s" : "_rad");
  const std::string deg = base + (rate ? "_deg_s" : "_deg");
  if (has(rad) && has(deg)) fail(deg, "give either " + rad + " or " + deg + ", not both", "");
  if (has(rad)) {
    if (used_key) *used_key = rad;
    return number(rad);
  }
  used_.insert(rad);
  if (used_key) *used_key = deg;
  const std::optional<double> d = number(deg);
  if (!d) return std::nullopt;
  return *d * kDegree;
}

std::optional<std::vector<double>> TableReader::angles(const std::string& base, bool rate,
                                                       std::string* used_key) {
  const std::string rad = base + (rate ? "_rad_s" : "_rad");
  const std::string deg = base + (rate ? "_deg_s" : "_deg");
  if (has(rad) && has(deg)) fail(deg, "give either " + rad + " or " + deg + ", not both", "");
  if (has(rad)) {
    if (used_key) *used_key = rad;
    return numbers(rad);
  }
  used_.insert(rad);
  if (used_key) *used_key = deg;
  std::optional<std::vector<double>> d = numbers(deg);
  if (d) {
    for (double& v : *d) v *= kDegree;
  }
  return d;
}

std::optional<TableReader> TableReader::table(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_table()) fail(key, "must be a table", describe_node(*n));
  return TableReader(*n->as_table(), key_path(key), source_);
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
    out.emplace_back(*a[i].as_table(), key_path(item), source_);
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
