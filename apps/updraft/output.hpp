#pragma once
// Output helpers shared by the subcommands: an all-or-nothing writer for a run's set of files in
// one directory, and CSV / JSON formatting.
//
// OutputTransaction makes the directory hold either the new run's complete set or the previous
// set untouched, never a mix, even if the process is killed at any instant:
// - the folder policy is output_folder.hpp's: commit() refuses a non-empty folder that updraft did
//   not write (no mark file kOutputMark) and writes kOutputMark into every set;
// - the whole set is written into a hidden sibling folder ".<dir>.updraft-tmp.<pid>.<n>", every
//   write and close checked (a full or read-only disk: UsageError "cannot write DIR/NAME: No space
//   left on device", exit 2, nothing changed);
// - a new directory is that folder renamed into place; an existing one is swapped with it in one
//   atomic rename (renameat2 RENAME_EXCHANGE), and the previous folder is then removed whole:
//   in the kReplace mode the directory holds this run's files only. kAdd is for files added to a
//   run's folder (figures): the other files of the folder are hard-linked into the new one first,
//   so they stay;
// - where no swap is possible (the directory is the working directory, the parent is not
//   writable, the file system cannot exchange; with kAdd, the folder holds a subdirectory), the
//   files are written as hidden temporaries inside the directory and renamed one by one, then
//   (kReplace) every other entry is removed;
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
  enum class Mode { kReplace, kAdd };
  explicit OutputTransaction(std::filesystem::path directory, Mode mode = Mode::kReplace);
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
  bool in_set(const std::string& name) const;

  std::filesystem::path directory_;
  Mode mode_;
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
