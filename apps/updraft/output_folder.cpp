#include "output_folder.hpp"

#include <fmt/format.h>

#include <filesystem>

#include "command.hpp"

namespace updraft::cli {

std::string portable_name(const std::string& text) {
  std::string s;
  for (const char c : text) {
    const bool keep = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '.' || c == '_' || c == '-';
    s += keep ? c : c == ':' ? '-' : c == ',' ? '.' : '_';
  }
  return s;
}

std::string default_output_dir(const std::string& name) { return "out/" + portable_name(name); }

std::string default_output_dir(const std::string& name, const std::vector<std::string>& settings) {
  std::string dir = default_output_dir(name);
  if (!settings.empty()) dir += "-" + settings_hash(settings);  // hexadecimal: already portable
  return dir;
}

std::string settings_hash(const std::vector<std::string>& items) {
  std::uint32_t h = 2166136261u;
  for (const std::string& item : items) {
    for (const char c : item + '\n') {
      h ^= static_cast<unsigned char>(c);
      h *= 16777619u;
    }
  }
  return fmt::format("{:08x}", h);
}

std::vector<std::string> given_option_values(const CLI::App& cmd,
                                             const std::vector<std::string>& names) {
  std::vector<std::string> items;
  for (const std::string& name : names) {
    const CLI::Option* option = cmd.get_option_no_throw(name);
    if (option == nullptr || option->count() == 0) continue;
    if (option->results().empty()) items.push_back(name);  // a flag
    for (const std::string& value : option->results()) items.push_back(name + "=" + value);
  }
  return items;
}

void check_output_dir(const std::string& dir, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(dir, ec);
  if (!fs::exists(st)) return;
  if (!fs::is_directory(st)) {
    throw UsageError(fmt::format("{}: '{}' exists and is not a directory", what, dir));
  }
  if (fs::is_empty(dir, ec) || fs::exists(fs::path(dir) / kOutputMark, ec)) return;
  throw UsageError(fmt::format(
      "{}: '{}' is a non-empty folder that updraft did not write; name a new or empty folder", what,
      dir));
}

}  // namespace updraft::cli
