// updraft static-soar [FILE] [--out DIR] [--plot] [--quiet|--verbose]: the two-thermal
// static-soaring mission of the 6DOF glider under the Taylor-series NMPC. Writes
// DIR/trajectory.csv, DIR/summary.json and, with --plot, the figures (PNG and SVG, rendered by
// gnuplot), all or nothing. Default DIR = out/<scenario id>.

#include <fcntl.h>
#include <fmt/core.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "command.hpp"
#include "common_flags.hpp"
#include "output.hpp"
#include "output_folder.hpp"
#include "plot.hpp"
#include "progress.hpp"
#include "updraft/control/static_soar.hpp"

namespace updraft::cli {

namespace {

namespace fs = std::filesystem;
using namespace updraft::control;

struct StaticSoarOptions {
  std::string scenario;
  std::string out;
  bool plot = false;
};

const std::vector<std::string>& csv_columns() {
  static const std::vector<std::string> c = {
      "t",  "x",        "y",     "h",    "psi",         "theta",       "phi",      "u",  "v",
      "w",  "p",        "q",     "r",    "aileron",     "flap",        "elevator", "Wx", "Wy",
      "Wz", "airspeed", "alpha", "beta", "psi_desired", "phi_desired", "phase"};
  return c;
}

std::string trajectory_csv(const StaticSoarResult& r) {
  CsvWriter csv(csv_columns());
  std::vector<double> row(csv_columns().size());
  for (const StaticSoarSample& s : r.samples) {
    std::size_t i = 0;
    row[i++] = s.t;
    for (int k = 0; k < 12; ++k) row[i++] = s.x(k);
    for (int k = 0; k < 3; ++k) row[i++] = s.delta(k);
    for (int k = 0; k < 3; ++k) row[i++] = s.wind(k);
    row[i++] = s.airspeed_mps;
    row[i++] = s.alpha_rad;
    row[i++] = s.beta_rad;
    row[i++] = s.psi_desired_rad;
    row[i++] = s.phi_desired_rad;
    row[i++] = s.phase;
    csv.row(row);
  }
  return csv.text();
}

nlohmann::ordered_json summary_json(const StaticSoarScenario& sc, const StaticSoarResult& r) {
  nlohmann::ordered_json j;
  j["scenario"] = sc.id;
  j["source"] = sc.source;
  const SixDofAerodynamics& aero = sc.glider.aero;
  j["force_model"] = sixdof_force_model_name(aero.force_model);
  if (aero.force_model == SixDofForceModel::kBodyAxisLinear) {
    nlohmann::ordered_json& b = j["body_axis_forces"];
    for (const SixDofBodyAxisCoefficient& c : sixdof_body_axis_coefficients()) {
      b[c.name] = aero.body_axis.*c.member;
    }
  }
  j["climb_rate_thermal1_mps"] = r.climb_rate_thermal1_mps;
  j["climb_rate_thermal2_mps"] = r.climb_rate_thermal2_mps;
  j["circles_to_target"] = r.circles_to_target;
  j["altitude_lost_in_transit_m"] = r.altitude_lost_in_transit_m;
  j["duration_s"] = r.duration_s;
  j["final_altitude_m"] = r.final_altitude_m;
  j["initial_altitude_m"] = sc.initial_state(sixdof::kH);
  j["target_altitude_m"] = sc.target_altitude_m;
  j["time_to_target_s"] = r.time_to_target_s;
  j["time_enter_thermal1_s"] = r.time_enter_thermal1_s;
  j["time_enter_thermal2_s"] = r.time_enter_thermal2_s;
  j["min_altitude_m"] = r.min_altitude_m;
  j["min_airspeed_mps"] = r.min_airspeed_mps;
  j["max_airspeed_mps"] = r.max_airspeed_mps;
  j["max_abs_bank_rad"] = r.max_abs_bank_rad;
  j["control_updates"] = r.control_updates;
  j["pseudo_inverse_updates"] = r.pseudo_inverse_updates;
  j["climb_rate_fit"] = fmt::format(
      "least-squares slope of h(t) from {} s after entering each circle (1.5 r_dc) "
      "to leaving it (or the end)",
      sc.settle_s);
  j["seed"] = {{"climb_rate_thermal1_mps", 0.5},
               {"climb_rate_thermal2_mps", 0.25},
               {"circles_to_target", 31},
               {"altitude_lost_in_transit_m", 40}};
  j["files"] = {"trajectory.csv", "summary.json"};
  return j;
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

std::string read_binary(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Figure {
  const char* name;
  std::string body;  // gnuplot commands after the terminal/output lines
};

// The figures of paper 1 (Figures 1-2..1-11) from trajectory.csv; columns by name.
std::vector<Figure> figures(const StaticSoarScenario& sc) {
  auto col = [](const char* c) { return fmt::format("(column('{}'))", c); };
  auto deg = [](const char* c) { return fmt::format("(column('{}')*180/pi)", c); };
  std::vector<Figure> f;
  const std::string thermals = fmt::format(
      "set object 1 circle at {},{} size {} fs empty border rgb 'gray'\n"
      "set object 2 circle at {},{} size {} fs empty border rgb 'gray'\n",
      sc.thermals[0].x_center_m, sc.thermals[0].y_center_m, sc.thermals[0].radius_m,
      sc.thermals[1].x_center_m, sc.thermals[1].y_center_m, sc.thermals[1].radius_m);
  f.push_back({"fig1_2_top_view",
               "set title 'Figure 1-2: glider position over the thermal profile Wz (m/s)'\n"
               "set xlabel 'x (m)'\nset ylabel 'y (m)'\nset size ratio -1\nset view map\nset "
               "autoscale xfix\nset autoscale yfix\n"
               "set palette rgbformulae 33,13,10\nset cblabel 'Wz (m/s)'\n" +
                   thermals +
                   "splot 'wind_grid.dat' using 1:2:3 with pm3d notitle, 'trajectory.csv' using " +
                   col("x") + ":" + col("y") +
                   ":(0) with lines lw 1.5 lc rgb 'black' title 'path'\n"});
  f.push_back({"fig1_3_path_3d",
               "set title 'Figure 1-3: glider position time history'\nset xlabel 'x (m)'\n"
               "set ylabel 'y (m)'\nset zlabel 'h (m)'\nset view 60,30\n"
               "splot 'trajectory.csv' using " +
                   col("x") + ":" + col("y") + ":" + col("h") + " with lines lw 1 title 'path'\n"});
  f.push_back({"fig1_4_altitude_wind",
               "set title 'Figure 1-4: altitude and thermal velocity'\nset xlabel 't (s)'\n"
               "set ylabel 'h (m)'\nset y2label 'Wz (m/s)'\nset ytics nomirror\nset y2tics\n"
               "plot 'trajectory.csv' using " +
                   col("t") + ":" + col("h") + " with lines lw 1.5 title 'h', '' using " +
                   col("t") + ":" + col("Wz") + " axes x1y2 with lines title 'Wz'\n"});
  f.push_back({"fig1_5_deflections",
               "set title 'Figure 1-5: control deflections'\nset xlabel 't (s)'\n"
               "set ylabel 'deflection (deg)'\n"
               "plot 'trajectory.csv' using " +
                   col("t") + ":" + deg("aileron") + " with lines title 'aileron', '' using " +
                   col("t") + ":" + deg("flap") + " with lines title 'flap', '' using " + col("t") +
                   ":" + deg("elevator") + " with lines title 'elevator'\n"});
  f.push_back(
      {"fig1_6_heading",
       "set title 'Figure 1-6: desired (open circles) and actual heading'\nset xlabel 't (s)'\n"
       "set ylabel 'heading (deg, wrapped)'\n"
       "wrap(a) = a - 360*floor((a + 180)/360)\n"
       "plot 'trajectory.csv' using " +
           col("t") + ":(wrap(" + deg("psi") + ")) with points pt 7 ps 0.3 title 'psi', '' using " +
           col("t") + ":(wrap(" + deg("psi_desired") +
           ")) with points pt 6 ps 0.3 title 'psi desired'\n"});
  f.push_back({"fig1_7_pitch",
               "set title 'Figure 1-7: pitch angle'\nset xlabel 't (s)'\nset ylabel 'theta (deg)'\n"
               "plot 'trajectory.csv' using " +
                   col("t") + ":" + deg("theta") + " with lines title 'theta'\n"});
  f.push_back({"fig1_8_bank",
               "set title 'Figure 1-8: bank angle'\nset xlabel 't (s)'\nset ylabel 'phi (deg)'\n"
               "plot 'trajectory.csv' using " +
                   col("t") + ":" + deg("phi") + " with lines title 'phi', '' using " + col("t") +
                   ":" + deg("phi_desired") + " with lines dt 2 title 'phi desired'\n"});
  f.push_back({"fig1_9_u",
               "set title 'Figure 1-9: body x velocity'\nset xlabel 't (s)'\n"
               "set ylabel 'u (m/s)'\nplot 'trajectory.csv' using " +
                   col("t") + ":" + col("u") + " with lines title 'u'\n"});
  f.push_back({"fig1_10_v",
               "set title 'Figure 1-10: body y velocity'\nset xlabel 't (s)'\n"
               "set ylabel 'v (m/s)'\nplot 'trajectory.csv' using " +
                   col("t") + ":" + col("v") + " with lines title 'v'\n"});
  f.push_back({"fig1_11_w",
               "set title 'Figure 1-11: body z velocity'\nset xlabel 't (s)'\n"
               "set ylabel 'w (m/s)'\nplot 'trajectory.csv' using " +
                   col("t") + ":" + col("w") + " with lines title 'w'\n"});
  return f;
}

// Renders the figures in a private temporary directory; returns (name, bytes) of every file to
// add to the output (figures, data and script). Throws UsageError / NumericalError.
std::vector<std::pair<std::string, std::string>> render(const StaticSoarScenario& sc,
                                                        const StaticSoarResult& r,
                                                        const std::string& csv) {
  const std::string program = find_gnuplot();
  std::string pattern = (fs::temp_directory_path() / "updraft-static-soar-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    throw UsageError(fmt::format("cannot create a temporary directory: {}", std::strerror(errno)));
  }
  const fs::path tmp = pattern;
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(p, ec);
    }
  } cleanup{tmp};

  // Wz on a grid around the two thermals and the path (t = 0, h of the start).
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  bool first = true;
  auto extend = [&](double x, double y) {
    if (first) {
      x0 = x1 = x;
      y0 = y1 = y;
      first = false;
    }
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  };
  for (const StaticSoarSample& s : r.samples) extend(s.x(0), s.x(1));
  for (const CosineThermal& t : sc.thermals) {
    extend(t.x_center_m - 1.8 * t.radius_m, t.y_center_m - 1.8 * t.radius_m);
    extend(t.x_center_m + 1.8 * t.radius_m, t.y_center_m + 1.8 * t.radius_m);
  }
  std::string grid = "x,y,Wz\n";
  const int n = 120;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      const Eigen::Vector3d p(x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * j / n, 0.0);
      const double wz = sc.wind.evaluate<double>(p, 0.0).velocity(2);
      grid += fmt::format("{:.6g},{:.6g},{:.6g}\n", p(0), p(1), wz);
    }
    grid += "\n";
  }
  std::string script =
      "# Figures 1-2..1-11 of the 6DOF static-soaring run; re-render with `gnuplot plot.gp`.\n";
  const std::vector<Figure> figs = figures(sc);
  for (const Figure& f : figs) {
    for (const char* fmt_name : {"png", "svg"}) {
      script += "reset\nset datafile separator ','\nset datafile columnheaders\nset grid\n";
      if (std::string(fmt_name) == "png") {
        script +=
            "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
            "  set terminal pngcairo size 1000,750 noenhanced font 'Sans,11' background rgb "
            "'white'\n} else {\n  set terminal png size 1000,750 noenhanced\n}\n";
      } else {
        script +=
            "set terminal svg size 1000,750 noenhanced font 'Sans,12' background rgb 'white'\n";
      }
      script += "set output " + quoted(std::string(f.name) + "." + fmt_name) + "\n";
      const std::string& body = f.body;
      script += body + "unset output\n";
    }
  }
  const std::vector<std::pair<std::string, const std::string*>> inputs = {
      {"trajectory.csv", &csv}, {"wind_grid.dat", &grid}, {"plot.gp", &script}};
  for (const auto& [name, text] : inputs) {
    std::ofstream out(tmp / name, std::ios::binary);
    out << *text;
    if (!out) throw UsageError(fmt::format("{}: cannot be written", (tmp / name).string()));
  }
  const int status = run_gnuplot(program, tmp, "plot.gp", tmp / "gnuplot.log");
  if (status != 0) {
    throw NumericalError(fmt::format("gnuplot failed (exit {}): {}", status,
                                     read_binary(tmp / "gnuplot.log").substr(0, 200)));
  }
  std::vector<std::pair<std::string, std::string>> files = {{"wind_grid.dat", grid},
                                                            {"plot.gp", script}};
  for (const Figure& f : figs) {
    for (const char* ext : {".png", ".svg"}) {
      const fs::path p = tmp / (std::string(f.name) + ext);
      if (!fs::exists(p) || fs::file_size(p) == 0) {
        throw NumericalError(fmt::format("gnuplot did not produce {}", p.filename().string()));
      }
      files.emplace_back(p.filename().string(), read_binary(p));
    }
  }
  return files;
}

int static_soar(const StaticSoarOptions& opt) {
  const StaticSoarScenario sc = load_static_soar_scenario(opt.scenario);
  const std::string out = opt.out.empty() ? default_output_dir(sc.id) : opt.out;
  check_output_dir(out, "--out");
  if (opt.plot) find_gnuplot();  // fail before flying, not after
  StaticSoarResult r;
  try {
    ProgressLine progress(fmt::format("static-soar {} ({:g} s of flight)", sc.id, sc.duration_s));
    r = run_static_soar(sc);
  } catch (const std::invalid_argument& e) {
    throw UsageError(sc.source + ": " + e.what());
  } catch (const std::runtime_error& e) {
    throw NumericalError(e.what());
  }
  nlohmann::ordered_json summary = summary_json(sc, r);
  const std::string csv = trajectory_csv(r);
  OutputTransaction files(out);
  files.add("trajectory.csv", csv);
  if (opt.plot) {
    for (auto& [name, bytes] : render(sc, r, csv)) {
      summary["files"].push_back(name);
      files.add(name, std::move(bytes));
    }
  }
  files.add("summary.json", json_text(summary));
  files.commit();

  fmt::print(
      "{}: 6DOF static soaring, {:.6g} s, climb {:.3f} m/s in thermal 1, {:.3f} m/s in "
      "thermal 2\n",
      sc.id, r.duration_s, r.climb_rate_thermal1_mps, r.climb_rate_thermal2_mps);
  fmt::print(
      "  {:.2f} circles to {:.6g} m (t = {:.6g} s), {:.3f} m lost in transit, final "
      "altitude {:.2f} m\n",
      r.circles_to_target, sc.target_altitude_m, r.time_to_target_s, r.altitude_lost_in_transit_m,
      r.final_altitude_m);
  fmt::print("  wrote {}/trajectory.csv, {}/summary.json{}\n", out, out,
             opt.plot ? " and figures fig1_2..fig1_11 (.png, .svg)" : "");
  return kExitOk;
}

}  // namespace

void add_static_soar_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "static-soar",
      "6DOF glider, Taylor-series NMPC: climb in thermal 1, transit, climb in thermal 2");
  auto opt = std::make_shared<StaticSoarOptions>();
  cmd->add_option(
      "scenario", opt->scenario,
      "Scenario file (default: builtin static_soar, problems/scenarios/static_soar.toml)");
  add_out_flag(*cmd, opt->out, "out/<id>");
  add_plot_flags(*cmd, opt->plot);
  add_verbosity_flags(*cmd);
  cmd->callback([&run, opt] { run = [opt] { return static_soar(*opt); }; });
}

}  // namespace updraft::cli
