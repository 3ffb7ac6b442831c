#pragma once
// Top views over a wind field, shared by the point-mass flights (plot_flight.hpp) and the 6DOF
// static-soaring mission (plot_studies.hpp): the vertical wind Wz at one altitude as one raster
// image with labelled contours, the horizontal wind's direction (arrow) and strength, the path with
// direction arrows, start and end markers and the thermals' names, at equal aspect.

#include <string>
#include <vector>

#include "plot_style.hpp"
#include "updraft/problems/wind.hpp"

namespace updraft::cli {

// The horizontal wind of a field: its first gradient, else its first uniform wind, if any.
struct HorizontalWind {
  bool present = false;
  bool gradient = false;
  double direction_rad = 0.0;                                 // chi, toward which the air moves
  double h_min = 0.0, h_max = 0.0, w_min = 0.0, w_max = 0.0;  // m, m/s (uniform: w_min = w_max)
};
HorizontalWind horizontal_wind(const WindField& wind);

struct TopView {
  std::string content;  // the title's first line (what is shown)
  std::string details;  // its second line (the run)
  Extent extent;        // the whole wind field and the path (m)
  double h_m = 0.0;     // altitude of the Wz map
  double wz_min = 0.0, wz_max = 0.0;
  bool field = false;  // a Wz map is drawn (set by wind_grid: Wz not constant)
  HorizontalWind wind;
  // The path: columns 2 (x) and 3 (y) of path_file, rows 0..last; arrows.dat holds its arrows.
  std::string path_file = "flight.dat";
  std::size_t last = 0;
  bool plans = false;  // plans.dat (x, y in columns 3, 4): an mpc flight's plans
  double horizon_s = 0.0;
  std::vector<std::array<double, 2>> thermal_centres;  // named "thermal i" when more than one
  std::string grid_file = "wind_wz_grid.dat";          // the Wz map's data (wind_grid's text)
  // More series drawn after the path: `file` [`every`] using `using_xy` (x:y) with `kind`
  // ("lines", "points") and `rest` (line style and title), e.g. {"estimate.dat", "", "2:3",
  // "lines", "lw 2 lc rgb '#0072b2' title 'estimate'"}; made map-view ready like the path.
  struct Item {
    std::string file, every, using_xy, kind, rest;
  };
  std::vector<Item> extra_items;
};

// Every thermal's centre of `wind`, in order.
std::vector<std::array<double, 2>> thermal_centres(const WindField& wind);

// wind_wz_grid.dat: Wz over view.extent at view.h_m, t = 0 (blocks of constant x, about 100
// cells along the longer side); sets view.wz_min, wz_max and field. NumericalError if not finite.
std::string wind_grid(const WindField& wind, const std::string& id, TopView& view);

// arrows.dat: 7 arrows of `length` (m) along the path, in the direction of flight.
std::string direction_arrows(const std::vector<double>& x, const std::vector<double>& y,
                             double length);

// The gnuplot body of the top view (reads wind_wz_grid.dat when view.field).
std::string top_view_body(const TopView& view);

// The figure height (in) that fits view.extent at 6.5 in wide with equal aspect.
double top_view_height_in(const Extent& extent);

}  // namespace updraft::cli
