#pragma once
// Pieces shared by the figure builders (plot_flight.cpp, plot_studies.cpp): titles, plot lists,
// the diverging map of wind fields and the extent of a wind field's thermals.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <variant>
#include <vector>

#include "plot.hpp"
#include "updraft/problems/wind.hpp"

namespace updraft::cli {

// Blue (sink) - white (0) - vermillion (lift), for a cbrange symmetric about 0.
inline constexpr const char* kDivergingPalette = "(0 '#0072B2', 0.5 '#FFFFFF', 1 '#D55E00')";

// A two-line gnuplot title: what the figure shows, then the run it shows (a double-quoted string;
// backslashes, quotes, backquotes and control characters of the texts are neutralized).
inline std::string two_line_title(const std::string& content, const std::string& details) {
  auto escape = [](const std::string& s) {
    std::string out;
    for (char c : s) {
      if (c == '\\' || c == '"') {
        out += '\\';
        out += c;
      } else if (c == '`') {
        out += '\'';
      } else if (c >= 0 && c < ' ') {
        out += ' ';
      } else {
        out += c;
      }
    }
    return out;
  };
  if (details.empty()) return "\"" + escape(content) + "\"";
  return "\"" + escape(content) + "\\n" + escape(details) + "\"";
}

// "a, \\\n     b, ...\n": the elements of one plot / splot command.
inline std::string join_plot_items(const std::vector<std::string>& items) {
  std::string s;
  for (std::size_t i = 0; i < items.size(); ++i) s += (i ? ", \\\n     " : "") + items[i];
  return s + "\n";
}

// The most rows a figure's time histories plot: longer flights are thinned (every stride-th row
// and the last), which keeps the vector formats compact.
inline constexpr std::size_t kMaxPlotRows = 1500;
inline std::size_t plot_stride(std::size_t rows, std::size_t max_rows) {
  return rows <= max_rows ? 1 : (rows + max_rows - 1) / max_rows;
}

// A horizontal box (m).
struct Extent {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  void add(double x, double y) {
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  // Widens by `fraction` of the larger side on every side, and to at least `min_side` per side.
  void pad(double fraction, double min_side) {
    const double m = fraction * std::max(x1 - x0, y1 - y0);
    x0 -= m, x1 += m, y0 -= m, y1 += m;
    for (double* lo : {&x0, &y0}) {
      double* hi = lo == &x0 ? &x1 : &y1;
      const double grow = 0.5 * std::max(0.0, min_side - (*hi - *lo));
      *lo -= grow, *hi += grow;
    }
  }
};

// Where a thermal's updraft and its ring of sink lie: an Allen thermal is zero beyond about
// 1.3 r2, a cosine thermal beyond rg^2 = 3 rT^2; other components have no horizontal extent.
inline void add_thermal_extent(const WindComponent& w, Extent& e) {
  if (const auto* a = std::get_if<AllenThermal>(&w)) {
    const double r = 1.6 * a->outer_radius_m;
    e.add(a->x_center_m - r, a->y_center_m - r);
    e.add(a->x_center_m + r, a->y_center_m + r);
  } else if (const auto* c = std::get_if<CosineThermal>(&w)) {
    const double r = 1.15 * std::sqrt(3.0) * c->radius_m;
    const double rx = r / c->ellipticity, ry = r * c->ellipticity;
    e.add(c->x_center_m - rx, c->y_center_m - ry);
    e.add(c->x_center_m + rx, c->y_center_m + ry);
  }
}

}  // namespace updraft::cli
