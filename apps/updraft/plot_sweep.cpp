#include "plot_sweep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "plot_style.hpp"

namespace updraft::cli {

namespace {

// Yellow - green - blue (Okabe-Ito): a sequential map for the gain, light for low.
constexpr const char* kGainPalette = "(0 '#F0E442', 0.5 '#009E73', 1 '#0072B2')";

// Half the distance from each value to its nearest neighbour (the cell of a grid point).
std::map<double, double> half_widths(const std::vector<double>& values) {
  std::vector<double> v(values.begin(), values.end());
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  std::map<double, double> h;
  for (std::size_t i = 0; i < v.size(); ++i) {
    double d = std::numeric_limits<double>::infinity();
    if (i > 0) d = std::min(d, v[i] - v[i - 1]);
    if (i + 1 < v.size()) d = std::min(d, v[i + 1] - v[i]);
    if (!std::isfinite(d)) d = std::max(0.05 * std::abs(v[i]), 0.5);
    h[v[i]] = 0.5 * d;
  }
  return h;
}

// One point of a map: the best feasible gain of the cases there (NaN: none feasible).
struct MapPoint {
  double x = 0.0, y = 0.0, gain = std::numeric_limits<double>::quiet_NaN();
  bool feasible = false;
};

std::vector<MapPoint> map_points(const std::vector<studies::SweepRow>& rows, std::size_t px,
                                 std::size_t py) {
  std::map<std::pair<double, double>, MapPoint> at;
  for (const studies::SweepRow& r : rows) {
    MapPoint& p = at[{r.values[px], r.values[py]}];
    p.x = r.values[px];
    p.y = r.values[py];
    if (r.feasible && std::isfinite(r.gain_m) && (!p.feasible || r.gain_m > p.gain)) {
      p.feasible = true;
      p.gain = r.gain_m;
    }
  }
  std::vector<MapPoint> points;
  for (const auto& [k, p] : at) points.push_back(p);
  return points;
}

// The body of a two-parameter gain map (without title and plot size).
std::string map_body(const studies::SweepSpec& spec, const std::vector<studies::SweepRow>& rows,
                     std::size_t px, std::size_t py, bool grid, const std::string& stem,
                     FigureSet& set, bool colorbox) {
  const std::vector<std::string> keys = spec.parameters();
  const std::vector<MapPoint> points = map_points(rows, px, py);
  std::vector<double> xs, ys;
  for (const MapPoint& p : points) xs.push_back(p.x), ys.push_back(p.y);
  const std::map<double, double> hx = half_widths(xs), hy = half_widths(ys);
  std::string feasible = "# x y gain_m half_width_x half_width_y (feasible)\n";
  std::string infeasible = "# x y half_width_x half_width_y (no feasible case)\n";
  std::size_t nf = 0, ni = 0;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const MapPoint& p : points) {
    const double wx = grid ? hx.at(p.x) : 0.0, wy = grid ? hy.at(p.y) : 0.0;
    x0 = std::min(x0, p.x - wx), x1 = std::max(x1, p.x + wx);
    y0 = std::min(y0, p.y - wy), y1 = std::max(y1, p.y + wy);
    if (p.feasible) {
      feasible += fmt::format("{} {} {} {} {}\n", p.x, p.y, p.gain, wx, wy);
      ++nf;
    } else {
      infeasible += fmt::format("{} {} {} {}\n", p.x, p.y, wx, wy);
      ++ni;
    }
  }
  if (!grid) {  // a margin around scattered samples
    const double mx = 0.05 * std::max(x1 - x0, 1e-9), my = 0.05 * std::max(y1 - y0, 1e-9);
    x0 -= mx, x1 += mx, y0 -= my, y1 += my;
  }
  set.add_data(stem + "_feasible.dat", feasible);
  set.add_data(stem + "_infeasible.dat", infeasible);
  std::vector<std::string> items;
  const std::string f = gnuplot_quoted(stem + "_feasible.dat");
  const std::string i = gnuplot_quoted(stem + "_infeasible.dat");
  if (nf > 0) {
    items.push_back(grid ? fmt::format("{} using 1:2:4:5:3 with boxxyerror fs solid 1.0 noborder "
                                       "lc palette notitle",
                                       f)
                         : fmt::format("{} using 1:2:3 with points pt 7 ps 2.2 lc palette notitle",
                                       f));
    items.push_back(fmt::format(
        "{} using 1:2 with points pt 7 ps 0.5 lc rgb '{}' title 'case (feasible)'", f,
        palette::kBlack));
  }
  if (ni > 0) {
    if (grid) {
      items.push_back(fmt::format(
          "{} using 1:2:3:4 with boxxyerror fs solid 1.0 noborder lc rgb '#D9D9D9' notitle", i));
    }
    items.push_back(fmt::format(
        "{} using 1:2 with points pt 2 ps 1.4 lw 2 lc rgb '{}' title 'infeasible or failed'", i,
        palette::kVermillion));
  }
  return fmt::format(
      "set palette defined {}\nset cblabel 'altitude gain (m)'\n{}"
      "set xlabel {}\nset ylabel {}\nset xrange [{}:{}]\nset yrange [{}:{}]\n"
      "{}plot {}",
      kGainPalette, colorbox ? "" : "unset colorbox\n", gnuplot_quoted(keys[px]),
      gnuplot_quoted(keys[py]), x0, x1, y0, y1,
      "unset key\n", join_plot_items(items));
}

std::string details(const studies::SweepSpec& spec, std::size_t rows) {
  return fmt::format("{}, {}{}, {} start(s), {} cases", spec.base, spec.solver,
                     spec.budget.empty() ? "" : " (" + spec.budget + ")", spec.starts, rows);
}

}  // namespace

FigureSet sweep_figures(const studies::SweepSpec& spec,
                        const std::vector<studies::SweepRow>& rows) {
  FigureSet set("Figures of the sweep " + spec.file + " (updraft sweep)");
  set.set_script_name("sweep.gp");
  const std::vector<std::string> keys = spec.parameters();
  if (rows.empty()) return set;
  if (keys.size() == 1) {
    std::string feasible = "# value gain_m (feasible)\n", other = "# value gain_m (infeasible)\n";
    std::size_t nf = 0, no = 0, missing = 0;
    std::vector<const studies::SweepRow*> sorted;
    for (const studies::SweepRow& r : rows) sorted.push_back(&r);
    std::sort(sorted.begin(), sorted.end(),
              [](const auto* a, const auto* b) { return a->values[0] < b->values[0]; });
    for (const studies::SweepRow* r : sorted) {
      if (r->feasible && std::isfinite(r->gain_m)) {
        feasible += fmt::format("{} {}\n", r->values[0], r->gain_m), ++nf;
      } else if (std::isfinite(r->gain_m)) {
        other += fmt::format("{} {}\n", r->values[0], r->gain_m), ++no;
      } else {
        ++missing;
      }
    }
    set.add_data("gain_line_feasible.dat", feasible);
    set.add_data("gain_line_infeasible.dat", other);
    std::vector<std::string> items;
    if (nf > 0)
      items.push_back(fmt::format(
          "'gain_line_feasible.dat' using 1:2 with linespoints pt 7 ps 1.0 lw 2 lc rgb '{}' "
          "title 'feasible'",
          palette::kBlue));
    if (no > 0)
      items.push_back(fmt::format(
          "'gain_line_infeasible.dat' using 1:2 with points pt 4 ps 1.4 lw 2 lc rgb '{}' "
          "title 'infeasible'",
          palette::kVermillion));
    if (items.empty()) items.push_back("NaN notitle");
    const std::string note = missing > 0 ? fmt::format("; {} case(s) without a result", missing) : "";
    set.add_figure("gain_map",
                   fmt::format("set title {}\nset xlabel {}\nset ylabel 'altitude gain (m)'\n"
                               "set key top left\nplot {}",
                               two_line_title("Altitude gain of the best cycle per case",
                                              details(spec, rows.size()) + note),
                               gnuplot_quoted(keys[0]), join_plot_items(items)));
    return set;
  }
  const bool grid = spec.axes.size() >= 2;  // the first two parameters are full-factorial axes
  std::string note;
  if (keys.size() > 2) {
    std::string others;
    for (std::size_t k = 2; k < keys.size(); ++k) others += (k > 2 ? ", " : "") + keys[k];
    note = "; each point: the best feasible case over " + others;
  }
  set.add_figure(
      "gain_map",
      fmt::format("set title {}\n{}",
                  two_line_title("Altitude gain of the best cycle over the swept parameters",
                                 details(spec, rows.size()) + note +
                                     "; dots: feasible, crosses: infeasible or failed"),
                  map_body(spec, rows, 0, 1, grid, "gain_map", set, true)));
  if (keys.size() > 2) {
    const std::size_t n = keys.size();
    std::string body = fmt::format(
        "set multiplot layout {},{} title {}\n", n - 1, n - 1,
        two_line_title("Altitude gain over every pair of swept parameters",
                       details(spec, rows.size()) + "; each point: the best feasible case"));
    for (std::size_t py = 1; py < n; ++py) {
      for (std::size_t px = 0; px + 1 < n; ++px) {
        if (px >= py) {
          body += "set multiplot next\n";
          continue;
        }
        const bool pair_grid = py < spec.axes.size();
        body += "unset title\nset key off\n" +
                map_body(spec, rows, px, py, pair_grid,
                         fmt::format("gain_pair_{}_{}", px, py), set, false);
      }
    }
    set.add_figure("gain_pairs", body, 3.0 * (n - 1), 2.6 * (n - 1));
  }
  return set;
}

}  // namespace updraft::cli
