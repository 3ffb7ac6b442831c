#include "plot_map.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "command.hpp"

namespace updraft::cli {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

// The plot elements of one series in a 2-D plot or a map-view splot (z = 0).
std::string xy(bool map, const std::string& using_xy) { return using_xy + (map ? ":(0)" : ""); }

}  // namespace

HorizontalWind horizontal_wind(const WindField& wind) {
  HorizontalWind w;
  for (const WindComponent& c : wind.components()) {
    if (const auto* g = std::get_if<WindGradient>(&c)) {
      return {true, true, g->direction_rad, g->h_min_m, g->h_max_m, g->w_min_mps, g->w_max_mps};
    }
    if (const auto* u = std::get_if<UniformWind>(&c); u && !w.present && u->speed_mps > 0.0) {
      w = {true, false, u->direction_rad, 0.0, 0.0, u->speed_mps, u->speed_mps};
    }
  }
  return w;
}

// Wz on a grid over the whole wind field at the path's mean altitude (blocks of constant x).
std::string wind_grid(const WindField& wind, const std::string& id, TopView& g) {
  const Extent& e = g.extent;
  const double span = std::max(e.x1 - e.x0, e.y1 - e.y0);
  constexpr int kCells = 100;  // along the longer side: one raster image in every format
  const int nx = std::max(20, static_cast<int>(kCells * (e.x1 - e.x0) / span));
  const int ny = std::max(20, static_cast<int>(kCells * (e.y1 - e.y0) / span));
  std::string text =
      fmt::format("# x y Wz (m/s) of scenario {} at h = {:.6g} m, t = 0\n", id, g.h_m);
  g.wz_min = std::numeric_limits<double>::infinity();
  g.wz_max = -g.wz_min;
  for (int i = 0; i <= nx; ++i) {
    const double x = e.x0 + (e.x1 - e.x0) * i / nx;
    for (int j = 0; j <= ny; ++j) {
      const double y = e.y0 + (e.y1 - e.y0) * j / ny;
      const double wz = wind.evaluate<double>(Eigen::Vector3d(x, y, g.h_m), 0.0).velocity(2);
      if (!std::isfinite(wz)) {
        throw NumericalError(
            fmt::format("the wind Wz is not finite at ({:.4g}, {:.4g}, {:.4g})", x, y, g.h_m));
      }
      g.wz_min = std::min(g.wz_min, wz);
      g.wz_max = std::max(g.wz_max, wz);
      text += fmt::format("{:.8g} {:.8g} {:.6g}\n", x, y, wz);
    }
    text += "\n";
  }
  g.field = g.wz_max - g.wz_min > 1e-6;
  return text;
}

// Arrows along the path: 8 positions, each a short vector along the local direction.
std::string direction_arrows(const std::vector<double>& x, const std::vector<double>& y,
                             double length) {
  std::string text = "# x y dx dy: the flight direction\n";
  const std::size_t n = x.size();
  if (n < 3) return text;
  for (int j = 1; j < 8; ++j) {
    const std::size_t k = std::clamp<std::size_t>(n * j / 8, 1, n - 2);
    const double dx = x[k + 1] - x[k - 1], dy = y[k + 1] - y[k - 1];
    const double norm = std::hypot(dx, dy);
    if (!(norm > 0.0)) continue;
    text += fmt::format("{:.8g} {:.8g} {:.6g} {:.6g}\n", x[k], y[k], length * dx / norm,
                        length * dy / norm);
  }
  return text;
}

std::string top_view_body(const TopView& g) {
  const Extent& e = g.extent;
  const bool map = g.field;
  const HorizontalWind& hw = g.wind;
  std::string gp = fmt::format(
      "set title {}\nset xlabel 'x (m)'\nset ylabel 'y (m)'\nset size ratio -1\n"
      "set xrange [{:.6g}:{:.6g}]\nset yrange [{:.6g}:{:.6g}]\n"
      "set key horizontal maxrows 2 samplen 1.5 at screen 0.5, screen 0.115 center center\n"
      "set bmargin 6\n",
      two_line_title(g.content, g.details), e.x0, e.x1, e.y0, e.y1);
  if (g.thermal_centres.size() > 1) {
    for (std::size_t i = 0; i < g.thermal_centres.size(); ++i) {
      gp += fmt::format(
          "set label {} 'thermal {}' at first {:.6g},{:.6g}{} center front offset "
          "0,1.2 font ',8'\n",
          10 + i, i + 1, g.thermal_centres[i][0], g.thermal_centres[i][1], map ? ",0" : "");
    }
  }
  if (hw.present) {
    const double span = std::max(e.x1 - e.x0, e.y1 - e.y0);
    const double len = 0.12 * span;
    const double cx = e.x1 - 0.1 * (e.x1 - e.x0), cy = e.y1 - 0.08 * (e.y1 - e.y0);
    const double dx = std::cos(hw.direction_rad) * len, dy = std::sin(hw.direction_rad) * len;
    const std::string z = map ? ",0" : "";
    gp += fmt::format(
        "set arrow 1 from first {:.6g},{:.6g}{} to first {:.6g},{:.6g}{} front head filled size "
        "screen 0.02,25 lw 2.5 lc rgb '{}'\n",
        cx - dx / 2, cy - dy / 2, z, cx + dx / 2, cy + dy / 2, z, palette::kBlack);
    const std::string text =
        hw.gradient ? fmt::format(
                          "toward {:.0f}°, {:.3g} m/s at h ≤ {:.3g} m to {:.3g} m/s at h ≥ "
                          "{:.3g} m",
                          hw.direction_rad * kDeg, hw.w_min, hw.h_min, hw.w_max, hw.h_max)
                    : fmt::format("toward {:.0f}°, {:.3g} m/s", hw.direction_rad * kDeg, hw.w_min);
    gp += fmt::format("set label 1 {} at screen 0.5, screen 0.025 center front font ',8'\n",
                      gnuplot_quoted("horizontal wind (arrow, top right): " + text));
  }
  std::vector<std::string> items;
  if (map) {
    const double m = std::max({std::abs(g.wz_min), std::abs(g.wz_max), 1e-6});
    gp += fmt::format(
        "set view map\nset contour base\nset cntrparam levels auto 6\n"
        "set cntrlabel onecolor format '%.2g' start 20 interval 400 font ',7'\n"
        "set palette defined {}\nset cbrange [{:.6g}:{:.6g}]\nset cblabel 'Wz (m/s), > 0 rising'\n",
        kDivergingPalette, -m, m);
    const std::string grid = gnuplot_quoted(g.grid_file);
    items.push_back(grid + " using 1:2:3 with image nocontour notitle");
    items.push_back(fmt::format("{} using 1:2:3 with lines nosurface lc rgb '{}' lw 0.7 notitle",
                                grid, palette::kGrey));
    items.push_back(grid + " using 1:2:3 with labels nosurface boxed notitle");
  }
  const std::string nc = map ? " nocontour" : "";
  const std::string& path = g.path_file;
  items.push_back(fmt::format("'{}' using {} with lines{} lw 2 lc rgb '{}' title 'path'", path,
                              xy(map, "2:3"), nc, palette::kBlack));
  if (g.plans) {
    items.push_back(
        fmt::format("'plans.dat' using {} with lines{} dt 2 lw 1.5 lc rgb '{}' title 'plans "
                    "({:.3g} s horizon)'",
                    xy(map, "3:4"), nc, palette::kSkyBlue, g.horizon_s));
  }
  for (const TopView::Item& item : g.extra_items) {
    items.push_back(fmt::format("{}{} using {} with {}{} {}", gnuplot_quoted(item.file),
                                item.every.empty() ? "" : " every " + item.every,
                                xy(map, item.using_xy), item.kind, nc, item.rest));
  }
  items.push_back(fmt::format(
      "'arrows.dat' using 1:2:{}3:4{} with vectors{} head filled size screen 0.012,25 lw 1.5 lc "
      "rgb '{}' notitle",
      map ? "(0):" : "", map ? ":(0)" : "", nc, palette::kBlack));
  items.push_back(
      fmt::format("'{}' every ::0::0 using {} with points{} pt 7 ps 1.6 lc rgb '{}' title 'start'",
                  path, xy(map, "2:3"), nc, palette::kGreen));
  items.push_back(
      fmt::format("'{0}' every ::{1}::{1} using {2} with points{3} pt 6 ps 2.2 lw 2 lc rgb '{4}' "
                  "title 'end'",
                  path, g.last, xy(map, "2:3"), nc, palette::kVermillion));
  gp += (map ? "splot " : "plot ") + join_plot_items(items);
  return gp;
}
std::vector<std::array<double, 2>> thermal_centres(const WindField& wind) {
  std::vector<std::array<double, 2>> centres;
  for (const WindComponent& c : wind.components()) {
    if (const auto* a = std::get_if<AllenThermal>(&c))
      centres.push_back({a->x_center_m, a->y_center_m});
    if (const auto* t = std::get_if<CosineThermal>(&c))
      centres.push_back({t->x_center_m, t->y_center_m});
  }
  return centres;
}

double top_view_height_in(const Extent& e) {
  const double aspect = (e.y1 - e.y0) / (e.x1 - e.x0);
  return std::clamp(1.9 + 5.0 * aspect, 3.5, 7.5);
}

}  // namespace updraft::cli
