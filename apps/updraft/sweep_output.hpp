#pragma once
// The output folder of `updraft sweep` (docs/sweeps.md; the layout is shared with the trajectory
// library): a marked folder (kOutputMark) that a rerun of the same sweep resumes instead of
// replacing. Every row is appended to the journal DIR/rows.jsonl and fsync'ed as its case
// completes; sweep.csv, sweep.json and sweep.md are rewritten whole (temporary file, fsync,
// rename) after every row, so a kill at any instant leaves every completed row and never a
// half-written table.
//
// The folder policy, on top of output_folder.hpp's: a missing or empty folder starts a new sweep;
// a marked folder with the journal of the same sweep (the sweep file's hash) is resumed, and one
// with another sweep's journal is refused (UsageError, exit 2, nothing changed); a marked folder
// without a journal (another command's output) is replaced; an unmarked non-empty folder is
// refused (check_output_dir).

#include <filesystem>
#include <string>
#include <vector>

#include "updraft/studies/sweep.hpp"

namespace updraft::cli {

// `contents` into `path` atomically: a hidden temporary ".<name>.tmp.<pid>.<n>" beside it, every
// write checked, fsync'ed, then renamed over `path`. UsageError "cannot write PATH: why".
void write_file_atomically(const std::filesystem::path& path, const std::string& contents);

// What the folder holds when a sweep starts in it.
struct SweepFolderState {
  bool resume = false;                     // the journal of this sweep is there
  std::vector<studies::SweepRow> rows;     // its latest row of each case
  std::size_t ignored_lines = 0;           // journal lines that could not be read
};

// Reads (never writes) the folder `dir` for `spec`: UsageError naming --out if it is not a folder
// the sweep may use (above). `check_policy` false (the MPI ranks that do not write, which may look
// while rank 0 prepares the folder) reads the journal only.
SweepFolderState read_sweep_folder(const std::filesystem::path& dir, const studies::SweepSpec& spec,
                                   bool check_policy = true);

// The journal of a sweep's folder: rows appended as they complete.
class SweepJournalWriter {
 public:
  // Prepares `dir` for the sweep: creates it (and cases/, logs/), replaces a marked folder
  // without a journal, writes the mark, a copy of the sweep file (sweep.toml) and, for a new
  // sweep, the journal's header. `sweep_text`: the sweep file's contents.
  SweepJournalWriter(const std::filesystem::path& dir, const studies::SweepSpec& spec,
                     const std::string& sweep_text, bool resume);
  ~SweepJournalWriter();
  SweepJournalWriter(const SweepJournalWriter&) = delete;
  SweepJournalWriter& operator=(const SweepJournalWriter&) = delete;

  // Appends the row as one line and fsyncs the journal.
  void append(const studies::SweepRow& row);

 private:
  std::filesystem::path path_;
  const studies::SweepSpec& spec_;
  int fd_ = -1;
};

// sweep.md: the summary (cases, completed, feasible, failed, best case, wall time), the figure
// links and a table of the rows.
std::string sweep_markdown(const studies::SweepSpec& spec, const std::vector<studies::SweepRow>& rows,
                           std::size_t total_cases, double wall_s,
                           const std::vector<std::string>& figures);

}  // namespace updraft::cli
