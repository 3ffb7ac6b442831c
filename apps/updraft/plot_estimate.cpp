#include "plot_estimate.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <variant>

#include "plot_map.hpp"
#include "plot_style.hpp"

namespace updraft::cli {

namespace {

// Columns of an estimate.csv row.
enum EstimateColumn { kT, kXe, kYe, kSe, kRe, kXt, kYt, kSt, kRt, kErr };

}  // namespace

void add_estimate_figures(FigureSet& set, const std::vector<std::array<double, 10>>& rows,
                          const TrajectoryColumns& c, const Scenario* scenario,
                          const std::string& details) {
  if (rows.empty()) return;
  // estimate.dat: t, estimated centre, true centre, errors (centre distance, strength, radius).
  std::string data =
      "# t x_est y_est x_true y_true centre_error_m strength_error_mps radius_error_m\n";
  const std::size_t stride = plot_stride(rows.size(), kMaxPlotRows);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (k % stride != 0 && k + 1 != rows.size()) continue;
    const auto& r = rows[k];
    data += fmt::format("{:.10g} {:.10g} {:.10g} {:.10g} {:.10g} {:.8g} {:.8g} {:.8g}\n", r[kT],
                        r[kXe], r[kYe], r[kXt], r[kYt], r[kErr], r[kSe] - r[kSt], r[kRe] - r[kRt]);
  }
  set.add_data("estimate.dat", data);
  const auto& last = rows.back();

  // The true wind at the end: the scenario's with its first cosine thermal moved to the truth.
  TopView geo;
  geo.details = details;
  geo.grid_file = "estimate_wz_grid.dat";
  std::size_t path_rows = 0;
  const std::size_t path_stride = plot_stride(c.t.size(), kMaxPlotRows);
  for (std::size_t k = 0; k < c.t.size(); ++k) {
    geo.h_m += c.h[k] / static_cast<double>(c.t.size());
    geo.extent.add(c.x[k], c.y[k]);
    if (k % path_stride == 0 || k + 1 == c.t.size()) ++path_rows;
  }
  geo.last = path_rows == 0 ? 0 : path_rows - 1;
  double radius = last[kRt];
  for (const auto& r : rows) {
    geo.extent.add(r[kXe], r[kYe]);
    geo.extent.add(r[kXt], r[kYt]);
    radius = std::max(radius, r[kRt]);
  }
  geo.extent.add(last[kXt] - radius, last[kYt] - radius);
  geo.extent.add(last[kXt] + radius, last[kYt] + radius);
  geo.extent.pad(0.06, 20.0);
  bool have_thermal = false;
  if (scenario != nullptr) {
    std::vector<WindComponent> components = with_smoothing(scenario->wind, 0.0).components();
    for (WindComponent& w : components) {
      if (auto* t = std::get_if<CosineThermal>(&w)) {
        t->x_center_m = last[kXt];
        t->y_center_m = last[kYt];
        t->strength_mps = last[kSt];
        t->radius_m = last[kRt];
        have_thermal = true;
        break;
      }
    }
    if (have_thermal) {
      const WindField truth(components);
      geo.wind = horizontal_wind(truth);
      set.add_data("estimate_wz_grid.dat", wind_grid(truth, scenario->id, geo));
    }
  }
  geo.content = fmt::format(
      "Estimated thermal centre over the true Wz at h = {:.1f} m, t = {:.3g} s", geo.h_m, last[kT]);
  geo.extra_items = {
      {"estimate.dat", "", "4:5", "linespoints",
       fmt::format("lw 3 pt 2 ps 1.6 pi 200 lc rgb '{}' title 'true centre'", palette::kGreen)},
      {"estimate.dat", "", "2:3", "lines",
       fmt::format("lw 1.5 lc rgb '{}' title 'estimate'", palette::kPurple)},
      {"estimate.dat", "::0::0", "2:3", "points",
       fmt::format("pt 4 ps 1.4 lw 2 lc rgb '{}' notitle", palette::kPurple)},
      {"estimate.dat", fmt::format("::{0}::{0}", std::count(data.begin(), data.end(), '\n') - 2),
       "2:3", "points", fmt::format("pt 5 ps 1.2 lc rgb '{}' notitle", palette::kPurple)},
  };
  set.add_figure("estimate_track", top_view_body(geo), 6.5, top_view_height_in(geo.extent));

  const std::string errors = fmt::format(
      "set multiplot layout 3,1 title {} margins 0.13,0.97,0.1,0.88 spacing 0,0.05\n"
      "set key off\nset xrange [{:.8g}:{:.8g}]\nunset xlabel\nset format x ''\n"
      "set ylabel 'centre error (m)'\n"
      "plot 'estimate.dat' using 1:6 with lines lw 1.5 lc rgb '{}'\n"
      "set ylabel 'strength error (m/s)'\n"
      "plot 'estimate.dat' using 1:7 with lines lw 1.5 lc rgb '{}', 0 with lines dt 2 lc rgb '{}'\n"
      "set format x\nset xlabel 'time t (s)'\nset ylabel 'radius error (m)'\n"
      "plot 'estimate.dat' using 1:8 with lines lw 1.5 lc rgb '{}', 0 with lines dt 2 lc rgb "
      "'{}'\n",
      two_line_title("Thermal estimate's errors (estimate - truth)", details), rows.front()[kT],
      std::max(last[kT], rows.front()[kT] + 1e-3), palette::kBlue, palette::kVermillion,
      palette::kGrey, palette::kGreen, palette::kGrey);
  set.add_figure("estimate_errors", errors, 6.5, 6.0);
}

}  // namespace updraft::cli
