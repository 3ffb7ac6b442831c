#include "plot.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>

#include "command.hpp"

extern char** environ;

namespace updraft::cli {

namespace fs = std::filesystem;

namespace {

// Points per inch of the vector terminals' font sizes (PostScript points).
constexpr double kPointsPerInch = 72.0;
constexpr int kFontPoints = 9;

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw UsageError(fmt::format("{}: cannot be written", p.string()));
}

bool executable(const fs::path& p) {
  return ::access(p.c_str(), X_OK) == 0 && !fs::is_directory(p);
}

class TempDirectory {
 public:
  TempDirectory() {
    std::string pattern = (fs::temp_directory_path() / "updraft-plot-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw UsageError(fmt::format("cannot create a temporary directory for the figures: {}",
                                   std::strerror(errno)));
    }
    path_ = pattern;
  }
  ~TempDirectory() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string first_error_line(const std::string& log) {
  std::stringstream ss(log);
  std::string line, best;
  while (std::getline(ss, line)) {
    if (line.find_first_not_of(" \t^") == std::string::npos) continue;
    if (best.empty()) best = line;
    if (line.find("rror") != std::string::npos || line.find("line ") != std::string::npos) {
      best = line;
      break;
    }
  }
  return best.empty() ? "no output" : best;
}

// The terminal of one format at the figure's size: the PNG at kPngDotsPerInch with fonts and
// lines scaled to match the PDF.
std::string terminal_line(const std::string& format, double width_in, double height_in) {
  const char* common = "noenhanced background rgb 'white'";
  if (format == "png") {
    const double scale = kPngDotsPerInch / kPointsPerInch;
    return fmt::format(
        "set terminal pngcairo size {},{} font 'Sans,{}' fontscale {:.4f} linewidth {:.4f} "
        "pointscale {:.4f} {}\n",
        static_cast<int>(width_in * kPngDotsPerInch), static_cast<int>(height_in * kPngDotsPerInch),
        kFontPoints, scale, scale, scale, common);
  }
  if (format == "pdf") {
    return fmt::format("set terminal pdfcairo size {:.3f}in,{:.3f}in font 'Sans,{}' {}\n", width_in,
                       height_in, kFontPoints, common);
  }
  return fmt::format("set terminal svg size {},{} dynamic font 'Sans,{}' {}\n",
                     static_cast<int>(width_in * kPointsPerInch),
                     static_cast<int>(height_in * kPointsPerInch), kFontPoints, common);
}

// The style every figure starts from: Okabe-Ito line types, a light grid, opaque key.
std::string style_lines() {
  const char* colours[] = {palette::kBlue,   palette::kVermillion, palette::kGreen,
                           palette::kOrange, palette::kPurple,     palette::kSkyBlue,
                           palette::kBlack,  palette::kYellow};
  std::string s = "reset\nset encoding utf8\n";
  for (int i = 0; i < 8; ++i) {
    s += fmt::format("set linetype {} lc rgb '{}' lw 1.5 pt {} ps 0.8\n", i + 1, colours[i], i + 5);
  }
  s += "set linetype cycle 8\n";
  s += "set grid lc rgb '#d9d9d9' lw 0.5\nset key opaque box lc rgb '#bbbbbb'\n";
  s += "set style textbox opaque noborder\n";
  return s;
}

std::uint32_t crc32(const std::string& bytes, std::size_t begin, std::size_t end) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = begin; i < end; ++i) {
    c = table[(c ^ static_cast<unsigned char>(bytes[i])) & 0xFFu] ^ (c >> 8);
  }
  return c ^ 0xFFFFFFFFu;
}

void append_u32(std::string& s, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) s += static_cast<char>((v >> shift) & 0xFFu);
}

}  // namespace

void FigureSet::add_data(const std::string& name, std::string text) {
  data_.push_back({name, std::move(text)});
}

void FigureSet::add_figure(const std::string& name, std::string body, double width_in,
                           double height_in) {
  figures_.push_back({name, std::move(body), width_in, height_in});
}

std::vector<std::string> FigureSet::figure_files() const {
  std::vector<std::string> names;
  for (const Figure& f : figures_) {
    for (const char* format : kFigureFormats) names.push_back(f.name + "." + format);
  }
  return names;
}

std::string FigureSet::script() const {
  std::string gp = fmt::format(
      "# {}\n# Generated by updraft; run 'gnuplot {}' in this directory to re-render.\n",
      description_, script_name_);
  if (!setup_.empty()) gp += "reset\n" + setup_;
  for (const Figure& f : figures_) {
    gp += fmt::format("\n# ---- {} ----\n", f.name);
    for (const char* format : kFigureFormats) {
      gp += style_lines();
      gp += terminal_line(format, f.width_in, f.height_in);
      gp += fmt::format("set output {}\n", gnuplot_quoted(f.name + "." + format));
      gp += f.body;
      gp += "unset multiplot\nset output\n";
    }
  }
  return gp;
}

std::string gnuplot_quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q += "''";
    } else if (c >= 0 && c < ' ') {
      q += ' ';  // one line of the script
    } else {
      q += c;
    }
  }
  return q + "'";
}

int run_gnuplot(const std::string& program, const fs::path& dir, const std::string& script,
                const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());
  std::vector<std::string> args = {program, script};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    if (rc == ENOENT) {
      throw UsageError(
          fmt::format("cannot run '{}': not installed (install gnuplot-nox, or set "
                      "UPDRAFT_GNUPLOT to the gnuplot program)",
                      program));
    }
    throw NumericalError(fmt::format("cannot run '{}': {}", program, std::strerror(rc)));
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw NumericalError(fmt::format("waiting for '{}' failed", program));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string find_gnuplot() {
  const char* env = std::getenv("UPDRAFT_GNUPLOT");
  const std::string program = env && *env ? env : "gnuplot";
  if (program.find('/') != std::string::npos) {
    if (!executable(program)) {
      throw UsageError(fmt::format(
          "cannot run '{}' (from UPDRAFT_GNUPLOT): not installed or not executable", program));
    }
    return program;
  }
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "");
  std::string entry;
  while (std::getline(ss, entry, ':')) {
    if (!entry.empty() && executable(fs::path(entry) / program)) return program;
  }
  throw UsageError(fmt::format(
      "cannot run '{}': not installed (not on PATH; install gnuplot-nox, or set UPDRAFT_GNUPLOT "
      "to the gnuplot program)",
      program));
}

std::string png_with_resolution(const std::string& png, int dots_per_inch) {
  static const std::string kSignature("\x89PNG\r\n\x1a\n", 8);
  constexpr std::size_t kIhdrEnd = 8 + 4 + 4 + 13 + 4;  // signature, IHDR length, type, data, CRC
  if (png.size() < kIhdrEnd || png.compare(0, 8, kSignature) != 0 ||
      png.compare(12, 4, "IHDR") != 0 || png.find("pHYs") != std::string::npos) {
    return png;
  }
  const auto per_metre = static_cast<std::uint32_t>(dots_per_inch / 0.0254 + 0.5);
  std::string chunk;
  append_u32(chunk, 9);
  chunk += "pHYs";
  append_u32(chunk, per_metre);
  append_u32(chunk, per_metre);
  chunk += '\x01';  // unit: metre
  append_u32(chunk, crc32(chunk, 4, chunk.size()));
  return png.substr(0, kIhdrEnd) + chunk + png.substr(kIhdrEnd);
}

std::vector<FigureFile> render_figure_set(const FigureSet& set) {
  const std::string program = find_gnuplot();
  TempDirectory tmp;
  const std::string script = set.script();
  for (const FigureFile& d : set.data()) write_file(tmp.path() / d.name, d.bytes);
  write_file(tmp.path() / set.script_name(), script);
  const fs::path log = tmp.path() / ".gnuplot.log";
  const int code = run_gnuplot(program, tmp.path(), set.script_name(), log);
  if (code != 0) {
    throw NumericalError(fmt::format("gnuplot ('{}') failed with exit code {}: {}", program, code,
                                     first_error_line(read_file(log))));
  }
  std::vector<FigureFile> files;
  for (const std::string& name : set.figure_files()) {
    std::error_code ec;
    if (fs::file_size(tmp.path() / name, ec) == 0 || ec) {
      throw NumericalError(fmt::format("gnuplot ('{}') exited 0 but did not write {}: {}", program,
                                       name, first_error_line(read_file(log))));
    }
    std::string bytes = read_file(tmp.path() / name);
    if (name.ends_with(".png")) bytes = png_with_resolution(bytes, kPngDotsPerInch);
    files.push_back({name, std::move(bytes)});
  }
  for (const FigureFile& d : set.data()) files.push_back(d);
  files.push_back({set.script_name(), script});
  return files;
}

std::vector<std::string> add_figures(OutputTransaction& files, const FigureSet& set) {
  std::vector<std::string> names;
  try {
    for (FigureFile& f : render_figure_set(set)) {
      names.push_back(f.name);
      files.add(f.name, std::move(f.bytes));
    }
  } catch (const std::exception& e) {
    std::cerr << "updraft: note: no figures: " << e.what() << "\n";
    return {};
  }
  return names;
}

}  // namespace updraft::cli
