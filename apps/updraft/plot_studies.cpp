#include "plot_studies.hpp"

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <numbers>
#include <sstream>

#include "command.hpp"
#include "plot_map.hpp"

namespace updraft::cli {

namespace {

using namespace updraft::control;

constexpr double kDeg = 180.0 / std::numbers::pi;

double wrap_deg(double a) { return a - 360.0 * std::floor((a + 180.0) / 360.0); }

// A numeric CSV (a header, then rows of numbers) by column name.
std::map<std::string, std::vector<double>> numeric_columns(const std::string& csv) {
  std::istringstream in(csv);
  std::string line, cell;
  std::getline(in, line);
  std::vector<std::string> names;
  for (std::stringstream ss(line); std::getline(ss, cell, ',');) names.push_back(cell);
  std::map<std::string, std::vector<double>> columns;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::size_t k = 0;
    for (std::stringstream ss(line); std::getline(ss, cell, ',') && k < names.size(); ++k) {
      columns[names[k]].push_back(std::strtod(cell.c_str(), nullptr));
    }
  }
  return columns;
}

const std::vector<double>& column(const std::map<std::string, std::vector<double>>& c,
                                  const char* name) {
  const auto it = c.find(name);
  if (it == c.end()) throw NumericalError(fmt::format("the table has no column '{}'", name));
  return it->second;
}

// A clustered bar chart of two series per labelled row (data: "label" a b per line).
std::string bar_chart(const std::string& title, const std::string& ylabel, const std::string& a,
                      const std::string& b, const char* file) {
  return fmt::format(
      "set title {}\nset ylabel {}\nset style data histograms\n"
      "set style histogram clustered gap 1\nset style fill solid 0.85 border rgb '#333333'\n"
      "set boxwidth 0.9\nset xtics rotate by -35 left nomirror font ',7'\nset grid noxtics ytics\n"
      "set key outside top center horizontal\nset bmargin 8\nset rmargin 6\n"
      "plot '{}' using 2:xtic(1) lc rgb '{}' title {}, '' using 3 lc rgb '{}' title {}\n",
      two_line_title(title, ""), gnuplot_quoted(ylabel), file, palette::kSkyBlue, gnuplot_quoted(a),
      palette::kBlue, gnuplot_quoted(b));
}

std::string data_label(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += (c == '"' || c == '\\' || (c >= 0 && c < ' ')) ? ' ' : c;
  return q + "\"";
}

// One panel of a time-history multiplot: data series (column, colour, title) of flight.dat.
struct Series {
  int column;
  const char* colour;
  std::string title;
  const char* style = "lines";
};

std::string panel(const std::string& ylabel, const std::vector<Series>& series, bool xlabel,
                  double bound = std::numeric_limits<double>::infinity()) {
  std::vector<std::string> items;
  for (const Series& s : series) {
    items.push_back(
        fmt::format("'flight.dat' using 1:{} with {} lw 1.5 pt 7 ps 0.25 lc rgb '{}' "
                    "title {}",
                    s.column, s.style, s.colour, gnuplot_quoted(s.title)));
  }
  if (std::isfinite(bound)) {
    for (double b : {-bound, bound}) {
      items.push_back(fmt::format("{:.8g} with lines dt 2 lw 1.2 lc rgb '{}' {}", b,
                                  palette::kVermillion, b < 0 ? "title 'limit'" : "notitle"));
    }
  }
  return fmt::format("set ylabel {}\n{}plot {}", gnuplot_quoted(ylabel),
                     xlabel ? "set xlabel 'time t (s)'\n" : "unset xlabel\n",
                     join_plot_items(items));
}

}  // namespace

FigureSet static_soar_figures(const StaticSoarScenario& sc, const StaticSoarResult& r) {
  FigureSet set("Figures of the 6DOF static-soaring mission " + sc.id);
  const double g = sc.glider.gravity_mps2;
  std::string flight =
      "# t x y h psi theta phi u v w aileron flap elevator Wx Wy Wz airspeed psi_desired "
      "phi_desired h V^2/2g h+V^2/2g (SI; angles in deg, headings wrapped to [-180, 180))\n";
  TopView view;
  std::vector<double> xs, ys;
  const std::size_t stride = plot_stride(r.samples.size(), kMaxPlotRows / 2);
  for (std::size_t k = 0; k < r.samples.size(); ++k) {
    const StaticSoarSample& s = r.samples[k];
    view.extent.add(s.x(0), s.x(1));
    if (k % stride != 0 && k + 1 != r.samples.size()) continue;
    const double ek = s.airspeed_mps * s.airspeed_mps / (2.0 * g);
    const double h = s.x(sixdof::kH);
    flight += fmt::format(
        "{:.8g} {:.8g} {:.8g} {:.8g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} "
        "{:.6g} "
        "{:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.8g} {:.8g} {:.8g}\n",
        s.t, s.x(0), s.x(1), h, wrap_deg(s.x(sixdof::kPsi) * kDeg), s.x(sixdof::kTheta) * kDeg,
        s.x(sixdof::kPhi) * kDeg, s.x(sixdof::kU), s.x(sixdof::kU + 1), s.x(sixdof::kU + 2),
        s.delta(0) * kDeg, s.delta(1) * kDeg, s.delta(2) * kDeg, s.wind(0), s.wind(1), s.wind(2),
        s.airspeed_mps, wrap_deg(s.psi_desired_rad * kDeg), s.phi_desired_rad * kDeg, h, ek,
        h + ek);
    xs.push_back(s.x(0));
    ys.push_back(s.x(1));
  }
  set.add_data("flight.dat", flight);
  const std::string details =
      fmt::format("{}: climb {:.2f} m/s in thermal 1, {:.2f} m/s in thermal 2, {:.0f} s", sc.id,
                  r.climb_rate_thermal1_mps, r.climb_rate_thermal2_mps, r.duration_s);

  // Top view over both thermals (their Wz does not depend on h).
  for (const WindComponent& w : sc.wind.components()) add_thermal_extent(w, view.extent);
  view.extent.pad(0.04, 20.0);
  view.h_m = r.samples.empty() ? 0.0 : r.samples.front().x(sixdof::kH);
  view.content = "Top view of the two-thermal mission over the vertical wind Wz";
  view.details = details;
  view.wind = horizontal_wind(sc.wind);
  view.last = xs.empty() ? 0 : xs.size() - 1;
  view.thermal_centres = thermal_centres(sc.wind);
  set.add_data("wind_wz_grid.dat", wind_grid(sc.wind, sc.id, view));
  const double span = std::max(view.extent.x1 - view.extent.x0, view.extent.y1 - view.extent.y0);
  set.add_data("arrows.dat", direction_arrows(xs, ys, 0.04 * span));
  set.add_figure("top_view", top_view_body(view), 6.5, top_view_height_in(view.extent));

  // The seed's Figure 1-1: each thermal's Wz along the x axis through its centre.
  double reach = 0.0;
  for (const CosineThermal& t : sc.thermals)
    reach = std::max(reach, 2.2 * t.radius_m / t.ellipticity);
  std::string profile = "# D (m) Wz of thermal 1, thermal 2 (m/s) at D along x from each centre\n";
  for (int i = 0; i <= 400; ++i) {
    const double d = -reach + 2.0 * reach * i / 400.0;
    profile += fmt::format("{:.6g}", d);
    for (const CosineThermal& t : sc.thermals) {
      const WindField one(std::vector<WindComponent>{t});
      const Eigen::Vector3d p(t.x_center_m + d, t.y_center_m, view.h_m);
      profile += fmt::format(" {:.6g}", one.evaluate<double>(p, 0.0).velocity(2));
    }
    profile += "\n";
  }
  set.add_data("thermal_profile.dat", profile);
  std::string thermal_gp = fmt::format(
      "set title {}\nset xlabel 'distance D from the thermal centre along x (m)'\n"
      "set ylabel 'vertical wind Wz (m/s)'\nset key top center\nset xzeroaxis lt -1 lw 0.5\n"
      "set autoscale xfix\nset offsets 0, 0, graph 0.3, 0\nplot ",
      two_line_title("Thermal velocity profile: Wz against the distance from the centre",
                     fmt::format("{}: eq 15, cut off at D² = 3 r²", sc.id)));
  std::vector<std::string> items;
  for (std::size_t i = 0; i < sc.thermals.size(); ++i) {
    const CosineThermal& t = sc.thermals[i];
    items.push_back(fmt::format(
        "'thermal_profile.dat' using 1:{} with lines lw 2 dt {} lc rgb '{}' title {}", i + 2,
        i == 0 ? 1 : 2, i == 0 ? palette::kVermillion : palette::kBlue,
        gnuplot_quoted(fmt::format("thermal {}: M = {:.3g} m/s, r = {:.3g} m, f = {:.3g}", i + 1,
                                   t.strength_mps, t.radius_m, t.decay))));
  }
  thermal_gp += join_plot_items(items);
  set.add_figure("thermal_profile", thermal_gp);

  auto multiplot = [&](int rows, const std::string& title) {
    return fmt::format(
        "set multiplot layout {},1 title {} margins 0.13,0.97,{:.3f},0.88 spacing 0,0.05\n"
        "set autoscale xfix\nset key top right horizontal font ',8'\n",
        rows, two_line_title(title, details), rows > 2 ? 0.085 : 0.11);
  };
  set.add_figure("altitude_wind",
                 multiplot(2, "Altitude and the vertical wind at the glider") +
                     panel("altitude h (m)", {{4, palette::kBlack, "h"}}, false) +
                     panel("vertical wind Wz (m/s)", {{16, palette::kVermillion, "Wz"}}, true),
                 6.5, 5.0);
  set.add_figure("attitude",
                 multiplot(3, "Heading, pitch and bank with the guidance's commands") +
                     panel("heading ψ (deg)",
                           {{5, palette::kBlue, "ψ", "points"},
                            {18, palette::kOrange, "ψ commanded", "points"}},
                           false) +
                     panel("pitch θ (deg)", {{6, palette::kBlue, "θ"}}, false) +
                     panel("bank φ (deg)",
                           {{7, palette::kBlue, "φ"}, {19, palette::kOrange, "φ commanded"}}, true),
                 6.5, 7.0);
  set.add_figure("deflections", multiplot(1, "Control-surface deflections") +
                                    panel("deflection (deg)",
                                          {{11, palette::kBlue, "aileron"},
                                           {12, palette::kGreen, "flap"},
                                           {13, palette::kVermillion, "elevator"}},
                                          true, sc.glider.deflection_max_rad * kDeg));
  set.add_figure("body_velocity",
                 multiplot(3, "Body-frame velocity components") +
                     panel("u (m/s)", {{8, palette::kBlue, "u"}}, false) +
                     panel("v (m/s)", {{9, palette::kGreen, "v"}}, false) +
                     panel("w (m/s)", {{10, palette::kVermillion, "w"}}, true),
                 6.5, 7.0);
  set.add_figure("energy", multiplot(1, "Energy per unit weight: total, potential and kinetic") +
                               panel("energy / weight (m)",
                                     {{22, palette::kBlack, "total h + V²/2g"},
                                      {20, palette::kBlue, "potential h"},
                                      {21, palette::kVermillion, "kinetic V²/2g"}},
                                     true));
  return set;
}

FigureSet sensitivity_figures(const studies::SensitivityResult& r) {
  FigureSet set("Figure of the sensitivity study on " + r.scenario.id);
  set.set_script_name("sensitivity.gp");
  // One block per table, in the order of the cases: seed gain, our gain, ours with estimation
  // (NaN without), 1 if that flight breached the airspeed bound (ours, with estimation).
  std::vector<std::string> tables;
  for (const studies::SensitivityCase& c : r.cases)
    if (std::find(tables.begin(), tables.end(), c.table) == tables.end()) tables.push_back(c.table);
  std::string data =
      "# seed_gain_m gain_m estimated_gain_m breach estimated_breach; one block per table (" +
      std::to_string(tables.size()) + ")\n";
  double lo = 0.0, hi = 0.0;
  for (const std::string& table : tables) {
    data += "# table " + table + "\n";
    for (std::size_t i = 0; i < r.cases.size() && i < r.flights.size(); ++i) {
      if (r.cases[i].table != table) continue;
      const double ours = r.flights[i].altitude_gain_m(), seed = r.cases[i].seed_gain_m;
      lo = std::min({lo, ours, seed});
      hi = std::max({hi, ours, seed});
      std::string est = "NaN";
      const bool breach = r.breached(i);
      bool est_breach = false;
      if (r.with_estimation && i < r.estimated_flights.size()) {
        const double e = r.estimated_flights[i].altitude_gain_m();
        lo = std::min(lo, e);
        hi = std::max(hi, e);
        est = fmt::format("{:.8g}", e);
        est_breach = r.breached(i, true);
      }
      data += fmt::format("{:.8g} {:.8g} {} {:d} {:d}\n", seed, ours, est, static_cast<int>(breach),
                          static_cast<int>(est_breach));
    }
    data += "\n\n";
  }
  set.add_data("sensitivity.dat", data);
  const char* colours[] = {palette::kBlack, palette::kBlue,   palette::kVermillion,
                           palette::kGreen, palette::kOrange, palette::kPurple};
  std::vector<std::string> panels[2];
  for (int p = 0; p < 2; ++p) {
    panels[p].push_back(
        fmt::format("x with lines dt 2 lw 1 lc rgb '{}' title 'ours = seed'", palette::kGrey));
    for (std::size_t k = 0; k < tables.size(); ++k) {
      panels[p].push_back(fmt::format(
          "'sensitivity.dat' index {} using 1:{} with points pt {} ps 1.1 lc rgb '{}' title {}", k,
          p + 2, 5 + 2 * (k % 4), colours[k % 6],
          gnuplot_quoted(tables[k] == "nominal" ? "nominal" : "Table " + tables[k])));
    }
    panels[p].push_back(
        fmt::format("'sensitivity.dat' using 1:(${} > 0 ? ${} : NaN) with points pt 6 ps 2.2 lw "
                    "1.5 lc rgb '{}' "
                    "title 'V below {:g} m/s'",
                    p + 4, p + 2, palette::kVermillion, r.scenario.airspeed_min_mps));
  }
  const double pad = 0.05 * (hi - lo) + 1.0;
  const std::string range = fmt::format(
      "set xrange [{:.6g}:{:.6g}]\nset yrange [{:.6g}:{:.6g}]\nset size ratio -1\n"
      "set xlabel 'altitude gain, seed (m)'\n",
      lo - pad, hi + pad, lo - pad, hi + pad);
  const std::string subtitle =
      fmt::format("{}, {:.0f} s per case (Tables 3-9 to 3-12)", r.scenario.id, r.duration_s);
  if (!r.with_estimation) {
    set.add_figure("sensitivity",
                   fmt::format("set title {}\n{}set ylabel 'altitude gain, ours (m)'\n"
                               "set key outside right top\nplot {}",
                               two_line_title("Altitude gain per perturbed plant: ours against "
                                              "the seed's",
                                              subtitle),
                               range, join_plot_items(panels[0])),
                   6.5, 5.0);
    return set;
  }
  set.add_figure(
      "sensitivity",
      fmt::format(
          "set multiplot layout 1,2 title {}\n{}set key top left font ',7'\n"
          "set title 'told the nominal wind (the seed)'\n"
          "set ylabel 'altitude gain, ours (m)'\nplot {}\n"
          "set title 'thermal estimated online'\nplot {}",
          two_line_title("Altitude gain per perturbed plant: ours against the seed's", subtitle),
          range, join_plot_items(panels[0]), join_plot_items(panels[1])),
      9.0, 5.0);
  return set;
}

FigureSet trade_figures(const std::string& kind, const std::string& csv) {
  FigureSet set("Figure of the " + kind + " trade study");
  set.set_script_name("trade_" + kind + ".gp");
  const auto c = numeric_columns(csv);
  std::string data;
  if (kind == "bank") {
    const auto &bank = column(c, "bank_deg"), &pitch = column(c, "pitch_deg"),
               &radius = column(c, "radius_m"), &seed = column(c, "seed_climb_mps"),
               &ours = column(c, "climb_mps");
    for (std::size_t i = 0; i < bank.size(); ++i) {
      data += fmt::format("{} {:.8g} {:.8g} # bank {:g} deg, pitch {:g} deg, radius {:g} m\n",
                          i + 1, seed[i], ours[i], bank[i], pitch[i], radius[i]);
    }
    set.add_data("trade_bank.dat", data);
    set.add_figure("trade_bank",
                   "set xlabel 'row of Table 1-5 (bank, pitch, tracked radius: trade_bank.md)'\n" +
                       bar_chart("Climb rate in the first thermal for each bank, pitch and "
                                 "tracked radius",
                                 "rate of climb (m/s)", "seed", "ours", "trade_bank.dat"));
  } else if (kind == "mass") {
    const auto &mass = column(c, "mass_kg"), &area = column(c, "wing_area_m2"),
               &seed = column(c, "seed_final_pe"), &ours = column(c, "final_pe_j");
    for (std::size_t i = 0; i < mass.size(); ++i) {
      data += fmt::format("{} {:.8g} {:.8g}\n",
                          data_label(fmt::format("m {:.3g} kg, S {:.4g} m²", mass[i], area[i])),
                          seed[i], ours[i]);
    }
    set.add_data("trade_mass.dat", data);
    set.add_figure("trade_mass",
                   bar_chart("Potential energy after 2 minutes for each glider mass and wing area",
                             "final potential energy m g h (J)", "seed", "ours", "trade_mass.dat"));
  } else {
    const auto &cd0 = column(c, "drag_0"), &e = column(c, "oswald_efficiency"),
               &climb1 = column(c, "climb_rate_thermal1_mps"),
               &climb2 = column(c, "climb_rate_thermal2_mps");
    std::vector<double> efficiencies(e);
    std::sort(efficiencies.begin(), efficiencies.end());
    efficiencies.erase(std::unique(efficiencies.begin(), efficiencies.end()), efficiencies.end());
    data = "# CD0 climb_thermal1 climb_thermal2 (m/s); one block per Oswald efficiency\n";
    for (double ek : efficiencies) {
      std::vector<std::size_t> rows;
      for (std::size_t i = 0; i < e.size(); ++i)
        if (e[i] == ek) rows.push_back(i);
      std::sort(rows.begin(), rows.end(), [&](auto a, auto b) { return cd0[a] < cd0[b]; });
      data += fmt::format("# e = {:g}\n", ek);
      for (std::size_t i : rows) {
        data += fmt::format("{:.8g} {:.8g} {:.8g}\n", cd0[i], climb1[i], climb2[i]);
      }
      data += "\n\n";
    }
    set.add_data("trade_drag.dat", data);
    const char* colours[] = {palette::kBlue,   palette::kVermillion, palette::kGreen,
                             palette::kOrange, palette::kPurple,     palette::kSkyBlue};
    std::string gp = fmt::format(
        "set multiplot layout 1,2 title {} margins 0.13,0.96,0.15,0.84 spacing 0.14,0\n"
        "set xlabel 'zero-lift drag CD0'\nset key top right font ',8'\nset xtics 0.01\n",
        two_line_title("Climb rates of the two-thermal mission against the drag polar",
                       "one line per Oswald efficiency e"));
    for (int column_index : {2, 3}) {
      std::vector<std::string> items;
      for (std::size_t k = 0; k < efficiencies.size(); ++k) {
        items.push_back(fmt::format(
            "'trade_drag.dat' index {} using 1:{} with linespoints lw 1.5 pt 7 ps 0.6 lc rgb '{}' "
            "title 'e = {:.3g}'",
            k, column_index, colours[k % 6], efficiencies[k]));
      }
      gp += fmt::format("set ylabel 'climb rate in thermal {} (m/s)'\nplot {}", column_index - 1,
                        join_plot_items(items));
    }
    set.add_figure("trade_drag", gp, 6.5, 4.0);
  }
  return set;
}

}  // namespace updraft::cli
