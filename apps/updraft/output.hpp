#pragma once
// Output helpers shared by the subcommands: an all-or-nothing writer for a set of files in one
// directory, and CSV / JSON formatting.
//
// OutputTransaction writes every file to a temporary name in the target directory and renames them
// into place only when all were written; on any failure the temporaries are removed, directories it
// created are removed again, and UsageError (exit 2) is thrown. The directory is taken as users
// type it: lexically normalized, without a trailing separator ("x/", "./x/./y/.", "a/../b"). No
// fsync: crash durability is not a goal, a half-written file under the final name is.
//
// The folder policy is output_folder.hpp's: commit() refuses a non-empty folder that updraft did
// not write, writes the mark file kOutputMark, and in the kReplace mode removes every other entry
// of the folder once the new files are in place (the folder then holds this run's files only).
// kAdd keeps the other entries: for files added to a run's folder (figures, a bench's partial
// results).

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
  void remove_other_entries();  // kReplace, after a commit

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
