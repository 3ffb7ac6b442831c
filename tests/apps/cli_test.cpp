// The `updraft` program, run as a subprocess: listing, show, simulate outputs (re-integrated here),
// and the exit code / one-line message contract for bad input.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "app_run.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft {
namespace {

namespace fs = std::filesystem;

using apptest::expect_usage_error;
using apptest::kBinary;

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("updraft_cli_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  fs::path path_;
};

// Runs updraft with the arguments inside `cwd`; with timeout_s > 0, killed after that many seconds.
RunResult run(const std::vector<std::string>& args, const fs::path& cwd, int timeout_s = 0) {
  return run_updraft(args, cwd, {}, timeout_s);
}

bool empty_dir(const fs::path& p) { return fs::is_directory(p) && fs::is_empty(p); }

struct Csv {
  std::string header;
  std::vector<std::vector<double>> rows;
};

Csv read_csv(const fs::path& p) {
  std::ifstream in(p);
  Csv csv;
  std::getline(in, csv.header);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    csv.rows.push_back(row);
  }
  return csv;
}

TEST(Cli, BinaryExists) { ASSERT_TRUE(fs::exists(kBinary)) << kBinary; }

TEST(Cli, VersionAndHelpExitZero) {
  TempDir dir;
  const RunResult v = run({"--version"}, dir.path());
  EXPECT_EQ(v.code, 0);
  EXPECT_EQ(v.out.rfind("updraft ", 0), 0u) << v.out;
  const RunResult h = run({"--help"}, dir.path());
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("simulate"), std::string::npos);
  EXPECT_EQ(run({"simulate", "--help"}, dir.path()).code, 0);
}

TEST(Cli, HelpCommandShowsTheCommandsHelp) {
  TempDir dir;
  const RunResult all = run({"help"}, dir.path());
  EXPECT_EQ(all.code, 0);
  EXPECT_NE(all.out.find("Usage: updraft"), std::string::npos) << all.out;
  const RunResult solve = run({"help", "solve"}, dir.path());
  EXPECT_EQ(solve.code, 0);
  EXPECT_NE(solve.out.find("Usage: updraft solve"), std::string::npos) << solve.out;
  expect_usage_error(run({"help", "frob"}, dir.path()), "unknown subcommand 'frob'");
  expect_usage_error(run({"help", "solve", "bench"}, dir.path()), "at most one command");
}

// A mistyped flag is named, even when a required option is missing too, and every error points
// at the subcommand's help.
TEST(Cli, UnknownFlagsAreNamedWithTheCommandsHelp) {
  TempDir dir;
  expect_usage_error(run({"solve", "S1", "--frob"}, dir.path()),
                     "unknown flag '--frob' (see 'updraft solve --help')");
  expect_usage_error(run({"solve", "S1", "--solver", "pso", "--frob=3"}, dir.path()),
                     "unknown flag '--frob' (see 'updraft solve --help')");
  expect_usage_error(run({"--frob"}, dir.path()), "unknown flag '--frob' (see 'updraft --help')");
  expect_usage_error(run({"solve", "--frob"}, dir.path()),
                     "unknown flag '--frob' (see 'updraft solve --help')");
  expect_usage_error(run({"solve"}, dir.path()),
                     "scenario is required (see 'updraft solve --help')");
  expect_usage_error(run({"bench", "--seeds=x"}, dir.path()), "(see 'updraft bench --help')");
}

TEST(Cli, ScenariosListsEveryBuiltin) {
  TempDir dir;
  const RunResult r = run({"scenarios"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream lines(r.out);
  std::string line;
  std::vector<std::string> ids;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string id, kind;
    words >> id >> kind;
    ids.push_back(id);
    EXPECT_TRUE(kind == "closed_cycle" || kind == "receding_horizon") << line;
    EXPECT_EQ(to_string(load_scenario(id).kind), kind);
  }
  EXPECT_EQ(ids, builtin_scenario_ids());
}

TEST(Cli, ShowSaysWhereTheScenarioCameFrom) {
  TempDir dir;
  const RunResult r = run({"show", "S1"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("source: builtin:S1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("problems/scenarios/S1.toml"), std::string::npos);
  EXPECT_NE(r.out.find("0.01731301939"), std::string::npos);  // derived k
  const fs::path file = fs::path(UPDRAFT_SOURCE_DIR) / "problems/scenarios/M2.toml";
  const RunResult f = run({"show", file.string()}, dir.path());
  ASSERT_EQ(f.code, 0) << f.err;
  EXPECT_NE(f.out.find("source: " + file.string()), std::string::npos);
}

// The key lines of a scenario file: (line index, "<table path>.<key>", key).
struct ScenarioKey {
  std::size_t line;
  std::string path;
  std::string key;
};

std::vector<ScenarioKey> scenario_keys(const std::vector<std::string>& lines) {
  std::vector<ScenarioKey> keys;
  std::string table;
  int components = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (l == "[[wind.components]]" || l.rfind("[[wind.components]] ", 0) == 0) {
      table = "wind.components[" + std::to_string(components++) + "]";
    } else if (l.rfind('[', 0) == 0) {
      table = l.substr(1, l.find(']') - 1);
    } else if (!l.empty() && l[0] != '#' && l.find(" = ") != std::string::npos) {
      const std::string key = l.substr(0, l.find(" = "));
      keys.push_back({i, table.empty() ? key : table + "." + key, key});
    }
  }
  return keys;
}

void write_without(const fs::path& file, const std::vector<std::string>& lines, std::size_t skip) {
  std::ofstream out(file);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (i != skip) out << lines[i] << "\n";
  }
}

// Every key of S1.toml removed in turn: refused with exit code 2 naming the key without a base,
// taken from S1 (and listed by show) with `base = "S1"`.
TEST(Cli, ShowRefusesAScenarioMissingAKeyUnlessItsBaseHasIt) {
  TempDir dir;
  std::vector<std::string> lines;
  {
    std::istringstream in(builtin_scenario_text("S1"));
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  const std::vector<ScenarioKey> keys = scenario_keys(lines);
  ASSERT_GE(keys.size(), 50u);
  for (const ScenarioKey& k : keys) {
    if (k.key == "description") continue;  // optional
    SCOPED_TRACE(k.path);
    write_without(dir.path() / "s.toml", lines, k.line);
    const RunResult r = run({"show", "s.toml"}, dir.path());
    expect_usage_error(r, "missing required key");
    // An angle is named by its radian spelling first ("... (or bank_max_deg)").
    std::string named = k.path;
    for (const auto& [deg, rad] : {std::pair{"_deg_s", "_rad_s"}, std::pair{"_deg", "_rad"}}) {
      const std::string d(deg);
      if (named.size() > d.size() && named.compare(named.size() - d.size(), d.size(), d) == 0) {
        named = named.substr(0, named.size() - d.size()) + rad;
        break;
      }
    }
    EXPECT_NE(r.err.find("s.toml: " + named + ": missing required key"), std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find(k.key), std::string::npos) << r.err;
  }
  std::vector<std::string> based = lines;
  based.insert(based.begin(), "base = \"S1\"");
  const std::string s1 = run({"show", "S1"}, dir.path()).out;
  const std::string s1_values = s1.substr(s1.find("\nglider\n"));
  int taken = 0;
  for (const ScenarioKey& k : scenario_keys(based)) {
    if (k.key == "id" || k.key == "base" || k.key == "description" ||
        k.path.rfind("wind.components", 0) == 0) {
      continue;  // the file's own, not inherited, or in an array the file replaces whole
    }
    SCOPED_TRACE(k.path);
    write_without(dir.path() / "b.toml", based, k.line);
    const RunResult r = run({"show", "b.toml"}, dir.path());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("base: S1 (builtin:S1); 1 value(s) inherited from it"), std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find(" " + k.path + "\n"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.substr(r.out.find("\nglider\n")), s1_values);
    ++taken;
  }
  EXPECT_GE(taken, 40);
}

TEST(Cli, AChangedGliderUnderTheBaseGuessIsNoted) {
  TempDir dir;
  std::ofstream(dir.path() / "heavy.toml")
      << "base = \"S1\"\nid = \"S1-heavy\"\n[glider]\nmass_kg = 2.5\n";
  const RunResult show = run({"show", "heavy.toml"}, dir.path());
  ASSERT_EQ(show.code, 0) << show.err;
  EXPECT_NE(show.out.find("  note: the initial guess is S1's"), std::string::npos) << show.out;
  EXPECT_EQ(show.out.find("glider.mass_kg"), std::string::npos) << show.out;
  EXPECT_NE(show.out.find("glider.cd0"), std::string::npos) << show.out;
  const RunResult sim = run({"simulate", "heavy.toml", "--out", "o"}, dir.path());
  ASSERT_EQ(sim.code, 0) << sim.err;
  EXPECT_EQ(sim.err.rfind("note: S1-heavy: the initial guess is S1's", 0), 0u) << sim.err;
  EXPECT_EQ(sim.err.find('\n'), sim.err.size() - 1) << "not one line: " << sim.err;
  // A builtin: no note.
  const RunResult s1 = run({"simulate", "S1", "--out", "s1"}, dir.path());
  ASSERT_EQ(s1.code, 0) << s1.err;
  EXPECT_EQ(s1.err, "");
  std::ofstream(dir.path() / "k.toml") << "base = \"M1\"\nid = \"x\"\nkind = \"closed_cycle\"\n";
  expect_usage_error(run({"show", "k.toml"}, dir.path()),
                     "k.toml: kind: must match base M1's kind \"receding_horizon\"");
  std::ofstream(dir.path() / "u.toml") << "base = \"S7\"\nid = \"x\"\n";
  expect_usage_error(run({"simulate", "u.toml", "--out", "u"}, dir.path()),
                     "u.toml: base: must be a builtin scenario id");
  EXPECT_FALSE(fs::exists(dir.path() / "u"));
}

// Re-integrates every step of the CSV with RK4 using the CSV's own controls: row k at the start,
// (row k + row k+1) / 2 at the midpoint, row k+1 at the end.
//
// Tolerance. The program's RK4 uses the exact control u(t_k + h/2) at the two midpoint stages. For
// a C1 piecewise cubic whose u'' is bounded by U2 on the step, |u(t + h/2) - (u(t) + u(t+h))/2|
// <= h^2/8 U2 =: delta (Peano kernel of the midpoint-minus-trapezoid functional). A control error
// delta in stages 2 and 3 changes k2 by F_u delta, k3 by F_u delta + (h/2) F_x dk2 and k4 by
// h F_x dk3 to first order (F = df/d[x, u] at the midpoint), hence the step by
// (h/6)(2 dk2 + 2 dk3 + dk4), about (2h/3) |F_u| delta; we bound this in absolute values, allow
// 1.5x for the linearization, plus rounding of a few ulps of the state: 1e-11 (1 + |x|). U2 is
// computed exactly from the guess's Hermite nodes: u'' is linear on each segment with endpoint
// values (6 (u1 - u0) / d - 4 m0 - 2 m1) / d and
// (-6 (u1 - u0) / d + 2 m0 + 4 m1) / d, d = tf / segments.
void reintegrate(const std::string& id, const fs::path& out_dir, double* max_delta_used) {
  const Scenario s = load_scenario(id);
  const ScenarioProblem p = build_problem(s);
  const SingleShooting ss(p.ocp, p.controls, p.steps);
  Vector x0(6), theta(p.controls.num_parameters()), par(0);
  double tf = 0.0;
  ss.layout().unpack(p.guess, x0, theta, par, tf);

  // Bound on |u''| per control channel.
  double u2[2] = {0.0, 0.0};
  for (int c = 0; c < 2; ++c) {
    const ControlChannelSpec& ch = p.controls.channels()[c];
    if (ch.kind != ControlKind::kCubicHermite) continue;
    const int n = ch.segments, off = p.controls.offset(c);
    const double d = tf / n;
    for (int j = 0; j < n; ++j) {
      const int j1 = ch.periodic ? (j + 1) % n : j + 1;
      const double a0 = theta(off + 2 * j), m0 = theta(off + 2 * j + 1);
      const double a1 = theta(off + 2 * j1), m1 = theta(off + 2 * j1 + 1);
      u2[c] = std::max({u2[c], std::abs((6 * (a1 - a0) / d - 4 * m0 - 2 * m1) / d),
                        std::abs((-6 * (a1 - a0) / d + 2 * m0 + 4 * m1) / d)});
    }
  }

  const Csv csv = read_csv(out_dir / "trajectory.csv");
  ASSERT_EQ(csv.header, "t,x,y,h,V,gamma,psi,phi,CL,Wx,Wy,Wz");
  ASSERT_EQ(csv.rows.size(), static_cast<std::size_t>(p.steps + 1));
  EXPECT_EQ(csv.rows.front()[0], 0.0);
  EXPECT_NEAR(csv.rows.back()[0], tf, 1e-12 * tf);

  const Ocp& ocp = *p.ocp;
  auto f = [&](const Vector& x, const Vector& u) {
    Vector xd(6);
    ocp.dynamics(0.0, x, u, par, xd);
    return xd;
  };
  double worst_ratio = 0.0;
  *max_delta_used = 0.0;
  for (std::size_t k = 0; k + 1 < csv.rows.size(); ++k) {
    const std::vector<double>& a = csv.rows[k];
    const std::vector<double>& b = csv.rows[k + 1];
    ASSERT_EQ(a.size(), 12u);
    const double h = b[0] - a[0];
    Vector x(6), xn(6), ua(2), ub(2);
    for (int i = 0; i < 6; ++i) x(i) = a[1 + i], xn(i) = b[1 + i];
    ua << a[7], a[8];
    ub << b[7], b[8];
    const Vector um = 0.5 * (ua + ub);
    const Vector k1 = f(x, ua);
    const Vector k2 = f(x + 0.5 * h * k1, um);
    const Vector k3 = f(x + 0.5 * h * k2, um);
    const Vector k4 = f(x + h * k3, ub);
    const Vector pred = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);

    // |df/du| at the midpoint state.
    Vector z = make_stage_point(a[0] + 0.5 * h, x + 0.5 * h * k1, um, par);
    Vector xd(6);
    Matrix jac(6, ocp.dimensions().nz());
    ocp.dynamics_jacobian(z(0), z.segment(1, 6), z.segment(7, 2), par, xd, jac);
    const double delta[2] = {h * h / 8.0 * u2[0], h * h / 8.0 * u2[1]};
    *max_delta_used = std::max({*max_delta_used, delta[0], delta[1]});
    // Linearized propagation of the midpoint control error through the stages, in absolute
    // values: e2 = |F_u| delta, e3 = |F_u| delta + (h/2) |F_x| e2, e4 = h |F_x| e3 (the end-point
    // control is exact), step error (h/6)(2 e2 + 2 e3 + e4).
    const Matrix fx = jac.block(0, 1, 6, 6).cwiseAbs();
    const Matrix fu = jac.block(0, 7, 6, 2).cwiseAbs();
    const Vector du = Eigen::Vector2d(delta[0], delta[1]);
    const Vector e2 = fu * du;
    const Vector e3 = fu * du + 0.5 * h * fx * e2;
    const Vector e4 = h * fx * e3;
    const Vector control_term = 1.5 * (h / 6.0) * (2.0 * e2 + 2.0 * e3 + e4);
    for (int i = 0; i < 6; ++i) {
      const double tol = control_term(i) + 1e-11 * (1.0 + std::abs(xn(i)));
      const double err = std::abs(pred(i) - xn(i));
      worst_ratio = std::max(worst_ratio, err / tol);
      ASSERT_LE(err, tol) << id << " step " << k << " state " << i;
    }
    // The wind columns are the scenario's wind at the row.
    const WindSample<double> w = s.wind.evaluate<double>(Eigen::Vector3d(a[1], a[2], a[3]), a[0]);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(w.velocity(i), a[9 + i]);
  }
  ::testing::Test::RecordProperty(id + "_worst_error_over_tolerance", std::to_string(worst_ratio));
}

TEST(Cli, SimulateS1WritesReintegrableTrajectoryAndSummary) {
  TempDir dir;
  const RunResult r = run({"simulate", "S1", "--out", "tmp"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_NE(r.out.find("altitude gain"), std::string::npos);
  const fs::path out = dir.path() / "tmp";
  // Only the two files and the output folder's mark: no temporaries left behind.
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{".updraft-output", "summary.json", "trajectory.csv"}));

  double delta = -1.0;
  reintegrate("S1", out, &delta);
  EXPECT_EQ(delta, 0.0);  // S1's guess has a constant bank: midpoint = average exactly

  const Csv csv = read_csv(out / "trajectory.csv");
  const nlohmann::json j = nlohmann::json::parse(read_text(out / "summary.json"));
  EXPECT_EQ(j["scenario"], "S1");
  EXPECT_EQ(j["kind"], "closed_cycle");
  EXPECT_EQ(j["steps"], 200);
  EXPECT_DOUBLE_EQ(j["tf_s"].get<double>(), csv.rows.back()[0]);
  const double gain = csv.rows.back()[3] - csv.rows.front()[3];
  EXPECT_NEAR(j["altitude_gain_m"].get<double>(), gain, 1e-12 * (1.0 + std::abs(gain)));
  const auto& res = j["closure_residuals"];
  EXPECT_NEAR(res["x_m"].get<double>(), csv.rows.back()[1] - csv.rows.front()[1], 1e-12);
  EXPECT_NEAR(res["psi_rad"].get<double>(),
              csv.rows.back()[6] - csv.rows.front()[6] - 2.0 * std::numbers::pi, 1e-12);
  double vmin = 1e300, vmax = -1e300, bank = 0.0;
  for (const auto& row : csv.rows) {
    vmin = std::min(vmin, row[4]);
    vmax = std::max(vmax, row[4]);
    bank = std::max(bank, std::abs(row[7]));
  }
  EXPECT_EQ(j["min_airspeed_mps"].get<double>(), vmin);
  EXPECT_EQ(j["max_airspeed_mps"].get<double>(), vmax);
  EXPECT_EQ(j["max_bank_rad"].get<double>(), bank);
  EXPECT_EQ(j["final_state"]["h_m"].get<double>(), csv.rows.back()[3]);
  EXPECT_EQ(j["files"], nlohmann::json({"trajectory.csv", "summary.json"}));
}

// `updraft mpc`: summary.json reports the largest flown rate of each control, recomputed here
// from the rows of trajectory.csv (the first step from the scenario's guess), the bounds of the
// scenario's [bounds] and whether each held; the printed line says so too.
TEST(Cli, MpcSummaryReportsTheLargestControlRatesAndTheirBounds) {
  TempDir dir;
  const RunResult r = run({"mpc", "M1", "--duration", "1.5", "--out", "m1"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("max bank rate"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bound 45 deg/s held"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(bound 0.5 1/s held)"), std::string::npos) << r.out;
  const fs::path out = dir.path() / "m1";
  const Csv csv = read_csv(out / "trajectory.csv");
  const nlohmann::json j = nlohmann::json::parse(read_text(out / "summary.json"));
  const Scenario s = load_scenario("M1");
  const double dt = j["update_interval_s"].get<double>();
  ASSERT_EQ(csv.rows.size(), 31u);
  double prev_phi = s.receding_horizon.guess_controls(kPhi);
  double prev_cl = s.receding_horizon.guess_controls(kCL);
  double bank_rate = 0.0, cl_rate = 0.0;
  for (const auto& row : csv.rows) {
    bank_rate = std::max(bank_rate, std::abs(row[7] - prev_phi) / dt);
    cl_rate = std::max(cl_rate, std::abs(row[8] - prev_cl) / dt);
    prev_phi = row[7];
    prev_cl = row[8];
  }
  EXPECT_GT(bank_rate, 0.0);
  EXPECT_EQ(j["max_bank_rate_rad_s"].get<double>(), bank_rate);
  EXPECT_NEAR(j["max_bank_rate_dps"].get<double>(), bank_rate * 180.0 / std::numbers::pi, 1e-12);
  EXPECT_EQ(j["max_cl_rate_per_s"].get<double>(), cl_rate);
  EXPECT_EQ(j["bank_rate_bound_rad_s"].get<double>(), s.control_rate_bounds.upper(kPhi));
  EXPECT_NEAR(j["bank_rate_bound_dps"].get<double>(), 45.0, 1e-12);
  EXPECT_EQ(j["cl_rate_bound_per_s"].get<double>(), 0.5);
  EXPECT_EQ(j["bank_rate_bound_held"].get<bool>(), bank_rate <= s.control_rate_bounds.upper(kPhi));
  EXPECT_EQ(j["cl_rate_bound_held"].get<bool>(), cl_rate <= 0.5);
  EXPECT_TRUE(j["bank_rate_bound_held"].get<bool>());
  EXPECT_TRUE(j["cl_rate_bound_held"].get<bool>());
}

TEST(Cli, SimulateS2ReintegratesWithinTheHermiteMidpointBound) {
  TempDir dir;
  const RunResult r = run({"simulate", "S2", "--out", "s2"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  double delta = -1.0;
  reintegrate("S2", dir.path() / "s2", &delta);
  EXPECT_GT(delta, 0.0);  // the sine bank has u'' != 0: the bound is exercised
}

TEST(Cli, SimulateDefaultsToOutId) {
  TempDir dir;
  const RunResult r = run({"simulate", "M1"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir.path() / "out/M1/trajectory.csv"));
  EXPECT_TRUE(fs::exists(dir.path() / "out/M1/summary.json"));
  EXPECT_EQ(read_csv(dir.path() / "out/M1/trajectory.csv").rows.size(), 201u);
}

TEST(Cli, UnknownSubcommand) {
  TempDir dir;
  expect_usage_error(run({"frobnicate"}, dir.path()), "frobnicate");
}

TEST(Cli, UnknownFlag) {
  TempDir dir;
  expect_usage_error(run({"simulate", "S1", "--frobnicate", "--out", "o"}, dir.path()),
                     "--frobnicate");
  EXPECT_FALSE(fs::exists(dir.path() / "o"));
  expect_usage_error(run({"--frobnicate"}, dir.path()), "");
}

TEST(Cli, MissingArgument) {
  TempDir dir;
  expect_usage_error(run({"show"}, dir.path()), "scenario");
  expect_usage_error(run({"simulate", "S1", "--out"}, dir.path()), "--out");
  expect_usage_error(run({}, dir.path()), "subcommand");
}

TEST(Cli, MissingFile) {
  TempDir dir;
  expect_usage_error(run({"simulate", "no_such.toml", "--out", "o"}, dir.path()),
                     "no_such.toml: cannot open scenario file");
  EXPECT_FALSE(fs::exists(dir.path() / "o"));
}

TEST(Cli, BadScenarioFileLeavesOutputDirectoryUntouched) {
  TempDir dir;
  const fs::path bad =
      fs::path(UPDRAFT_SOURCE_DIR) / "tests/problems/data/bad_scenarios/negative_outer_radius.toml";
  expect_usage_error(run({"show", bad.string()}, dir.path()),
                     "wind.components[0].outer_radius_m: must be > 0, got -3");
  // A fresh --out is not created, an existing one stays empty.
  expect_usage_error(run({"simulate", bad.string(), "--out", "fresh/nested"}, dir.path()),
                     "outer_radius_m");
  EXPECT_FALSE(fs::exists(dir.path() / "fresh"));
  fs::create_directory(dir.path() / "existing");
  expect_usage_error(run({"simulate", bad.string(), "--out", "existing"}, dir.path()),
                     "outer_radius_m");
  EXPECT_TRUE(empty_dir(dir.path() / "existing"));
}

TEST(Cli, OutInsideARegularFile) {
  TempDir dir;
  std::ofstream(dir.path() / "plain.txt") << "not a directory\n";
  expect_usage_error(run({"simulate", "S1", "--out", "plain.txt/sub"}, dir.path()),
                     "plain.txt/sub");
  expect_usage_error(run({"simulate", "S1", "--out", "plain.txt"}, dir.path()), "not a directory");
  EXPECT_EQ(read_text(dir.path() / "plain.txt"), "not a directory\n");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    names.push_back(e.path().filename().string());
  }
  EXPECT_EQ(names, std::vector<std::string>{"plain.txt"});
}

TEST(Cli, UnwritableOutLeavesNoTemporaries) {
  if (::geteuid() == 0) GTEST_SKIP() << "root ignores directory permissions";
  TempDir dir;
  const fs::path ro = dir.path() / "readonly";
  fs::create_directory(ro);
  fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
  expect_usage_error(run({"simulate", "S1", "--out", "readonly"}, dir.path()), "cannot write");
  fs::permissions(ro, fs::perms::owner_all);
  EXPECT_TRUE(empty_dir(ro));
}

// A failure after the temporaries are written (the final name is taken by a directory, so the
// rename fails even for root): the temporaries are removed and nothing else appears.
TEST(Cli, FailedRenameLeavesNoTemporaries) {
  TempDir dir;
  const fs::path out = dir.path() / "o";
  fs::create_directories(out / "trajectory.csv");
  std::ofstream(out / ".updraft-output") << "an earlier run's folder\n";  // else refused at once
  expect_usage_error(run({"simulate", "S1", "--out", "o"}, dir.path()), "cannot write");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{".updraft-output", "trajectory.csv"}));
  EXPECT_TRUE(empty_dir(out / "trajectory.csv"));
}

// Issue 34: a scenario file or --guess file that is not a regular file (a device that never ends,
// a named pipe nobody writes, a directory) or is larger than kMaxInputFileBytes is refused at once.
TEST(Cli, InputFilesMustBeRegularFilesBelowTheSizeLimit) {
  TempDir dir;
  expect_usage_error(run({"show", "/dev/zero"}, dir.path(), 20), "/dev/zero: not a regular file");
  ASSERT_EQ(::mkfifo((dir.path() / "fifo").c_str(), 0600), 0);
  expect_usage_error(run({"show", "fifo"}, dir.path(), 20), "fifo: not a regular file");
  expect_usage_error(run({"simulate", "fifo", "--out", "o"}, dir.path(), 20),
                     "fifo: not a regular file");
  expect_usage_error(run({"show", "."}, dir.path(), 20), ".: not a regular file");
  {
    std::ofstream big(dir.path() / "big.toml");
    big << "id = \"big\"\n";
  }
  fs::resize_file(dir.path() / "big.toml", kMaxInputFileBytes + 1);  // sparse
  expect_usage_error(run({"show", "big.toml"}, dir.path(), 20),
                     "big.toml: scenario file too large");
  fs::copy_file(dir.path() / "big.toml", dir.path() / "big.json");
  expect_usage_error(
      run({"solve", "S1", "--solver", "sqp", "--guess", "big.json", "--out", "o"}, dir.path(), 20),
      "--guess big.json: too large");
  EXPECT_FALSE(fs::exists(dir.path() / "o"));
}

// Issue 34: out-of-range values of --duration, --max-time, --presmooth and --out are refused with
// one line naming the flag and the value, and nothing is written.
TEST(Cli, OutOfRangeFlagValuesAreRefused) {
  TempDir dir;
  for (const std::string d : {"-1", "0", "1e308", "1e12", "86400.5", "inf", "nan"}) {
    SCOPED_TRACE(d);
    expect_usage_error(run({"mpc", "M1", "--duration", d, "--out", "o"}, dir.path(), 20),
                       "--duration must be a finite number of seconds in (0, 86400], got ");
  }
  expect_usage_error(run({"mpc", "M1", "--duration", "-1", "--out", "o"}, dir.path(), 20),
                     "got -1");
  expect_usage_error(
      run({"solve", "S1", "--solver", "sqp", "--max-time", "1e999", "--out", "o"}, dir.path(), 20),
      "--max-time must be a finite number of seconds > 0, got inf");
  expect_usage_error(
      run({"solve", "S1", "--solver", "sqp", "--presmooth", "", "--out", "o"}, dir.path(), 20),
      "--presmooth must be comma-separated widths in metres or none, got ''");
  for (const std::string cmd : {"simulate", "mpc"}) {
    SCOPED_TRACE(cmd);
    expect_usage_error(run({cmd, cmd == "mpc" ? "M1" : "S1", "--out", ""}, dir.path(), 20),
                       "--out: must name a directory, got ''");
  }
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    names.push_back(e.path().filename().string());
  }
  EXPECT_EQ(names, std::vector<std::string>{});
}

// Issue 34: --out as users type it: a trailing slash (shell completion), "." and ".." components.
TEST(Cli, OutPathsAsUsersTypeThem) {
  TempDir dir;
  fs::create_directory(dir.path() / "a");
  for (const auto& [out, where] : std::vector<std::pair<std::string, std::string>>{
           {"x/", "x"}, {"./x/./y/.", "x/y"}, {"a/../b", "b"}, {"c//d/", "c/d"}}) {
    SCOPED_TRACE(out);
    const RunResult r = run({"simulate", "S1", "--out", out}, dir.path(), 60);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::is_regular_file(dir.path() / where / "trajectory.csv"));
    EXPECT_TRUE(fs::is_regular_file(dir.path() / where / "summary.json"));
  }
  EXPECT_TRUE(empty_dir(dir.path() / "a"));
}

}  // namespace
// `updraft mpc --rti-shifted-iterations`: needs --rti and a count in [1, 8] (one line naming the
// flag, exit 2, nothing written); summary.json reports it with the mean iterations per update.
TEST(Cli, MpcRtiShiftedIterations) {
  TempDir dir;
  for (const std::string v : {"0", "9", "-1"}) {
    SCOPED_TRACE(v);
    expect_usage_error(
        run({"mpc", "M3", "--rti", "--rti-shifted-iterations", v, "--out", "o"}, dir.path(), 20),
        "--rti-shifted-iterations must be in [1, 8], got " + v);
  }
  expect_usage_error(
      run({"mpc", "M3", "--rti-shifted-iterations", "2", "--out", "o"}, dir.path(), 20),
      "mpc: --rti-shifted-iterations needs --rti");
  EXPECT_FALSE(fs::exists(dir.path() / "o"));
  const RunResult r =
      run({"mpc", "M1", "--rti", "--rti-shifted-iterations", "3", "--duration", "1", "--out", "r"},
          dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(read_text(dir.path() / "r" / "summary.json"));
  EXPECT_EQ(j["rti_shifted_iterations"], 3);
  EXPECT_EQ(j["sqp_iterations_per_update"], 1);
  EXPECT_EQ(j["mean_sqp_iterations_per_update"].get<double>(),
            j["sqp_iterations"].get<double>() / j["updates"].get<double>());
}

// `updraft mpc --worker`: adaptive or always, with two threads (one line naming the flag, exit 2,
// nothing written otherwise); summary.json says which, and the flight is the same either way.
TEST(Cli, MpcWorker) {
  TempDir dir;
  expect_usage_error(
      run({"mpc", "M1", "--threads", "2", "--worker", "sometimes", "--out", "o"}, dir.path(), 20),
      "--worker must be adaptive or always, got sometimes");
  expect_usage_error(
      run({"mpc", "M1", "--threads", "1", "--worker", "always", "--out", "o"}, dir.path(), 20),
      "mpc: --worker needs two SQP threads (--threads 1 gives 1)");
  EXPECT_FALSE(fs::exists(dir.path() / "o"));
  std::string trajectory[2];
  const char* modes[2] = {"adaptive", "always"};
  for (int k = 0; k < 2; ++k) {
    const std::string out = std::string("w-") + modes[k];
    const RunResult r =
        run({"mpc", "M1", "--threads", "2", "--worker", modes[k], "--duration", "2", "--out", out},
            dir.path());
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(read_text(dir.path() / out / "summary.json"));
    EXPECT_EQ(j["threads"], 2);
    EXPECT_EQ(j["worker"], modes[k]);
    trajectory[k] = read_text(dir.path() / out / "trajectory.csv");
  }
  EXPECT_EQ(trajectory[0], trajectory[1]);
}

// `updraft mpc --estimate`: bad estimation settings are refused with one line naming the flag
// (exit 2, nothing written); a short run writes estimate.csv and the summary's estimation block.
TEST(Cli, MpcEstimateSettings) {
  TempDir dir;
  for (const std::string v : {"-0.1", "nan", "inf"}) {
    SCOPED_TRACE(v);
    expect_usage_error(
        run({"mpc", "M3", "--estimate", "--sensor-noise", v, "--out", "o"}, dir.path(), 20),
        "--sensor-noise must be a finite number of m/s >= 0, got ");
  }
  expect_usage_error(
      run({"mpc", "M3", "--estimate", "--particles", "3", "--out", "o"}, dir.path(), 20),
      "--particles must be in [10, 1000000], got 3");
  expect_usage_error(run({"mpc", "M3", "--sensor-noise", "0.2", "--out", "o"}, dir.path(), 20),
                     "--sensor-noise and --particles need --estimate");
  expect_usage_error(run({"mpc", "M3", "--estimator", "lead_s=1", "--out", "o"}, dir.path(), 20),
                     "--estimator needs --estimate");
  const std::pair<const char*, const char*> bad_estimator[] = {
      {"lead_s=-1", "--estimator lead_s: MpcOptions.estimate_lead_s must be in [0, 60], got -1"},
      {"lead_s=nan", "--estimator lead_s: value 'nan' is not a finite number"},
      {"likelihood_sigma_mps=0",
       "--estimator likelihood_sigma_mps: ThermalEstimatorOptions.likelihood_sigma_mps must be "
       "finite and > 0, got 0"},
      {"prior_velocity_sigma_mps=-0.5",
       "--estimator prior_velocity_sigma_mps: ThermalEstimatorOptions.prior_velocity_sigma_mps "
       "must be finite and >= 0, got -0.5"},
      {"measurement=fuzzy", "--estimator measurement: value 'fuzzy' is not exact or plain"},
      {"colour=1", "--estimator colour: unknown key"},
      {"lead_s", "--estimator 'lead_s': expected key=value"}};
  for (const auto& [setting, message] : bad_estimator) {
    SCOPED_TRACE(setting);
    expect_usage_error(
        run({"mpc", "M3", "--estimate", "--estimator", setting, "--out", "o"}, dir.path(), 20),
        message);
  }
  EXPECT_FALSE(fs::exists(dir.path() / "o"));
  const RunResult r = run({"mpc", "M3", "--estimate", "--set", "thermal.x_center_m=15",
                           "--duration", "1", "--particles", "200", "--out", "e"},
                          dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir.path() / "e" / "estimate.csv"));
  const std::string summary = read_text(dir.path() / "e" / "summary.json");
  EXPECT_NE(summary.find("\"final_centre_error_m\""), std::string::npos);
  // --estimator settings reach the filter and the summary.
  const RunResult plain = run({"mpc", "M3", "--estimate", "--duration", "1", "--particles", "200",
                               "--estimator", "measurement=plain", "lead_s=0", "--out", "p"},
                              dir.path());
  ASSERT_EQ(plain.code, 0) << plain.err;
  const std::string ps = read_text(dir.path() / "p" / "summary.json");
  EXPECT_NE(ps.find("\"measurement\": \"plain\""), std::string::npos);
  EXPECT_NE(ps.find("\"lead_s\": 0.0"), std::string::npos);
  EXPECT_NE(read_text(dir.path() / "p" / "estimate.csv"),
            read_text(dir.path() / "e" / "estimate.csv"));
}

}  // namespace updraft
