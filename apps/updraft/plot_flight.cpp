#include "plot_flight.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <numbers>
#include <optional>
#include <sstream>

#include "command.hpp"
#include "plot_estimate.hpp"
#include "plot_map.hpp"

namespace updraft::cli {

namespace fs = std::filesystem;

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
constexpr double kDefaultGravity = 9.81;

// A file of the run directory, checked like every input file (regular, at most 16 MiB).
std::optional<std::string> read_input(const fs::path& path, bool required, const char* expected) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    if (!required) return std::nullopt;
    throw UsageError(fmt::format("{}: no such file (expected {})", path.string(), expected));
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
  return text.str();
}

// Details for the titles from result.json (solve) or summary.json (simulate, mpc).
std::string describe_run(const fs::path& dir) {
  for (const char* name : {"result.json", "summary.json"}) {
    std::error_code ec;
    if (!fs::is_regular_file(dir / name, ec) || fs::file_size(dir / name, ec) > kMaxInputFileBytes)
      continue;
    const auto text = read_input(dir / name, false, "");
    if (!text) continue;
    if (const auto details = describe_run_json(*text)) return *details;
  }
  return dir.filename().string();
}

std::string side_view(const std::string& details, const HorizontalWind& hw, double h_lo,
                      double h_hi, bool profile, bool plans) {
  const double right = profile ? 0.70 : 0.97;
  std::string gp = fmt::format(
      "set multiplot title {}\nset lmargin at screen 0.12\nset rmargin at screen {}\n"
      "set tmargin at screen 0.86\nset bmargin at screen 0.13\nset yrange [{:.6g}:{:.6g}]\n"
      "set ylabel 'altitude h (m)'\nset key top left samplen 1.5\n",
      two_line_title(hw.present ? "Side view: altitude along the horizontal wind's direction"
                                : "Side view: altitude against x",
                     details),
      right, h_lo, h_hi);
  gp += hw.present ? fmt::format("set xlabel 'distance toward {:.0f}° (m), x cos χ + y sin χ'\n",
                                 hw.direction_rad * kDeg)
                   : "set xlabel 'x (m)'\n";
  if (hw.gradient) {
    gp += fmt::format(
        "set object 1 rect from graph 0, first {:.6g} to graph 1, first {:.6g} behind fc rgb '{}' "
        "fs transparent solid 0.22 noborder\n",
        hw.h_min, hw.h_max, palette::kSkyBlue);
  }
  std::vector<std::string> items = {fmt::format(
      "'flight.dat' using 13:4 with lines lw 2 lc rgb '{}' title 'path'", palette::kBlack)};
  if (hw.gradient) {
    items.push_back(
        fmt::format("keyentry with boxes fs transparent solid 0.22 noborder fc rgb '{}' title {}",
                    palette::kSkyBlue,
                    gnuplot_quoted(fmt::format("wind-gradient layer ({:.3g} to {:.3g} m/s)",
                                               hw.w_min, hw.w_max))));
  }
  if (plans) {
    items.push_back(
        fmt::format("'plans.dat' using 6:5 with lines dt 2 lw 1.5 lc rgb '{}' title "
                    "'plans'",
                    palette::kSkyBlue));
  }
  items.push_back(fmt::format(
      "'flight.dat' every ::0::0 using 13:4 with points pt 7 ps 1.6 lc rgb '{}' title 'start'",
      palette::kGreen));
  gp += "plot " + join_plot_items(items);
  if (profile) {
    gp += fmt::format(
        "unset object 1\nset lmargin at screen 0.76\nset rmargin at screen 0.97\n"
        "set xlabel 'horizontal wind (m/s)'\nset ylabel ''\nset format y ''\nset xrange [0:*]\n"
        "unset key\nset xtics {:g}\n"
        "plot 'wind_profile.dat' using 2:1 with lines lw 2 lc rgb '{}' notitle\n",
        std::max(1.0, std::ceil(std::max(hw.w_max, hw.w_min) / 3.0)), palette::kBlue);
  }
  return gp;
}

// One panel of a time-history multiplot: data series and constant bound lines.
std::string time_panel(const std::string& ylabel, const std::string& file, int column,
                       const char* colour, double lo, double hi, bool xlabel) {
  std::vector<std::string> items = {
      fmt::format("'{}' using 1:{} with lines lw 1.5 lc rgb '{}' notitle", file, column, colour)};
  for (double b : {lo, hi}) {
    if (std::isfinite(b)) {
      items.push_back(fmt::format("{:.8g} with lines dt 2 lw 1.2 lc rgb '{}' notitle", b,
                                  palette::kVermillion));
    }
  }
  return fmt::format("set ylabel {}\n{}plot {}", gnuplot_quoted(ylabel),
                     xlabel ? "set xlabel 'time t (s)'\n" : "unset xlabel\n",
                     join_plot_items(items));
}

}  // namespace

std::string closed_loop_plans_csv(const control::ClosedLoopResult& r) {
  std::string text = "plan,t,x,y,h,V\n";
  for (std::size_t p = 0; p < r.plans.size(); ++p) {
    const control::ClosedLoopPlan& plan = r.plans[p];
    for (std::size_t i = 0; i < plan.states.size(); ++i) {
      const GliderState6& x = plan.states[i];
      text += fmt::format("{},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g}\n", p,
                          plan.t + r.dt * static_cast<double>(i), x(kX), x(kY), x(kH), x(kV));
    }
  }
  return text;
}

FigureSet flight_figures(const TrajectoryColumns& c, const std::string& details,
                         const Scenario* scenario, const std::string& plans_csv,
                         const std::string& plans_path) {
  FigureSet set("Figures of " + details + ": top view, side view, controls and energy");
  const std::size_t n = c.t.size();
  WindField wind;
  if (scenario != nullptr) wind = with_smoothing(scenario->wind, 0.0);
  const HorizontalWind hw = horizontal_wind(wind);
  const double g = scenario != nullptr ? scenario->glider.gravity_mps2 : kDefaultGravity;
  const double cos_chi = std::cos(hw.direction_rad), sin_chi = std::sin(hw.direction_rad);
  auto along = [&](double x, double y) { return hw.present ? x * cos_chi + y * sin_chi : x; };

  // flight.dat: t x y h V gamma psi phi CL Wx Wy Wz s E_pot E_kin E_total (deg for angles).
  std::string flight =
      "# t x y h V gamma_deg psi_deg phi_deg CL Wx Wy Wz s h V^2/2g h+V^2/2g (SI; s = distance "
      "along the horizontal wind's direction)\n";
  TopView geo;
  geo.wind = hw;
  geo.details = details;
  double h_lo = c.h[0], h_hi = c.h[0];
  const std::size_t stride = plot_stride(n, kMaxPlotRows);
  for (std::size_t k = 0; k < n; ++k) {
    geo.h_m += c.h[k] / static_cast<double>(n);
    geo.extent.add(c.x[k], c.y[k]);
    h_lo = std::min(h_lo, c.h[k]);
    h_hi = std::max(h_hi, c.h[k]);
    if (k % stride != 0 && k + 1 != n) continue;
    const double ek = c.v[k] * c.v[k] / (2.0 * g);
    flight += fmt::format(
        "{:.10g} {:.10g} {:.10g} {:.10g} {:.10g} {:.8g} {:.8g} {:.8g} {:.8g} {:.8g} {:.8g} {:.8g} "
        "{:.10g} {:.10g} {:.10g} {:.10g}\n",
        c.t[k], c.x[k], c.y[k], c.h[k], c.v[k], c.gamma[k] * kDeg, c.psi[k] * kDeg, c.phi[k] * kDeg,
        c.cl[k], c.wx[k], c.wy[k], c.wz[k], along(c.x[k], c.y[k]), c.h[k], ek, c.h[k] + ek);
    ++geo.last;
  }
  --geo.last;
  set.add_data("flight.dat", flight);
  // Rates: differences of consecutive rows; with more rows than plotted, the largest magnitude of
  // each group of `stride` differences (the peaks are what the bounds are read against).
  std::string rates = "# t_mid phidot_deg_s CLdot_per_s (differences of consecutive rows)\n";
  for (std::size_t k0 = 0; k0 + 1 < n; k0 += stride) {
    double rate[2] = {0.0, 0.0};
    bool any = false;
    for (std::size_t k = k0; k < std::min(k0 + stride, n - 1); ++k) {
      const double dt = c.t[k + 1] - c.t[k];
      if (!(dt > 0.0)) continue;
      const double r[2] = {(c.phi[k + 1] - c.phi[k]) / dt * kDeg, (c.cl[k + 1] - c.cl[k]) / dt};
      for (int j = 0; j < 2; ++j)
        if (!any || std::abs(r[j]) > std::abs(rate[j])) rate[j] = r[j];
      any = true;
    }
    if (!any) continue;
    const std::size_t mid = std::min(k0 + stride / 2, n - 2);
    rates +=
        fmt::format("{:.10g} {:.8g} {:.8g}\n", 0.5 * (c.t[mid] + c.t[mid + 1]), rate[0], rate[1]);
  }
  set.add_data("rates.dat", rates);

  // Plans of an mpc flight (two blank lines between plans: separate lines in every plot).
  const std::vector<std::array<double, 6>> plan_rows =
      plans_csv.empty() ? std::vector<std::array<double, 6>>{} : parse_plans_csv(plans_csv, plans_path);
  double horizon_s = 0.0;
  if (!plan_rows.empty()) {
    std::string plans = "# plan t x y h s V\n";
    double first_t = plan_rows[0][1];
    for (std::size_t k = 0; k < plan_rows.size(); ++k) {
      const auto& r = plan_rows[k];
      if (k > 0 && r[0] != plan_rows[k - 1][0]) {
        plans += "\n\n";
        first_t = r[1];
      }
      horizon_s = std::max(horizon_s, r[1] - first_t);
      plans += fmt::format("{:g} {:.10g} {:.10g} {:.10g} {:.10g} {:.10g} {:.10g}\n", r[0], r[1],
                           r[2], r[3], r[4], along(r[2], r[3]), r[5]);
      geo.extent.add(r[2], r[3]);
      h_lo = std::min(h_lo, r[4]);
      h_hi = std::max(h_hi, r[4]);
    }
    set.add_data("plans.dat", plans);
  }

  // The whole wind field: every thermal's extent with the path.
  for (const WindComponent& w : wind.components()) add_thermal_extent(w, geo.extent);
  geo.extent.pad(0.06, 20.0);
  if (scenario != nullptr) {
    set.add_data("wind_wz_grid.dat", wind_grid(wind, scenario->id, geo));
  }
  const double span = std::max(geo.extent.x1 - geo.extent.x0, geo.extent.y1 - geo.extent.y0);
  set.add_data("arrows.dat", direction_arrows(c.x, c.y, 0.05 * span));
  geo.content =
      fmt::format("Top view over the vertical wind Wz at h = {:.1f} m (the path's mean)", geo.h_m);
  geo.plans = !plan_rows.empty();
  geo.horizon_s = horizon_s;
  geo.thermal_centres = thermal_centres(wind);
  set.add_figure("top_view", top_view_body(geo), 6.5, top_view_height_in(geo.extent));

  // Side view and the horizontal wind's profile over the same altitudes.
  if (hw.gradient) {
    h_lo = std::min(h_lo, hw.h_min);
    h_hi = std::max(h_hi, hw.h_max);
  }
  const double pad = std::max(2.0, 0.08 * (h_hi - h_lo));
  h_lo -= pad;
  h_hi += pad;
  const bool profile = hw.present;
  if (profile) {
    std::string text = "# h |W_horizontal| (m/s) at the path's start\n";
    for (int i = 0; i <= 200; ++i) {
      const double h = h_lo + (h_hi - h_lo) * i / 200.0;
      const Eigen::Vector3d w =
          wind.evaluate<double>(Eigen::Vector3d(c.x[0], c.y[0], h), 0.0).velocity;
      text += fmt::format("{:.8g} {:.8g}\n", h, std::hypot(w(0), w(1)));
    }
    set.add_data("wind_profile.dat", text);
  }
  set.add_figure("side_view", side_view(details, hw, h_lo, h_hi, profile, !plan_rows.empty()));

  // Time histories with the bounds of MODELS.md section 4.
  const double inf = std::numeric_limits<double>::infinity();
  auto bound = [&](const Bounds* b, int i, bool upper, double scale) {
    if (b == nullptr || b->lower.size() <= i) return upper ? inf : -inf;
    return (upper ? b->upper[i] : b->lower[i]) * scale;
  };
  const Bounds* ub = scenario != nullptr ? &scenario->control_bounds : nullptr;
  const Bounds* rb = scenario != nullptr ? &scenario->control_rate_bounds : nullptr;
  const double v_lo = scenario != nullptr ? scenario->airspeed_min_mps : -inf;
  const double v_hi = scenario != nullptr ? scenario->airspeed_max_mps : inf;
  std::string controls = fmt::format(
      "set multiplot layout 3,2 title {} margins 0.13,0.96,0.085,0.89 spacing 0.15,0.07\n"
      "set key off\nset xrange [{:.8g}:{:.8g}]\nset offsets 0, 0, graph 0.06, graph 0.06\n",
      two_line_title("Airspeed, flight-path angle, bank, CL and their rates (dashed: bounds)",
                     details),
      c.t.front(), c.t.back());
  controls += time_panel("airspeed V (m/s)", "flight.dat", 5, palette::kBlue, v_lo, v_hi, false);
  controls +=
      time_panel("flight-path angle γ (deg)", "flight.dat", 6, palette::kBlue, -inf, inf, false);
  controls += time_panel("bank φ (deg)", "flight.dat", 8, palette::kGreen,
                         bound(ub, kPhi, false, kDeg), bound(ub, kPhi, true, kDeg), false);
  controls += time_panel("lift coefficient CL", "flight.dat", 9, palette::kGreen,
                         bound(ub, kCL, false, 1.0), bound(ub, kCL, true, 1.0), false);
  controls += time_panel("bank rate (deg/s)", "rates.dat", 2, palette::kPurple,
                         bound(rb, kPhi, false, kDeg), bound(rb, kPhi, true, kDeg), true);
  controls += time_panel("CL rate (1/s)", "rates.dat", 3, palette::kPurple,
                         bound(rb, kCL, false, 1.0), bound(rb, kCL, true, 1.0), true);
  set.add_figure("controls", controls, 6.5, 7.0);

  std::string energy = fmt::format(
      "set multiplot layout 2,1 title {} margins 0.13,0.97,0.1,0.88 spacing 0,0.07\n"
      "set xrange [{:.8g}:{:.8g}]\nunset xlabel\n"
      "set ylabel 'energy / weight (m)'\nset key top left horizontal\n"
      "plot 'flight.dat' using 1:16 with lines lw 2 lc rgb '{}' title 'total h + V²/2g', "
      "'' using 1:14 with lines lw 1.5 lc rgb '{}' title 'potential h', "
      "'' using 1:15 with lines lw 1.5 lc rgb '{}' title 'kinetic V²/2g'\n"
      "set xlabel 'time t (s)'\nset ylabel 'wind at the glider (m/s)'\n"
      "plot 'flight.dat' using 1:10 with lines lw 1.5 lc rgb '{}' title 'Wx', "
      "'' using 1:11 with lines lw 1.5 lc rgb '{}' title 'Wy', "
      "'' using 1:12 with lines lw 1.5 lc rgb '{}' title 'Wz'\n",
      two_line_title(
          "Energy per unit weight (total, potential, kinetic) and the wind at the glider", details),
      c.t.front(), c.t.back(), palette::kBlack, palette::kBlue, palette::kVermillion,
      palette::kOrange, palette::kPurple, palette::kGreen);
  set.add_figure("energy", energy, 6.5, 5.5);
  return set;
}

std::vector<fs::path> render_figures(const fs::path& dir, const Scenario* scenario) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw UsageError(
        fmt::format("{}: not a directory (expected the output directory of "
                    "'updraft simulate', 'updraft solve' or 'updraft mpc')",
                    dir.string()));
  }
  const fs::path csv = dir / "trajectory.csv";
  const std::string text = *read_input(
      csv, true,
      "the trajectory.csv written by 'updraft simulate', 'updraft solve' or 'updraft mpc'");
  const TrajectoryColumns c = parse_trajectory_csv(text, csv.string());
  const std::string plans = read_input(dir / "plans.csv", false, "").value_or("");
  FigureSet set =
      flight_figures(c, describe_run(dir), scenario, plans, (dir / "plans.csv").string());
  if (const auto estimate = read_input(dir / "estimate.csv", false, "")) {
    add_estimate_figures(set, parse_estimate_csv(*estimate, (dir / "estimate.csv").string()), c,
                         scenario, describe_run(dir));
  }
  OutputTransaction files(dir, OutputTransaction::Mode::kAdd);  // beside the run's files
  for (FigureFile& f : render_figure_set(set)) files.add(f.name, std::move(f.bytes));
  files.commit();
  std::vector<fs::path> figures;
  for (const std::string& name : set.figure_files()) figures.push_back(dir / name);
  return figures;
}

void plot_flight_after_run(const fs::path& dir, const Scenario& scenario) {
  try {
    for (const auto& p : render_figures(dir, &scenario)) fmt::print("  figure {}\n", p.string());
  } catch (const std::exception& e) {
    std::cerr << "updraft: note: no figures: " << e.what() << "\n";
  }
}

}  // namespace updraft::cli
