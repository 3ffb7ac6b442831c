#include "sweep_output.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "command.hpp"
#include "output_folder.hpp"

namespace updraft::cli {

namespace fs = std::filesystem;

namespace {

constexpr const char* kJournal = "rows.jsonl";

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

[[noreturn]] void cannot_write(const fs::path& p, int error) {
  throw UsageError(fmt::format("cannot write {}: {}", p.string(), std::strerror(error)));
}

void write_all(int fd, const std::string& contents, const fs::path& shown) {
  std::size_t done = 0;
  while (done < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = n < 0 ? errno : EIO;
      ::close(fd);
      cannot_write(shown, error);
    }
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

void write_file_atomically(const fs::path& path, const std::string& contents) {
  static std::atomic<int> counter{0};
  const fs::path tmp = path.parent_path() / fmt::format(".{}.tmp.{}.{}", path.filename().string(),
                                                        ::getpid(), counter++);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) cannot_write(path, errno);
  write_all(fd, contents, path);
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    cannot_write(path, error);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    cannot_write(path, error);
  }
}

SweepFolderState read_sweep_folder(const fs::path& dir, const studies::SweepSpec& spec,
                                   bool check_policy) {
  if (check_policy) check_output_dir(dir.string(), "--out");
  SweepFolderState state;
  std::error_code ec;
  const fs::path journal = dir / kJournal;
  if (!fs::exists(journal, ec)) return state;
  const studies::SweepJournal j = studies::read_sweep_journal(spec, read_all(journal));
  if (j.hash != spec.hash) {
    throw UsageError(fmt::format(
        "--out: '{}' holds another sweep (hash {}; {} has hash {}): name another folder, or "
        "remove it to start over",
        dir.string(), j.hash.empty() ? "unreadable" : j.hash, spec.file, spec.hash));
  }
  state.resume = true;
  state.rows = j.rows;
  state.ignored_lines = j.ignored_lines;
  return state;
}

SweepJournalWriter::SweepJournalWriter(const fs::path& dir, const studies::SweepSpec& spec,
                                       const std::string& sweep_text, bool resume)
    : path_(dir / kJournal), spec_(spec) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw UsageError(fmt::format("cannot create {}: {}", dir.string(), ec.message()));
  write_file_atomically(dir / kOutputMark, "updraft sweep\n");
  if (!resume) {  // an empty folder, or another command's marked output: replaced
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      if (entry.path().filename() == kOutputMark) continue;
      std::error_code ignored;
      fs::remove_all(entry.path(), ignored);
    }
  }
  for (const char* sub : {"cases", "logs"}) {
    fs::create_directories(dir / sub, ec);
    if (ec) throw UsageError(fmt::format("cannot create {}: {}", (dir / sub).string(), ec.message()));
  }
  write_file_atomically(dir / "sweep.toml", sweep_text);
  if (!resume) write_file_atomically(path_, studies::sweep_journal_header(spec));
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) cannot_write(path_, errno);
}

SweepJournalWriter::~SweepJournalWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void SweepJournalWriter::append(const studies::SweepRow& row) {
  const std::string line = studies::sweep_row_json(spec_, row).dump() + "\n";
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) cannot_write(path_, n < 0 ? errno : EIO);
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd_) != 0) cannot_write(path_, errno);
}

namespace {

std::string cell(double v, const char* format = "{:.4g}") {
  return std::isfinite(v) ? fmt::format(fmt::runtime(format), v) : std::string("-");
}

std::string md_text(std::string s) {
  for (char& c : s) {
    if (c == '|') c = '/';
  }
  return s;
}

}  // namespace

std::string sweep_markdown(const studies::SweepSpec& spec,
                           const std::vector<studies::SweepRow>& rows, std::size_t total_cases,
                           double wall_s, const std::vector<std::string>& figures) {
  std::size_t completed = 0, feasible = 0, failed = 0;
  const studies::SweepRow* best = nullptr;
  double case_seconds = 0.0;
  for (const studies::SweepRow& r : rows) {
    completed += r.completed() ? 1 : 0;
    failed += r.completed() ? 0 : 1;
    case_seconds += std::isfinite(r.wall_s) ? r.wall_s : 0.0;
    if (!r.feasible || !std::isfinite(r.gain_m)) continue;
    ++feasible;
    if (best == nullptr || r.gain_m > best->gain_m) best = &r;
  }
  const std::vector<std::string> keys = spec.parameters();
  std::string md = fmt::format("# Sweep {} over {}\n\n", spec.file, spec.base);
  md += fmt::format(
      "Solver `{}`{}, {} start(s) per case, sweep hash `{}`. Each case is `updraft solve` in "
      "`cases/<case>/` (its log in `logs/<case>.log`).\n\n",
      spec.solver, spec.budget.empty() ? "" : ", budget `" + spec.budget + "`", spec.starts,
      spec.hash);
  md += "| | |\n|---|---|\n";
  md += fmt::format("| cases | {} ({} with a row) |\n", total_cases, rows.size());
  md += fmt::format("| completed | {} |\n| feasible | {} |\n| failed, crashed, timed out or cancelled | {} |\n",
                    completed, feasible, failed);
  if (best != nullptr) {
    std::string where;
    for (std::size_t i = 0; i < keys.size(); ++i)
      where += fmt::format("{}{} = {}", i ? ", " : "", keys[i], studies::sweep_number(best->values[i]));
    md += fmt::format("| best case | {}: {:.4f} m ({}) |\n", best->id, best->gain_m, where);
  } else {
    md += "| best case | none feasible |\n";
  }
  md += fmt::format("| wall time | {:.1f} s (cases: {:.1f} s of child wall time) |\n\n", wall_s,
                    case_seconds);
  for (const std::string& f : figures) {
    if (f.ends_with(".png")) md += fmt::format("![{}]({})\n\n", f.substr(0, f.size() - 4), f);
  }
  md += "| case |";
  for (const std::string& k : keys) md += " " + k + " |";
  md += " status | feasible | gain (m) | climb (m/s) | tf (s) | wall (s) | best start | reason |\n|---|";
  for (std::size_t i = 0; i < keys.size(); ++i) md += "---:|";
  md += "---|---|---:|---:|---:|---:|---:|---|\n";
  for (const studies::SweepRow& r : rows) {
    md += "| " + r.id + " |";
    for (const double v : r.values) md += " " + studies::sweep_number(v) + " |";
    md += fmt::format(" {} | {} | {} | {} | {} | {} | {} | {} |\n", r.status,
                      r.feasible ? "yes" : "no", cell(r.gain_m, "{:.4f}"),
                      cell(r.climb_rate_mps), cell(r.tf_s), cell(r.wall_s, "{:.2f}"),
                      r.best_start >= 0 ? std::to_string(r.best_start) : std::string("-"),
                      md_text(r.reason));
  }
  return md;
}

}  // namespace updraft::cli
