#include "output.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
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

constexpr const char* kStagingTag = ".updraft-tmp.";

std::atomic<int>& temporary_counter() {
  static std::atomic<int> counter{0};
  return counter;
}

// The pid of a hidden temporary of this program (".<name>.updraft-tmp.<pid>.<n>" folders,
// ".<name>.tmp.<pid>.<n>" files), 0 for any other name.
pid_t temporary_owner(const std::string& name) {
  if (name.size() < 2 || name[0] != '.') return 0;
  std::size_t tag = name.rfind(kStagingTag);
  std::size_t digits =
      tag == std::string::npos ? std::string::npos : tag + std::strlen(kStagingTag);
  if (tag == std::string::npos) {
    tag = name.rfind(".tmp.");
    if (tag == std::string::npos || tag == 0) return 0;
    digits = tag + 5;
  }
  const std::size_t dot = name.find('.', digits);
  if (dot == std::string::npos || dot == digits || dot + 1 >= name.size()) return 0;
  long pid = 0;
  for (std::size_t i = digits; i < dot; ++i) {
    if (name[i] < '0' || name[i] > '9' || pid > 4194304) return 0;
    pid = pid * 10 + (name[i] - '0');
  }
  for (std::size_t i = dot + 1; i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9') return 0;
  }
  return static_cast<pid_t>(pid);
}

// Removes the hidden temporaries in `folder` whose process is gone (a killed run's).
void remove_stale_temporaries(const fs::path& folder) {
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const pid_t pid = temporary_owner(it->path().filename().string());
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(pid, 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to ask)
    std::error_code ignored;
    fs::remove_all(it->path(), ignored);
  }
}

// Writes `contents` to a new file `path`, checking every write and the close; throws UsageError
// naming `shown` and the system's reason.
void write_file(const fs::path& path, const std::string& contents, const fs::path& shown) {
  const auto fail = [&shown](int error) {
    return UsageError(fmt::format("cannot write {}: {}", shown.string(), std::strerror(error)));
  };
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throw fail(errno);
  std::size_t done = 0;
  while (done < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = n < 0 ? errno : ENOSPC;
      ::close(fd);
      throw fail(error);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) throw fail(errno);
}

// Whether `dir` is the working directory or one of its ancestors (it cannot be swapped).
bool holds_working_directory(const fs::path& dir) {
  std::error_code ec;
  const fs::path cwd = fs::current_path(ec);
  if (ec) return true;
  const fs::path rel = cwd.lexically_relative(dir);
  return !rel.empty() && *rel.begin() != "..";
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
  for (const fs::path& p : temporaries_) fs::remove_all(p, ec);
  temporaries_.clear();
  // Innermost first; fs::remove leaves non-empty directories alone.
  for (auto it = created_directories_.rbegin(); it != created_directories_.rend(); ++it) {
    fs::remove(*it, ec);
  }
  created_directories_.clear();
}

bool OutputTransaction::in_set(const std::string& name) const {
  return std::any_of(files_.begin(), files_.end(),
                     [&name](const auto& f) { return f.first == name; });
}

std::vector<fs::path> OutputTransaction::commit() {
  const std::string shown = directory_.string();
  std::error_code ec;
  const fs::file_status st = fs::status(directory_, ec);
  const bool exists = fs::exists(st);
  fs::path target;
  try {
    if (exists) {
      if (!fs::is_directory(st)) {
        throw UsageError("output directory " + shown + " exists and is not a directory");
      }
      check_output_dir(shown, "output directory");
      target = fs::canonical(directory_, ec);  // a symlink to a directory: its target
      if (ec) throw UsageError("cannot use output directory " + shown + ": " + ec.message());
    } else {
      // Remember which ancestors we create, so a failure can remove them again; the directory
      // itself appears complete, by rename.
      target = fs::absolute(directory_, ec);
      std::vector<fs::path> missing;
      for (fs::path p = target.parent_path(); !p.empty() && !fs::exists(p, ec);
           p = p.parent_path()) {
        missing.push_back(p);
        if (p == p.parent_path()) break;
      }
      for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
        if (!fs::create_directory(*it, ec) || ec) {
          const std::string why = ec ? ec.message() : "cannot create";
          throw UsageError("cannot create output directory " + shown + ": " + why);
        }
        created_directories_.push_back(*it);
      }
    }
    const bool marked = std::any_of(files_.begin(), files_.end(),
                                    [](const auto& f) { return f.first == kOutputMark; });
    if (!marked) {
      add(kOutputMark, "updraft output folder: the next run writing here replaces it whole\n");
    }
    remove_stale_temporaries(target.parent_path());
    if (exists) remove_stale_temporaries(target);
    if (!commit_by_swap(target, exists)) {
      if (!exists) {
        if (!fs::create_directory(target, ec) || ec) {
          throw UsageError("cannot create output directory " + shown + ": " +
                           (ec ? ec.message() : std::string("cannot create")));
        }
        created_directories_.push_back(target);
      }
      commit_in_place(target);
    }
  } catch (...) {
    rollback();
    throw;
  }
  std::vector<fs::path> finals;
  for (const auto& [name, contents] : files_) finals.push_back(directory_ / name);
  temporaries_.clear();
  created_directories_.clear();
  committed_ = true;
  return finals;
}

bool OutputTransaction::commit_by_swap(const fs::path& target, bool target_exists) {
  std::error_code ec;
  // The working directory cannot be swapped, a directory the user may not write is not replaced.
  if (target_exists && (holds_working_directory(target) || ::access(target.c_str(), W_OK) != 0)) {
    return false;
  }
  const fs::path staging =
      target.parent_path() / fmt::format(".{}{}{}.{}", target.filename().string(), kStagingTag,
                                         ::getpid(), temporary_counter()++);
  if (!fs::create_directory(staging, ec) || ec) return false;  // e.g. a read-only parent
  temporaries_.push_back(staging);
  for (const auto& [name, contents] : files_) {
    write_file(staging / name, contents, directory_ / name);
  }
  if (!target_exists) {
    if (::rename(staging.c_str(), target.c_str()) != 0) {
      throw UsageError(
          fmt::format("cannot write {}: {}", directory_.string(), std::strerror(errno)));
    }
    temporaries_.clear();
    return true;
  }
  // kAdd keeps the files that are not the new set's: hard links into the new folder. kReplace
  // keeps nothing: the previous folder goes whole.
  for (fs::directory_iterator it(target, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const fs::file_status s = it->symlink_status(ec);
    if (in_set(name) || temporary_owner(name) > 0) {
      // Only files are replaced: a directory under a name of the set stays, so no swap.
      if (in_set(name) && fs::is_directory(s)) ec = std::make_error_code(std::errc::is_a_directory);
      if (ec) break;
      continue;
    }
    if (mode_ == Mode::kReplace) continue;
    if (fs::is_symlink(s)) {
      fs::copy_symlink(it->path(), staging / name, ec);
    } else if (fs::is_regular_file(s)) {
      fs::create_hard_link(it->path(), staging / name, ec);
    } else {
      ec = std::make_error_code(std::errc::is_a_directory);
    }
    if (ec) break;
  }
  if (!ec) fs::permissions(staging, fs::status(target, ec).permissions(), ec);
  if (ec ||
      ::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) != 0) {
    std::error_code ignored;
    fs::remove_all(staging, ignored);
    temporaries_.pop_back();
    return false;
  }
  // `staging` now holds the previous set.
  fs::remove_all(staging, ec);
  temporaries_.clear();
  return true;
}

void OutputTransaction::commit_in_place(const fs::path& target) {
  std::vector<fs::path> written;
  for (const auto& [name, contents] : files_) {
    const fs::path temp =
        target / fmt::format(".{}.tmp.{}.{}", name, ::getpid(), temporary_counter()++);
    temporaries_.push_back(temp);
    write_file(temp, contents, directory_ / name);
    written.push_back(temp);
  }
  for (std::size_t i = 0; i < files_.size(); ++i) {
    const fs::path final_path = directory_ / files_[i].first;
    if (::rename(written[i].c_str(), (target / files_[i].first).c_str()) != 0) {
      throw UsageError(
          fmt::format("cannot write {}: {}", final_path.string(), std::strerror(errno)));
    }
  }
  temporaries_.clear();
  if (mode_ == Mode::kAdd) return;
  // kReplace: every other entry of the previous folder goes.
  std::error_code ec;
  std::vector<fs::path> stale;
  for (fs::directory_iterator it(target, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const bool ours = std::any_of(files_.begin(), files_.end(),
                                  [&name](const auto& f) { return f.first == name; });
    if (!ours) stale.push_back(it->path());
  }
  for (const fs::path& p : stale) fs::remove_all(p, ec);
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
