#pragma once
// Helpers of the tests that run the built `updraft` binary as a subprocess (solve, bench, plot).

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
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

// Runs `env updraft args...` in `cwd`; `env` is a list of NAME=VALUE assignments. With
// timeout_s > 0 the run is killed after that many seconds (exit code 137: a hang fails the test
// instead of blocking it).
inline RunResult run_updraft(const std::vector<std::string>& args, const fs::path& cwd,
                             const std::vector<std::string>& env = {}, int timeout_s = 0) {
  std::string cmd = "cd " + shell_quote(cwd.string()) + " && ";
  if (timeout_s > 0) cmd += "timeout -s KILL " + std::to_string(timeout_s) + " ";
  cmd += "env";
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

// Exit code 2 and exactly one line "updraft: error: ..." on stderr containing `fragment`.
inline void expect_usage_error(const RunResult& r, const std::string& fragment) {
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.err.rfind("updraft: error: ", 0), 0u) << r.err;
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "not one line: " << r.err;
  EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
}

// Where a spawned `updraft` writes: its standard output and error (paths relative to its working
// directory, created or truncated; "/dev/null" drops them), and whether it leads a process group
// of its own (so that kill(-pid, ...) reaches the processes it starts as well).
struct SpawnOptions {
  std::string stdout_path = ".stdout";
  std::string stderr_path = ".stderr";
  bool own_process_group = false;
};

// Starts `updraft args...` in `cwd` as a child of this process and returns at once with its pid
// (negative if fork failed); the caller waits for it (waitpid). A child that cannot change to
// `cwd` or start the binary exits 127.
inline pid_t spawn_updraft(const std::vector<std::string>& args, const fs::path& cwd,
                           const SpawnOptions& options = {}) {
  std::vector<std::string> argv = {"updraft"};
  argv.insert(argv.end(), args.begin(), args.end());
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (options.own_process_group) ::setpgid(0, 0);
    if (::chdir(cwd.c_str()) != 0) ::_exit(127);
    const int out = ::open(options.stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(options.stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out, 1);
    ::dup2(err, 2);
    std::vector<char*> c;
    for (std::string& a : argv) c.push_back(a.data());
    c.push_back(nullptr);
    ::execv(kBinary.c_str(), c.data());
    ::_exit(127);
  }
  return pid;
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

// The largest SVG any figure may be (bytes): measured at most 243 kB (the static-soaring
// attitude, 750 rows of points), top views at most 118 kB (fields are one embedded raster image;
// they were 1.2-1.9 MB as thousands of polygons). docs/figures.md.
inline constexpr std::uintmax_t kMaxSvgBytes = 400'000;
inline constexpr std::uintmax_t kMaxTopViewSvgBytes = 200'000;

// What is wrong with the figure file `p` ("" = nothing): it must exist, be non-empty and be of the
// kind its extension names: a PNG (signature, then a pHYs chunk of 300 dpi = 11811 dots per metre
// in both directions), a PDF (%PDF- header) or an SVG (an XML text whose root element is <svg>,
// closed, of at most `svg_ceiling` bytes).
inline std::string figure_problem(const fs::path& p, std::uintmax_t svg_ceiling = kMaxSvgBytes) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return p.string() + ": missing";
  const std::string data = read_text(p);
  if (data.size() < 1000) return p.string() + ": " + std::to_string(data.size()) + " bytes";
  const std::string ext = p.extension().string();
  if (ext == ".png") {
    if (data.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) != 0)
      return p.string() + ": no PNG signature";
    const std::size_t at = data.find("pHYs");
    if (at == std::string::npos || at + 13 > data.size()) return p.string() + ": no pHYs chunk";
    auto u32 = [&](std::size_t i) {
      std::uint32_t v = 0;
      for (int k = 0; k < 4; ++k) v = v << 8 | static_cast<unsigned char>(data[i + k]);
      return v;
    };
    if (u32(at + 4) != 11811 || u32(at + 8) != 11811 || data[at + 12] != 1) {
      return p.string() + ": pHYs is not 300 dpi";
    }
    return "";
  }
  if (ext == ".pdf") return data.rfind("%PDF-", 0) == 0 ? "" : p.string() + ": no %PDF- header";
  if (ext == ".svg") {
    const std::size_t root = data.find("<svg");
    if (data.rfind("<?xml", 0) != 0 || root == std::string::npos ||
        data.find('<', data.find("?>") + 2) != root || data.find("</svg>") == std::string::npos) {
      return p.string() + ": not an SVG document";
    }
    if (data.size() > svg_ceiling) {
      return p.string() + ": " + std::to_string(data.size()) + " bytes, more than " +
             std::to_string(svg_ceiling);
    }
    return "";
  }
  return p.string() + ": not a figure extension";
}

inline bool has_gnuplot() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

}  // namespace updraft::apptest

// The CLI tests (namespace updraft) use these names unqualified.
namespace updraft {
using apptest::read_csv_table;
using apptest::read_text;
using apptest::run_updraft;
using apptest::RunResult;
using apptest::ScratchDir;
}  // namespace updraft
