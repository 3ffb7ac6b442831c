// The sweep file, its cases and rows (studies/sweep.hpp).

#include "updraft/studies/sweep.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

namespace updraft::studies {
namespace {

constexpr const char* kGrid = R"(
base = "S1"
solver = "sqp"
starts = 2
seed = 3
[options]
max-time = 30
[vary]
"wind.0.peak_mps" = [1.3, 1.55, 1.8]
"wind.0.outer_radius_m" = { from = 35.0, to = 45.0, count = 3 }
)";

std::string error_of(const std::string& text) {
  try {
    parse_sweep(text, "bad.toml");
  } catch (const SweepError& e) {
    return e.what();
  }
  return "";
}

TEST(SweepFile, ParsesAGridInTheFilesOrder) {
  const SweepSpec s = parse_sweep(kGrid, "dir/grid.toml");
  EXPECT_EQ(s.base, "S1");
  EXPECT_EQ(s.base_resolved, "S1");  // a builtin id stays
  EXPECT_EQ(s.solver, "sqp");
  EXPECT_EQ(s.starts, 2);
  ASSERT_TRUE(s.seed.has_value());
  EXPECT_EQ(*s.seed, 3u);
  ASSERT_EQ(s.options.size(), 1u);
  EXPECT_EQ(s.options[0].first, "max-time");
  EXPECT_EQ(s.options[0].second, "30");
  // The file's order, not toml++'s alphabetical one.
  EXPECT_EQ(s.parameters(),
            (std::vector<std::string>{"wind.0.peak_mps", "wind.0.outer_radius_m"}));
  EXPECT_EQ(s.axes[1].values, (std::vector<double>{35.0, 40.0, 45.0}));
  EXPECT_EQ(s.hash.size(), 16u);
}

TEST(SweepFile, ABaseFileIsRelativeToTheSweepFile) {
  const SweepSpec s = parse_sweep(
      "base = \"../scenarios/mine.toml\"\nsolver = \"sqp\"\n[vary]\n\"glider.mass_kg\" = [1.5]\n",
      "problems/sweeps/x.toml");
  EXPECT_EQ(s.base_resolved, "problems/scenarios/mine.toml");
}

TEST(SweepFile, TheHashIgnoresLayoutButNotContent) {
  const SweepSpec a = parse_sweep(kGrid, "a.toml");
  std::string reordered = R"(# the same sweep, written differently
solver = "sqp"
base = "S1"
seed = 3
starts = 2
[vary]
"wind.0.peak_mps" = [1.30, 1.550, 1.8e0]
"wind.0.outer_radius_m" = { count = 3, to = 45, from = 35 }
[options]
max-time = 30
)";
  EXPECT_EQ(parse_sweep(reordered, "b.toml").hash, a.hash);
  std::string other = kGrid;
  other.replace(other.find("1.8]"), 4, "1.9]");
  EXPECT_NE(parse_sweep(other, "a.toml").hash, a.hash);
}

TEST(SweepFile, RangesByStepAndSingleValues) {
  const SweepSpec s = parse_sweep(
      "base = \"S1\"\nsolver = \"sqp\"\n[vary]\n\"glider.mass_kg\" = { from = 1.0, to = 2.0, step "
      "= 0.25 }\n\"wind.0.peak_mps\" = { from = 1.5, to = 1.5, count = 1 }\n",
      "s.toml");
  EXPECT_EQ(s.axes[0].values, (std::vector<double>{1.0, 1.25, 1.5, 1.75, 2.0}));
  EXPECT_EQ(s.axes[1].values, (std::vector<double>{1.5}));
}

TEST(SweepFile, StrictValidationNamesTheFileTheKeyAndWhy) {
  const std::string head = "base = \"S1\"\nsolver = \"sqp\"\n";
  struct Case {
    std::string text, expect;
  };
  const std::vector<Case> cases = {
      {head + "colour = 1\n[vary]\n\"glider.mass_kg\" = [1]\n", "bad.toml: colour: unknown key"},
      {head + "[vary]\n\"glider.mass_kg\" = { from = 1, to = 2, count = 0 }\n",
       "bad.toml: vary.glider.mass_kg.count: must be >= 1, got 0"},
      {head + "[vary]\n\"glider.mass_kg\" = { from = 2, to = 1, count = 3 }\n",
       "bad.toml: vary.glider.mass_kg: empty range: from = 2 > to = 1"},
      {head + "[vary]\n\"glider.mass_kg\" = []\n", "bad.toml: vary.glider.mass_kg: empty list"},
      {head + "[vary]\n\"glider.mass_kg\" = [1.5, nan]\n",
       "bad.toml: vary.glider.mass_kg[1]: must be finite, got nan"},
      {head + "[vary]\n\"glider.mass_kg\" = { from = 1, to = inf, count = 2 }\n",
       "bad.toml: vary.glider.mass_kg.to: must be finite, got inf"},
      {head + "[vary]\n\"glider.mass_kg\" = { from = 1, to = 2 }\n",
       "bad.toml: vary.glider.mass_kg: a Latin hypercube range { from, to } needs "
       "[latin_hypercube] samples = N"},
      {head + "[vary]\n\"glider.mass_kg\" = { from = 1, to = 2 }\n[latin_hypercube]\nseed = 2\n",
       "bad.toml: latin_hypercube.samples: missing"},
      {head + "[vary]\n\"glider.mass_kg\" = { from = 1, to = 2, count = 2, colour = 1 }\n",
       "bad.toml: vary.glider.mass_kg.colour: unknown key"},
      {head + "[vary]\n\"glider.mass_kg\" = { from = 1, to = 2, count = 2, step = 1 }\n",
       "exactly one of count and step"},
      {head + "[vary]\n\"glider.mass_kg\" = { from = 1, to = 1, count = 3 }\n",
       "degenerate range"},
      {head + "[vary]\n", "bad.toml: vary: no parameter to vary"},
      {"solver = \"sqp\"\n[vary]\n\"glider.mass_kg\" = [1]\n", "bad.toml: base: missing"},
      {head + "starts = 0\n[vary]\n\"glider.mass_kg\" = [1]\n", "bad.toml: starts: must be in"},
      {head + "[options]\nsolver = \"ipopt\"\n[vary]\n\"glider.mass_kg\" = [1]\n",
       "bad.toml: options.solver: is set by the sweep itself"},
      {head + "[vary]\n\"glider.mass_kg\" = [1, 1]\n", "a value is listed twice"},
      {head + "[vary]\n\"glider.mass_kg\" = \"heavy\"\n", "bad.toml: vary.glider.mass_kg: expected"},
      {head + "[vary\n", "bad.toml: line 3:"},
      {head + "[latin_hypercube]\nsamples = 4\n[vary]\n\"glider.mass_kg\" = [1]\n",
       "bad.toml: latin_hypercube: no [vary] key is a Latin hypercube range"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(c.text);
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.text << "\n got: " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
}

TEST(SweepFile, OptionsAreCheckedAgainstTheAllowedFlags) {
  const std::string text =
      "base = \"S1\"\nsolver = \"sqp\"\n[options]\nmax-tme = 3\n[vary]\n\"glider.mass_kg\" = [1]\n";
  try {
    parse_sweep(text, "o.toml", {"max-time", "screen"});
    FAIL() << "accepted an unknown solve flag";
  } catch (const SweepError& e) {
    EXPECT_NE(std::string(e.what()).find("o.toml: options.max-tme: not a flag of `updraft solve`"),
              std::string::npos)
        << e.what();
  }
}

TEST(SweepCases, FullFactorialFirstKeySlowest) {
  const std::vector<SweepCase> cases = sweep_cases(parse_sweep(kGrid, "g.toml"));
  ASSERT_EQ(cases.size(), 9u);
  EXPECT_EQ(cases[0].id, "c0000");
  EXPECT_EQ(cases[8].id, "c0008");
  EXPECT_EQ(cases[1].values, (std::vector<double>{1.3, 40.0}));
  EXPECT_EQ(cases[3].values, (std::vector<double>{1.55, 35.0}));
  EXPECT_EQ(sweep_settings(parse_sweep(kGrid, "g.toml"), cases[4]),
            (std::vector<std::string>{"wind.0.peak_mps=1.55", "wind.0.outer_radius_m=40"}));
}

TEST(SweepCases, LatinHypercubeHasOneSamplePerStratumAndIsReproducible) {
  const std::string text = R"(
base = "S1"
solver = "sqp"
[latin_hypercube]
samples = 10
seed = 7
[vary]
"wind.0.peak_mps" = { from = 1.0, to = 2.0 }
"wind.0.outer_radius_m" = { from = 30.0, to = 50.0 }
"glider.mass_kg" = [1.5, 1.6]
)";
  const SweepSpec s = parse_sweep(text, "l.toml");
  EXPECT_EQ(s.parameters(), (std::vector<std::string>{"glider.mass_kg", "wind.0.peak_mps",
                                                      "wind.0.outer_radius_m"}));
  const std::vector<SweepCase> cases = sweep_cases(s);
  ASSERT_EQ(cases.size(), 20u);  // 2 masses x 10 samples
  for (int k = 1; k <= 2; ++k) {
    const double lo = k == 1 ? 1.0 : 30.0, hi = k == 1 ? 2.0 : 50.0;
    std::set<int> strata;
    for (int i = 0; i < 10; ++i) {
      const double v = cases[i].values[k];
      ASSERT_GE(v, lo);
      ASSERT_LT(v, hi);
      strata.insert(static_cast<int>((v - lo) / (hi - lo) * 10));
    }
    EXPECT_EQ(strata.size(), 10u) << "one sample in each of the 10 strata";
  }
  // The same samples for every grid point, and the same on a second enumeration.
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(cases[i].values[0], 1.5);
    EXPECT_EQ(cases[10 + i].values[0], 1.6);
    EXPECT_EQ(cases[i].values[1], cases[10 + i].values[1]);
  }
  EXPECT_EQ(sweep_cases(s)[3].values, cases[3].values);
  std::string other = text;
  other.replace(other.find("seed = 7"), 8, "seed = 8");
  EXPECT_NE(sweep_cases(parse_sweep(other, "l.toml"))[0].values, cases[0].values);
}

TEST(SweepRows, FromAResultAndThroughTheJournal) {
  const SweepSpec s = parse_sweep(kGrid, "g.toml");
  const std::vector<SweepCase> cases = sweep_cases(s);
  const nlohmann::json result = {{"status", "CONVERGED"}, {"usable", true},
                                 {"feasible", true},      {"altitude_gain_m", 19.6},
                                 {"climb_rate_mps", 0.8}, {"tf_s", 24.5},
                                 {"best_start", 2}};
  SweepRow a = sweep_row_from_result(cases[4], result);
  a.wall_s = 1.25;
  EXPECT_EQ(a.status, "CONVERGED");
  EXPECT_TRUE(a.completed());
  EXPECT_EQ(a.best_start, 1);  // 0-based
  EXPECT_EQ(a.dir, "cases/c0004");
  SweepRow b;
  b.id = cases[2].id;
  b.index = 2;
  b.values = cases[2].values;
  b.status = "timed_out";
  b.reason = "timed out after 5 s";
  b.dir = "cases/c0002";
  EXPECT_FALSE(b.completed());

  // A journal: the header, b, a, a truncated line, then b again completed: latest wins.
  SweepRow b2 = sweep_row_from_result(cases[2], result);
  std::string journal = sweep_journal_header(s) + sweep_row_json(s, b).dump() + "\n" +
                        sweep_row_json(s, a).dump() + "\n{\"case\": \"c00" + "\n" +
                        sweep_row_json(s, b2).dump() + "\n";
  const SweepJournal j = read_sweep_journal(s, journal);
  EXPECT_EQ(j.hash, s.hash);
  EXPECT_EQ(j.ignored_lines, 1u);
  ASSERT_EQ(j.rows.size(), 2u);
  EXPECT_EQ(j.rows[0].id, "c0002");
  EXPECT_EQ(j.rows[0].status, "CONVERGED");
  EXPECT_EQ(j.rows[1].id, "c0004");
  EXPECT_EQ(j.rows[1].gain_m, 19.6);
  EXPECT_EQ(j.rows[1].wall_s, 1.25);
  EXPECT_EQ(j.rows[1].values, cases[4].values);

  // Another sweep's journal: its hash, no rows.
  std::string other = kGrid;
  other.replace(other.find("starts = 2"), 10, "starts = 3");
  const SweepJournal o = read_sweep_journal(parse_sweep(other, "g.toml"), journal);
  EXPECT_EQ(o.hash, s.hash);
  EXPECT_TRUE(o.rows.empty());

  // sweep.csv: the layout's columns, the missing numbers empty.
  const std::string csv = sweep_csv(s, {b, a});
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "case,wind.0.peak_mps,wind.0.outer_radius_m,status,feasible,gain_m,climb_rate_mps,"
            "tf_s,wall_s,best_start,reason,dir,worker,host");
  EXPECT_NE(csv.find("c0002,1.3,45,timed_out,false,,,,0,,timed out after 5 s,cases/c0002"),
            std::string::npos)
      << csv;
  const nlohmann::ordered_json doc = sweep_json(s, {b, a}, cases.size());
  EXPECT_EQ(doc["sweep_hash"], s.hash);
  EXPECT_EQ(doc["rows"][1]["parameters"]["wind.0.outer_radius_m"], 40.0);
  EXPECT_TRUE(doc["rows"][0]["gain_m"].is_null());
}

}  // namespace
}  // namespace updraft::studies
