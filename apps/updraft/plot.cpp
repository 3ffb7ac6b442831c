#include "plot.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "command.hpp"
#include "input_files.hpp"
#include "updraft/problems/closed_cycle.hpp"

extern char** environ;

namespace updraft::cli {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFigureNames[] = {"top_view", "altitude_wind", "bank_lift"};
constexpr const char* kFormats[] = {"png", "svg"};

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TrajectoryColumns read_trajectory(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw UsageError(
        fmt::format("{}: no such file (expected the trajectory.csv written by "
                    "'updraft simulate' or 'updraft solve')",
                    path.string()));
  }
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw UsageError(fmt::format("{}: cannot be read ({})", path.string(), ec.message()));
  if (size > kMaxInputFileBytes) {
    throw UsageError(fmt::format("{}: too large ({} bytes; at most {} MiB)", path.string(), size,
                                 kMaxInputFileBytes >> 20));
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in || in.bad()) throw UsageError(fmt::format("{}: cannot be read", path.string()));
  return parse_trajectory_csv(text.str(), path.string());
}

// Details for the titles from result.json (solve) or summary.json (simulate).
std::string describe_run(const fs::path& dir) {
  for (const char* name : {"result.json", "summary.json"}) {
    const fs::path p = dir / name;
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) continue;
    if (const auto details = describe_run_json(read_file(p))) return *details;
  }
  return dir.filename().string();
}

// A gnuplot single-quoted string.
std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

bool executable(const fs::path& p) {
  return ::access(p.c_str(), X_OK) == 0 && !fs::is_directory(p);
}

class TempDirectory {
 public:
  explicit TempDirectory(const fs::path& parent) {
    std::string pattern = (parent / ".updraft-plot-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw UsageError(fmt::format("{}: cannot create a temporary directory: {}", parent.string(),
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

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw UsageError(fmt::format("{}: cannot be written", p.string()));
}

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

std::string terminal_lines(const std::string& format, const std::string& figure) {
  std::string s;
  if (format == "png") {
    s += "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
         "  set terminal pngcairo size 1000,750 noenhanced font 'Sans,11' background rgb 'white'\n"
         "} else {\n"
         "  set terminal png size 1000,750 noenhanced background rgb 'white'\n"
         "}\n";
  } else {
    s += "set terminal svg size 1000,750 noenhanced font 'Sans,12' background rgb 'white'\n";
  }
  s += fmt::format("set output {}\n", quoted(figure + "." + format));
  return s;
}

// One column of path.dat plotted against time in one panel.
struct TimePanel {
  const char* ylabel;
  int column;
  const char* color;
};

// A figure of two stacked panels sharing the time axis (upper without an x label).
std::string two_panels_against_time(const std::string& format, const std::string& figure,
                                    const std::string& title, const TimePanel& upper,
                                    const TimePanel& lower) {
  std::string gp = terminal_lines(format, figure);
  gp += fmt::format("set multiplot layout 2,1 title {}\n", quoted(title));
  gp += fmt::format(
      "set key off\nset ylabel '{}'\nunset xlabel\n"
      "plot 'path.dat' using 1:{} with lines lw 2 lc rgb '{}'\n"
      "set xlabel 'time t (s)'\nset ylabel '{}'\n"
      "plot 'path.dat' using 1:{} with lines lw 2 lc rgb '{}'\n"
      "unset multiplot\nset output\nreset\nset grid\nset autoscale xfix\n",
      upper.ylabel, upper.column, upper.color, lower.ylabel, lower.column, lower.color);
  return gp;
}

}  // namespace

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

std::vector<fs::path> render_figures(const fs::path& dir, const Scenario* scenario) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw UsageError(
        fmt::format("{}: not a directory (expected the output directory of "
                    "'updraft simulate' or 'updraft solve')",
                    dir.string()));
  }
  const TrajectoryColumns c = read_trajectory(dir / "trajectory.csv");
  const std::string program = find_gnuplot();
  const std::string title = describe_run(dir);
  const std::size_t n = c.t.size();

  // Path data: t x y h Wz phi(deg) CL.
  std::string path_data = "# t x y h Wz phi_deg CL (from trajectory.csv)\n";
  double h_mean = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    path_data +=
        fmt::format("{:.10g} {:.10g} {:.10g} {:.10g} {:.10g} {:.10g} {:.10g}\n", c.t[k], c.x[k],
                    c.y[k], c.h[k], c.wz[k], c.phi[k] * 180.0 / std::numbers::pi, c.cl[k]);
    h_mean += c.h[k] / static_cast<double>(n);
  }

  // Wind grid at the mean altitude: a square around the path, 25% margin, at least 20 m wide.
  const auto [xmin, xmax] = std::minmax_element(c.x.begin(), c.x.end());
  const auto [ymin, ymax] = std::minmax_element(c.y.begin(), c.y.end());
  const double cx = 0.5 * (*xmin + *xmax), cy = 0.5 * (*ymin + *ymax);
  const double half = std::max(10.0, 0.625 * std::max(*xmax - *xmin, *ymax - *ymin));
  constexpr int kGrid = 101;
  std::string grid_data;
  double wz_min = 0.0, wz_max = 0.0;
  if (scenario != nullptr) {
    ClosedCycleModel exact;
    exact.wind = scenario->wind;
    const WindField wind = with_wind_smoothing(exact, 0.0).wind;
    grid_data =
        fmt::format("# x y Wz (m/s) of scenario {} at h = {:.6g} m, t = 0\n", scenario->id, h_mean);
    for (int i = 0; i < kGrid; ++i) {
      const double x = cx - half + 2.0 * half * i / (kGrid - 1);
      for (int j = 0; j < kGrid; ++j) {
        const double y = cy - half + 2.0 * half * j / (kGrid - 1);
        const Eigen::Vector3d r(x, y, h_mean);
        const double wz = wind.evaluate<double>(r, 0.0).velocity(2);
        if (!std::isfinite(wz)) {
          throw NumericalError(
              fmt::format("the wind Wz is not finite at ({:.4g}, {:.4g}, {:.4g})", x, y, h_mean));
        }
        wz_min = std::min(wz_min, wz);
        wz_max = std::max(wz_max, wz);
        grid_data += fmt::format("{:.10g} {:.10g} {:.10g}\n", x, y, wz);
      }
      grid_data += "\n";
    }
  }

  // The script: relative file names, run in (and kept beside) the figures.
  std::string gp = fmt::format(
      "# Figures of {} (generated by updraft plot; run 'gnuplot plot.gp' in this directory)\n"
      "set encoding utf8\nset grid\n",
      title);
  for (const char* format : kFormats) {
    // (1) Top view over the vertical wind.
    gp += terminal_lines(format, "top_view");
    gp += fmt::format("set title {}\n", quoted("Top view: " + title));
    gp += "set xlabel 'x (m)'\nset ylabel 'y (m)'\nset size ratio -1\nset key top left opaque\n";
    if (scenario != nullptr) {
      const double m = std::max({std::abs(wz_min), std::abs(wz_max), 1e-6});
      gp += fmt::format(
          "set view map\nset pm3d map interpolate 1,1\nset contour base\n"
          "set cntrparam levels 12\nunset clabel\n"
          "set palette defined (-1 '#2166ac', 0 '#f7f7f7', 1 '#b2182b')\n"
          "set cbrange [{:.6g}:{:.6g}]\n"
          "set cblabel {}\n"
          "set xrange [{:.6g}:{:.6g}]\nset yrange [{:.6g}:{:.6g}]\n"
          "splot 'wind_wz_grid.dat' using 1:2:3 with pm3d nocontours notitle, \\\n"
          "      'wind_wz_grid.dat' using 1:2:3 with lines nosurface lc rgb '#555555' "
          "notitle, \\\n"
          "      'path.dat' using 2:3:(0) with lines nocontours lw 2.5 lc rgb 'black' "
          "title 'path', \\\n"
          "      'path.dat' every ::0::0 using 2:3:(0) with points nocontours pt 7 ps 1.6 "
          "lc rgb '#1b9e77' title 'start'\n",
          -m, m, quoted(fmt::format("Wz (m/s) at h = {:.1f} m (mean)", h_mean)), cx - half,
          cx + half, cy - half, cy + half);
      gp += "unset view\nunset pm3d\nunset contour\nunset colorbox\n";
    } else {
      gp +=
          "plot 'path.dat' using 2:3 with lines lw 2.5 lc rgb 'black' title 'path', \\\n"
          "     'path.dat' every ::0::0 using 2:3 with points pt 7 ps 1.6 lc rgb '#1b9e77' "
          "title 'start'\n";
    }
    gp +=
        "set output\nunset title\nset size noratio\nset autoscale\nreset\nset grid\n"
        "set autoscale xfix\n";

    // (2) Altitude and vertical wind against time; (3) bank angle and lift coefficient.
    gp += two_panels_against_time(format, "altitude_wind", title, {"altitude h (m)", 4, "#1f78b4"},
                                  {"vertical wind Wz (m/s)", 5, "#e31a1c"});
    gp +=
        two_panels_against_time(format, "bank_lift", title, {"bank angle phi (deg)", 6, "#33a02c"},
                                {"lift coefficient CL", 7, "#6a3d9a"});
  }

  TempDirectory tmp(dir);
  write_file(tmp.path() / "path.dat", path_data);
  if (scenario != nullptr) write_file(tmp.path() / "wind_wz_grid.dat", grid_data);
  write_file(tmp.path() / "plot.gp", gp);
  const fs::path log = tmp.path() / "gnuplot.log";
  const int code = run_gnuplot(program, tmp.path(), "plot.gp", log);
  if (code != 0) {
    throw NumericalError(fmt::format("gnuplot ('{}') failed with exit code {}: {}", program, code,
                                     first_error_line(read_file(log))));
  }
  std::vector<std::string> names;
  for (const char* figure : kFigureNames) {
    for (const char* format : kFormats) names.push_back(fmt::format("{}.{}", figure, format));
  }
  for (const std::string& name : names) {
    if (fs::file_size(tmp.path() / name, ec) == 0 || ec) {
      throw NumericalError(fmt::format("gnuplot ('{}') exited 0 but did not write {}: {}", program,
                                       name, first_error_line(read_file(log))));
    }
  }
  std::vector<fs::path> figures;
  std::vector<std::string> moves = names;
  moves.push_back("path.dat");
  moves.push_back("plot.gp");
  if (scenario != nullptr) moves.push_back("wind_wz_grid.dat");
  for (const std::string& name : moves) {
    fs::rename(tmp.path() / name, dir / name, ec);
    if (ec) {
      throw UsageError(
          fmt::format("{}: cannot be written: {}", (dir / name).string(), ec.message()));
    }
  }
  for (const std::string& name : names) figures.push_back(dir / name);
  return figures;
}

}  // namespace updraft::cli
