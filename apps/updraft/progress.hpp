#pragma once
// Progress on stderr and the --quiet / --verbose flags every running subcommand takes.
//
// A ProgressLine reports a run that lasts longer than a second: from then on, a line
// "<label>: <elapsed> s[, <detail>]" every 0.5 s, rewritten in place on a terminal, or every 5 s as
// separate lines otherwise. --verbose starts it at once and prints every 0.5 s everywhere;
// --quiet silences it and the notes (errors and results are still printed).

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include "updraft/solvers/solver.hpp"

namespace CLI {
class App;
}

namespace updraft::cli {

enum class Verbosity { kQuiet, kNormal, kVerbose };

// The process's verbosity, as --quiet / --verbose set it (default kNormal).
Verbosity verbosity();
void set_verbosity(Verbosity v);

// Registers --quiet and --verbose on `cmd` (mutually exclusive); they set verbosity() when parsed.
void add_verbosity_flags(CLI::App& cmd);

// A note on stderr ("note: ..."), unless --quiet.
void print_note(const std::string& text);

class ProgressLine {
 public:
  explicit ProgressLine(std::string label);
  ~ProgressLine() { stop(); }
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  // The latest solver iteration, shown as the detail.
  void record(const IterationRecord& r);
  // A detail of the caller's own ("3/26 rows"), replacing any iteration record.
  void set_detail(std::string detail);
  // Ends the line (idempotent); called by the destructor.
  void stop();

 private:
  void loop();

  std::string label_;
  bool tty_;
  std::mutex mutex_;
  std::condition_variable wake_;
  IterationRecord last_;
  bool have_record_ = false;
  std::string detail_;
  bool done_ = false;
  bool printed_ = false;
  std::thread thread_;
};

}  // namespace updraft::cli
