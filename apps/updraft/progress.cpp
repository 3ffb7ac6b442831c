#include "progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdio>

namespace updraft::cli {

namespace {
std::atomic<Verbosity> g_verbosity{Verbosity::kNormal};
}  // namespace

Verbosity verbosity() { return g_verbosity.load(); }
void set_verbosity(Verbosity v) { g_verbosity.store(v); }

void add_verbosity_flags(CLI::App& cmd) {
  // Not CLI11's excludes(): its note would crowd the help's first column.
  const auto set = [](Verbosity v, const char* flag, const char* other) {
    if (verbosity() != Verbosity::kNormal && verbosity() != v) {
      throw CLI::ValidationError(flag, std::string("cannot be combined with ") + other);
    }
    set_verbosity(v);
  };
  cmd.add_flag_callback(
      "--quiet", [set] { set(Verbosity::kQuiet, "--quiet", "--verbose"); },
      "No progress lines or notes on stderr");
  cmd.add_flag_callback(
      "--verbose", [set] { set(Verbosity::kVerbose, "--verbose", "--quiet"); },
      "Progress lines from the start, every 0.5 s, and one line per solver iteration");
}

void print_note(const std::string& text) {
  if (verbosity() == Verbosity::kQuiet) return;
  std::fprintf(stderr, "note: %s\n", text.c_str());
  std::fflush(stderr);
}

ProgressLine::ProgressLine(std::string label)
    : label_(std::move(label)), tty_(::isatty(STDERR_FILENO) == 1) {
  if (verbosity() == Verbosity::kQuiet) {
    done_ = true;  // no thread
    return;
  }
  thread_ = std::thread([this] { loop(); });
}

void ProgressLine::record(const IterationRecord& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  last_ = r;
  have_record_ = true;
}

void ProgressLine::set_detail(std::string detail) {
  std::lock_guard<std::mutex> lock(mutex_);
  detail_ = std::move(detail);
  have_record_ = false;
}

void ProgressLine::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!thread_.joinable()) return;
    done_ = true;
  }
  wake_.notify_all();
  thread_.join();
  if (tty_ && printed_) std::fputc('\n', stderr);
}

void ProgressLine::loop() {
  const bool verbose = verbosity() == Verbosity::kVerbose;
  const auto start = std::chrono::steady_clock::now();
  const auto interval = std::chrono::milliseconds(tty_ || verbose ? 500 : 5000);
  auto next = start + (verbose ? std::chrono::milliseconds(0) : std::chrono::milliseconds(1000));
  std::unique_lock<std::mutex> lock(mutex_);
  while (!done_) {
    if (wake_.wait_until(lock, next, [this] { return done_; })) break;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::string line = fmt::format("{}: {:.1f} s", label_, elapsed);
    if (have_record_) {
      line += fmt::format(", {} iteration {}, objective {:.6g}, {} cost evals", last_.phase,
                          last_.iteration, last_.objective, last_.cost_evals);
    } else if (!detail_.empty()) {
      line += ", " + detail_;
    } else {
      line += " elapsed";
    }
    if (tty_) {
      std::fprintf(stderr, "\r%s\033[K", line.c_str());
    } else {
      std::fprintf(stderr, "%s\n", line.c_str());
    }
    std::fflush(stderr);
    printed_ = true;
    next += interval;
  }
}

}  // namespace updraft::cli
