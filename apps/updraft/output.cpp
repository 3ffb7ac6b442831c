#include "output.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "command.hpp"
#include "output_folder.hpp"

namespace updraft::cli {

namespace fs = std::filesystem;

namespace {

// The directory as users type it, normalized lexically and without a trailing separator: "x/",
// "./x/./y/." and "a/../b" become "x", "x/y" and "b"; "/" stays the root.
fs::path normal_directory(const fs::path& directory) {
  fs::path p = directory.lexically_normal();
  if (!p.has_filename() && p.has_relative_path()) p = p.parent_path();
  return p;
}

}  // namespace

OutputTransaction::OutputTransaction(fs::path directory, Mode mode)
    : directory_(normal_directory(directory)), mode_(mode) {}

OutputTransaction::~OutputTransaction() {
  if (!committed_) rollback();
}

void OutputTransaction::add(const std::string& name, std::string contents) {
  files_.emplace_back(name, std::move(contents));
}

void OutputTransaction::rollback() {
  std::error_code ec;
  for (const fs::path& p : temporaries_) fs::remove(p, ec);
  temporaries_.clear();
  // Innermost first; fs::remove leaves non-empty directories alone.
  for (auto it = created_directories_.rbegin(); it != created_directories_.rend(); ++it) {
    fs::remove(*it, ec);
  }
  created_directories_.clear();
}

void OutputTransaction::remove_other_entries() {
  std::error_code ec;
  std::vector<fs::path> others;
  for (const fs::directory_entry& e : fs::directory_iterator(directory_, ec)) {
    const std::string name = e.path().filename().string();
    bool ours = false;
    for (const auto& file : files_) ours = ours || file.first == name;
    if (!ours) others.push_back(e.path());
  }
  for (const fs::path& p : others) fs::remove_all(p, ec);
}

std::vector<fs::path> OutputTransaction::commit() {
  static std::atomic<int> counter{0};
  const std::string shown = directory_.string();
  std::error_code ec;
  const fs::file_status st = fs::status(directory_, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st)) {
      throw UsageError("output directory " + shown + " exists and is not a directory");
    }
    check_output_dir(shown, "output directory");
  } else {
    // Remember which ancestors we create, so a failure can remove them again.
    std::vector<fs::path> missing;
    for (fs::path p = fs::absolute(directory_, ec); !p.empty() && !fs::exists(p, ec);
         p = p.parent_path()) {
      missing.push_back(p);
      if (p == p.parent_path()) break;
    }
    for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
      if (!fs::create_directory(*it, ec) || ec) {
        const std::string why = ec ? ec.message() : "cannot create";
        rollback();
        throw UsageError("cannot create output directory " + shown + ": " + why);
      }
      created_directories_.push_back(*it);
    }
  }
  bool marked = false;
  for (const auto& file : files_) marked = marked || file.first == kOutputMark;
  if (!marked)
    add(kOutputMark, "updraft output folder: the next run writing here replaces it whole\n");
  try {
    for (const auto& [name, contents] : files_) {
      const fs::path temp = directory_ / fmt::format(".{}.tmp.{}.{}", name, ::getpid(), counter++);
      temporaries_.push_back(temp);
      std::ofstream out(temp, std::ios::binary | std::ios::trunc);
      if (!out) throw UsageError("cannot write " + (directory_ / name).string());
      out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
      out.close();
      if (!out) throw UsageError("cannot write " + (directory_ / name).string());
    }
    std::vector<fs::path> finals;
    for (std::size_t i = 0; i < files_.size(); ++i) {
      const fs::path final_path = directory_ / files_[i].first;
      fs::rename(temporaries_[i], final_path, ec);
      if (ec) {
        throw UsageError("cannot write " + final_path.string() + ": " + ec.message());
      }
      finals.push_back(final_path);
    }
    temporaries_.clear();
    created_directories_.clear();
    committed_ = true;
    if (mode_ == Mode::kReplace) remove_other_entries();
    return finals;
  } catch (...) {
    rollback();
    throw;
  }
}

CsvWriter::CsvWriter(const std::vector<std::string>& header) : columns_(header.size()) {
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (i) text_ += ',';
    text_ += header[i];
  }
  text_ += '\n';
}

void CsvWriter::row(const std::vector<double>& values) {
  if (values.size() != columns_) throw std::logic_error("CsvWriter: wrong number of columns");
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) text_ += ',';
    fmt::format_to(std::back_inserter(text_), "{:.17g}", values[i]);
  }
  text_ += '\n';
}

namespace {
void check_finite(const nlohmann::ordered_json& v, const std::string& path) {
  if (v.is_number_float() && !std::isfinite(v.get<double>())) {
    throw NumericalError("non-finite value in output at " + path);
  }
  if (v.is_object()) {
    for (const auto& [k, e] : v.items()) check_finite(e, path + "." + k);
  } else if (v.is_array()) {
    for (std::size_t i = 0; i < v.size(); ++i) check_finite(v[i], fmt::format("{}[{}]", path, i));
  }
}
}  // namespace

std::string json_text(const nlohmann::ordered_json& value) {
  check_finite(value, "$");
  return value.dump(2) + "\n";
}

}  // namespace updraft::cli
