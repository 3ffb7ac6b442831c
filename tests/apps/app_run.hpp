#pragma once
// Helpers of the tests that run the built `updraft` binary as a subprocess (solve, bench, plot).

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace updraft::apptest {

namespace fs = std::filesystem;

inline const std::string kBinary = UPDRAFT_BINARY_DIR "/apps/updraft";

inline std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// DIR/OUT/<name> of a run in `dir`, parsed as JSON (bench.json, result.json, summary.json).
inline nlohmann::json read_output_json(const fs::path& dir, const std::string& out,
                                       const std::string& name) {
  return nlohmann::json::parse(read_text(dir / out / name));
}

inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

class ScratchDir {
 public:
  explicit ScratchDir(const std::string& tag) {
    static int counter = 0;
    path_ = fs::temp_directory_path() /
            ("updraft_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

struct RunResult {
  int code = -1;
  std::string out;
  std::string err;
};

// Runs `env updraft args...` in `cwd`; `env` is a list of NAME=VALUE assignments.
inline RunResult run_updraft(const std::vector<std::string>& args, const fs::path& cwd,
                             const std::vector<std::string>& env = {}) {
  std::string cmd = "cd " + shell_quote(cwd.string()) + " && env";
  for (const std::string& e : env) cmd += " " + shell_quote(e);
  cmd += " " + shell_quote(kBinary);
  for (const std::string& a : args) cmd += " " + shell_quote(a);
  const fs::path out = cwd / ".stdout", err = cwd / ".stderr";
  cmd += " >" + shell_quote(out.string()) + " 2>" + shell_quote(err.string());
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  fs::remove(out);
  fs::remove(err);
  return r;
}

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return static_cast<int>(i);
    }
    return -1;
  }
  double number(std::size_t row, const std::string& name) const {
    return std::strtod(rows.at(row).at(column(name)).c_str(), nullptr);
  }
};

inline CsvTable read_csv_table(const fs::path& p) {
  std::ifstream in(p);
  CsvTable t;
  std::string line, cell;
  auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::stringstream ss(l);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    return cells;
  };
  if (std::getline(in, line)) t.header = split(line);
  while (std::getline(in, line)) {
    if (!line.empty()) t.rows.push_back(split(line));
  }
  return t;
}

// The entries of `dir` (names), sorted.
inline std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) names.push_back(e.path().filename());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace updraft::apptest

// The CLI tests (namespace updraft) use these names unqualified.
namespace updraft {
using apptest::read_csv_table;
using apptest::read_text;
using apptest::run_updraft;
using apptest::RunResult;
using apptest::ScratchDir;
}  // namespace updraft
