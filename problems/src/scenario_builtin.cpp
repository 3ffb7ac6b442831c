// The builtin scenarios (embedded at build time) and loading a scenario by id or file path.

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "scenario_toml.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft {

namespace {

std::string read_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(std::filesystem::status(path, ec))) {
    std::string ids;
    for (const auto& id : builtin_scenario_ids()) ids += (ids.empty() ? "" : ", ") + id;
    throw ScenarioError(path +
                        ": cannot open scenario file (not a file, nor a built-in id: " + ids + ")");
  }
  return read_input_file(path, "scenario file");
}

}  // namespace

std::vector<std::string> builtin_scenario_ids() {
  std::vector<std::string> ids;
  for (const auto& e : scenario_detail::embedded_scenarios()) ids.emplace_back(e.id);
  return ids;
}

const std::string& builtin_scenario_text(const std::string& id) {
  static const std::vector<std::pair<std::string, std::string>> texts = [] {
    std::vector<std::pair<std::string, std::string>> t;
    for (const auto& e : scenario_detail::embedded_scenarios()) t.emplace_back(e.id, e.text);
    return t;
  }();
  for (const auto& [k, v] : texts) {
    if (k == id) return v;
  }
  throw ScenarioError("unknown builtin scenario '" + id + "'");
}

std::string read_input_file(const std::string& path, const std::string& kind) {
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(st))
    throw ScenarioError(path + ": cannot open " + kind + " (no such file)");
  const std::string limit = std::to_string(kMaxInputFileBytes >> 20) + " MiB";
  if (!std::filesystem::is_regular_file(st)) {
    throw ScenarioError(path + ": not a regular file (a " + kind +
                        " must be a regular file of at most " + limit + ")");
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw ScenarioError(path + ": cannot read " + kind + " (" + ec.message() + ")");
  if (size > kMaxInputFileBytes) {
    throw ScenarioError(path + ": " + kind + " too large (" + std::to_string(size) +
                        " bytes; at most " + limit + ")");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ": cannot open " + kind);
  // Read at most one byte beyond the measured size: a file that grew meanwhile is refused.
  std::string text(static_cast<std::size_t>(size) + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw ScenarioError(path + ": cannot read " + kind);
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > size) throw ScenarioError(path + ": " + kind + " changed while being read");
  return text;
}

Scenario load_scenario(const std::string& id_or_path) {
  for (const auto& e : scenario_detail::embedded_scenarios()) {
    if (id_or_path == e.id) return parse_scenario(e.text, std::string("builtin:") + e.id);
  }
  return parse_scenario(read_file(id_or_path), id_or_path);
}

}  // namespace updraft
