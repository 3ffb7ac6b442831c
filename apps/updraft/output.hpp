#pragma once
// Output helpers shared by the subcommands: an all-or-nothing writer for a run's set of files in
// one directory, and CSV / JSON formatting.
//
// OutputTransaction makes the directory hold either the new run's complete set or the previous
// set untouched, never a mix, even if the process is killed at any instant:
// - the whole set is written into a hidden sibling folder ".<dir>.updraft-tmp.<pid>.<n>", every
//   write and close checked (a full or read-only disk: UsageError "cannot write DIR/NAME: No space
//   left on device", exit 2, nothing changed);
// - a new directory is that folder renamed into place; an existing one is swapped with it in one
//   atomic rename (renameat2 RENAME_EXCHANGE) after the files of the directory that are not part
//   of the previous set were hard-linked into it, and the previous set is then removed;
// - the previous set is the new set's names, and with a trajectory.csv every file derived from a
//   run (trajectory.csv, result.json, summary.json, the figures *.png and *.svg, path.dat, plot.gp,
//   wind_wz_grid.dat, wind_grid.dat), with a bench.* file the bench's four (bench.json, bench.csv,
//   bench.md, bench.partial.json); other files in the directory are kept;
// - where no swap is possible (the directory is the working directory or holds a subdirectory,
//   the parent is not writable, the file system cannot exchange), the files are written as hidden
//   temporaries inside the directory and renamed one by one;
// - hidden temporaries left by a killed run (whose process is gone) are removed by the next
//   commit into the same directory.
// The directory is taken as users type it: lexically normalized, without a trailing separator
// ("x/", "./x/./y/.", "a/../b"); a symlink to a directory is followed (the target is written).
// No fsync: crash durability is not a goal, a half-written file under a final name is.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace updraft::cli {

class OutputTransaction {
 public:
  explicit OutputTransaction(std::filesystem::path directory);
  ~OutputTransaction();
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;

  // Queues a file (name relative to the directory) with its full contents.
  void add(const std::string& name, std::string contents);
  // Creates the directory if needed, writes and renames all files. Returns the final paths.
  std::vector<std::filesystem::path> commit();

  const std::filesystem::path& directory() const { return directory_; }

 private:
  void rollback();
  // The set swapped in through a hidden sibling folder; false if no swap is possible there.
  bool commit_by_swap(const std::filesystem::path& target, bool target_exists);
  // The files renamed into `target` one by one.
  void commit_in_place(const std::filesystem::path& target);
  bool in_previous_set(const std::string& name) const;

  std::filesystem::path directory_;
  std::vector<std::pair<std::string, std::string>> files_;
  std::vector<std::filesystem::path> temporaries_;
  std::vector<std::filesystem::path> created_directories_;  // innermost last
  bool committed_ = false;
};

// CSV text with a header line and rows of doubles at full precision (%.17g, round-trip exact).
class CsvWriter {
 public:
  explicit CsvWriter(const std::vector<std::string>& header);
  void row(const std::vector<double>& values);
  const std::string& text() const { return text_; }

 private:
  std::size_t columns_;
  std::string text_;
};

// JSON text (2-space indent, trailing newline). Throws NumericalError on non-finite numbers, which
// JSON cannot represent.
std::string json_text(const nlohmann::ordered_json& value);

}  // namespace updraft::cli
