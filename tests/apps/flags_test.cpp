// One command line: every subcommand's --help, read as a table, shows the shared flags with the
// same spelling, value name and meaning (docs/usage.md "Flags every command shares"), help texts
// are short and plain, and the shared flags behave the same in every subcommand that takes them.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "app_run.hpp"

namespace updraft {
namespace {

namespace fs = std::filesystem;

// The shared flags each subcommand must take. A subcommand missing from this table fails
// EverySubcommandIsInTheTable.
const std::map<std::string, std::vector<std::string>>& expected_flags() {
  static const std::map<std::string, std::vector<std::string>> table = {
      {"scenarios", {}},
      {"show", {"--set"}},
      {"simulate", {"--set", "--out", "--plot", "--no-plot", "--quiet", "--verbose"}},
      {"solve",
       {"--threads", "--seed", "--set", "--out", "--plot", "--no-plot", "--quiet", "--verbose",
        "--option"}},
      {"bench",
       {"--threads", "--seed", "--seeds", "--set", "--out", "--quiet", "--verbose", "--option"}},
      {"mpc", {"--threads", "--set", "--out", "--plot", "--no-plot", "--quiet", "--verbose"}},
      {"sensitivity", {"--threads", "--out", "--quiet", "--verbose"}},
      {"plot", {}},
      {"reference", {"--out", "--quiet", "--verbose", "--option"}},
      {"static-soar", {"--set", "--out", "--plot", "--no-plot", "--quiet", "--verbose"}},
      {"trade-study", {"--set", "--out", "--quiet", "--verbose"}},
      {"sweep", {"--out", "--plot", "--no-plot", "--quiet", "--verbose"}},
      {"library", {}},
  };
  return table;
}

// What each shared flag's help line must show: its value name (empty for a switch) and a phrase
// of its meaning.
struct FlagRule {
  std::string value_name;
  std::string meaning;
};
const std::map<std::string, FlagRule>& flag_rules() {
  static const std::map<std::string, FlagRule> rules = {
      {"--threads", {"N", "0 = all cores"}},
      {"--seed", {"N", "seed, an integer >= 0"}},
      {"--seeds", {"N", "seeds seed..seed+N-1"}},
      {"--set", {"KEY=VALUE", "Change a scenario value"}},
      {"--out", {"DIR", "Output folder (default out/"}},
      {"--plot", {"", "Render the figures into the output folder"}},
      {"--no-plot", {"", "Render the figures into the output folder"}},
      {"--quiet", {"", "No progress lines or notes on stderr"}},
      {"--verbose", {"", "Progress lines from the start"}},
      {"--option", {"BACKEND.NAME=VALUE", "A native option of an NLP backend"}},
  };
  return rules;
}

// One option line of a --help text: its names, value name and description.
struct HelpOption {
  std::vector<std::string> names;  // "--plot", "--no-plot"
  std::string value_name;          // "N", "DIR", "" for a switch
  std::string description;
};

// The options of a CLI11 --help text ("  --name VALUE   description"; a long first column puts the
// description on the next line).
std::vector<HelpOption> help_options(const std::string& help) {
  std::vector<HelpOption> options;
  std::istringstream lines(help);
  std::string line;
  bool in_options = false;
  while (std::getline(lines, line)) {
    if (line == "Options:") {
      in_options = true;
      continue;
    }
    if (!in_options) continue;
    if (line.empty()) break;
    if (line.rfind("  -", 0) != 0) {  // the description of the previous option, on its own line
      if (!options.empty()) options.back().description += line.substr(line.find_first_not_of(' '));
      continue;
    }
    HelpOption o;
    std::istringstream words(line);
    std::string first;
    words >> first;  // "--plot,--no-plot{false}" (CLI11 shows a flag's default) or "-h,--help"
    std::stringstream names(first.substr(0, first.find('{')));
    for (std::string n; std::getline(names, n, ',');) {
      if (n.rfind("--", 0) == 0) o.names.push_back(n);
    }
    const std::size_t gap = line.find("  ", 2 + first.size());
    std::string middle = line.substr(
        2 + first.size(), gap == std::string::npos ? std::string::npos : gap - 2 - first.size());
    while (!middle.empty() && middle.front() == ' ') middle.erase(middle.begin());
    // "Excludes: --verbose" is CLI11's note, not a value name.
    if (middle.rfind("Excludes:", 0) == 0) middle.clear();
    o.value_name = middle.substr(0, middle.find_first_of(": "));
    if (gap != std::string::npos) {
      const std::size_t d = line.find_first_not_of(' ', gap);
      if (d != std::string::npos) o.description = line.substr(d);
    }
    options.push_back(o);
  }
  return options;
}

std::string help_of(const std::string& command, const fs::path& cwd) {
  const RunResult r = run_updraft({command, "--help"}, cwd);
  EXPECT_EQ(r.code, 0) << command << ": " << r.err;
  return r.out;
}

TEST(Flags, EverySubcommandIsInTheTable) {
  ScratchDir dir("flags");
  const RunResult r = run_updraft({"--help"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream lines(r.out.substr(r.out.find("Subcommands:")));
  std::string line;
  std::getline(lines, line);
  std::set<std::string> listed;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string name;
    if (words >> name) listed.insert(name);
  }
  std::set<std::string> table;
  for (const auto& [command, flags] : expected_flags()) table.insert(command);
  EXPECT_EQ(listed, table);
}

TEST(Flags, SharedFlagsAreSpelledAndExplainedAlikeInEverySubcommand) {
  ScratchDir dir("flags");
  std::map<std::string, std::set<std::string>> descriptions;  // flag -> its help texts
  for (const auto& [command, flags] : expected_flags()) {
    SCOPED_TRACE(command);
    const std::vector<HelpOption> options = help_options(help_of(command, dir.path()));
    std::map<std::string, const HelpOption*> by_name;
    for (const HelpOption& o : options) {
      for (const std::string& n : o.names) by_name[n] = &o;
    }
    for (const std::string& flag : flags) {
      SCOPED_TRACE(flag);
      ASSERT_TRUE(by_name.count(flag)) << "missing";
      const FlagRule& rule = flag_rules().at(flag);
      EXPECT_EQ(by_name[flag]->value_name, rule.value_name);
      EXPECT_NE(by_name[flag]->description.find(rule.meaning), std::string::npos)
          << by_name[flag]->description;
      if (flag == "--set" || flag == "--quiet" || flag == "--verbose" || flag == "--plot") {
        descriptions[flag].insert(by_name[flag]->description);
      }
    }
    // A shared flag the table does not give this command would be untested: none.
    for (const auto& [flag, rule] : flag_rules()) {
      if (std::find(flags.begin(), flags.end(), flag) == flags.end()) {
        EXPECT_EQ(by_name.count(flag), 0u) << flag << " is not in the table for " << command;
      }
    }
    for (const HelpOption& o : options) {
      SCOPED_TRACE(o.names.empty() ? "-h" : o.names.front());
      EXPECT_NE(o.value_name, "TEXT") << "every value is named";
      EXPECT_LE(o.description.size(), 200u) << "help texts are short: " << o.description;
    }
  }
  for (const auto& [flag, texts] : descriptions) {
    EXPECT_EQ(texts.size(), 1u) << flag << " is described differently in different commands";
  }
}

TEST(Flags, HelpTextsArePlain) {
  ScratchDir dir("flags");
  std::vector<std::string> helps = {run_updraft({"--help"}, dir.path()).out};
  for (const auto& [command, flags] : expected_flags())
    helps.push_back(help_of(command, dir.path()));
  for (const std::string& help : helps) {
    for (const char* jargon :
         {" HS", "seed paper", "seed's", "MODELS.md", "Table ", "--jobs", "--no-figures"}) {
      EXPECT_EQ(help.find(jargon), std::string::npos) << "'" << jargon << "' in\n" << help;
    }
  }
}

// Exit 2 and one line naming `fragment`.
void expect_refused(const RunResult& r, const std::string& fragment) {
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "not one line: " << r.err;
  EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
}

TEST(Flags, ThreadsAreCheckedAlikeAndTheOldSpellingsAreGone) {
  ScratchDir dir("flags");
  const std::vector<std::vector<std::string>> runs = {
      {"solve", "S1", "--solver", "pso", "--threads", "-1", "--out", "o"},
      {"bench", "--scenarios", "S1", "--solvers", "pso", "--threads", "-1", "--out", "o"},
      {"mpc", "M1", "--threads", "-1", "--out", "o"},
      {"sensitivity", "--threads", "-1", "--out", "o"}};
  for (const auto& args : runs) {
    SCOPED_TRACE(args.front());
    expect_refused(run_updraft(args, dir.path()), "--threads must be >= 0 (0 = all cores), got -1");
  }
  expect_refused(run_updraft({"sensitivity", "--jobs", "2"}, dir.path()), "unknown flag '--jobs'");
  expect_refused(run_updraft({"static-soar", "--no-figures"}, dir.path()),
                 "unknown flag '--no-figures'");
  expect_refused(run_updraft({"solve", "S1", "--quiet", "--verbose"}, dir.path()), "--quiet");
  EXPECT_FALSE(fs::exists(dir.path() / "o"));
}

// --set takes the same keys wherever a scenario is loaded, and a bad key is named alike.
TEST(Flags, SetTakesTheSameKeysEverywhere) {
  ScratchDir dir("flags");
  const RunResult show = run_updraft({"show", "S1", "--set", "glider.mass_kg=2.5"}, dir.path());
  ASSERT_EQ(show.code, 0) << show.err;
  EXPECT_NE(show.out.find("mass 2.5 kg"), std::string::npos) << show.out;
  const std::vector<std::vector<std::string>> runs = {
      {"show", "S1"},
      {"simulate", "S1", "--out", "o"},
      {"solve", "S1", "--solver", "pso", "--out", "o"},
      {"bench", "--scenarios", "S1", "--solvers", "pso", "--out", "o"},
      {"mpc", "M1", "--out", "o"}};
  for (std::vector<std::string> args : runs) {
    SCOPED_TRACE(args.front());
    args.insert(args.end(), {"--set", "glider.mass=2"});
    expect_refused(run_updraft(args, dir.path()), "--set glider.mass: unknown glider parameter");
  }
  EXPECT_FALSE(fs::exists(dir.path() / "o"));
  // The changed glider is the one simulated and recorded.
  const RunResult sim =
      run_updraft({"simulate", "S1", "--set", "glider.mass_kg=2.5", "--out", "heavy"}, dir.path());
  ASSERT_EQ(sim.code, 0) << sim.err;
  EXPECT_NE(sim.err.find("note: S1: --set changes the glider or wind"), std::string::npos)
      << sim.err;
  const RunResult nominal = run_updraft({"simulate", "S1", "--out", "nominal"}, dir.path());
  ASSERT_EQ(nominal.code, 0) << nominal.err;
  const auto heavy = apptest::read_output_json(dir.path(), "heavy", "summary.json");
  EXPECT_EQ(heavy["settings"], nlohmann::json::array({"glider.mass_kg=2.5"}));
  EXPECT_NE(heavy["altitude_gain_m"],
            apptest::read_output_json(dir.path(), "nominal", "summary.json")["altitude_gain_m"]);
}

// The 6DOF commands take --set on their static-soaring scenario file's keys (dotted tables and
// array indexes), checked like the file itself.
TEST(Flags, SetChangesTheStaticSoaringScenario) {
  ScratchDir dir("flags");
  expect_refused(run_updraft({"static-soar", "--set", "glider.mass_kg=-1", "--out", "o"},
                             dir.path()),
                 "with --set glider.mass_kg=-1: glider.mass_kg: must be > 0, got -1");
  expect_refused(run_updraft({"static-soar", "--set", "glider.mass=2", "--out", "o"}, dir.path()),
                 "glider.mass: unknown key");
  expect_refused(run_updraft({"trade-study", "mass", "--set", "rotor.rpm=2", "--out", "o"},
                             dir.path()),
                 "--set rotor.rpm=2: rotor: no such table in the scenario");
  expect_refused(run_updraft({"static-soar", "--set", "thermals.2.x_m=0", "--out", "o"},
                             dir.path()),
                 "thermals.2: no such element (the array has 2)");
  expect_refused(run_updraft({"static-soar", "--set", "glider.mass_kg=inf", "--out", "o"},
                             dir.path()),
                 "--set glider.mass_kg=inf: must be finite");
  EXPECT_FALSE(fs::exists(dir.path() / "o"));
  const RunResult nominal = run_updraft({"static-soar", "--out", "nominal"}, dir.path());
  ASSERT_EQ(nominal.code, 0) << nominal.err;
  const RunResult strong = run_updraft(
      {"static-soar", "--set", "thermals.0.strength_mps=3", "--out", "strong"}, dir.path());
  ASSERT_EQ(strong.code, 0) << strong.err;
  const auto a = apptest::read_output_json(dir.path(), "nominal", "summary.json");
  const auto b = apptest::read_output_json(dir.path(), "strong", "summary.json");
  EXPECT_EQ(b["settings"], nlohmann::json::array({"thermals.0.strength_mps=3"}));
  EXPECT_GT(b["climb_rate_thermal1_mps"].get<double>(),
            a["climb_rate_thermal1_mps"].get<double>() + 0.1);
}

TEST(Flags, QuietSilencesNotesAndVerboseShowsProgressAtOnce) {
  ScratchDir dir("flags");
  const RunResult quiet = run_updraft(
      {"simulate", "S1", "--set", "glider.mass_kg=2.5", "--quiet", "--out", "q"}, dir.path());
  ASSERT_EQ(quiet.code, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "");
  EXPECT_NE(quiet.out.find("wrote q/trajectory.csv"), std::string::npos) << quiet.out;
  const RunResult verbose = run_updraft(
      {"solve", "S1", "--solver", "pso", "--budget", "small", "--verbose", "--out", "v"},
      dir.path());
  ASSERT_EQ(verbose.code, 0) << verbose.err;
  EXPECT_NE(verbose.err.find("solve S1 pso seed 1: 0.0 s"), std::string::npos) << verbose.err;
  const RunResult silent = run_updraft(
      {"solve", "S1", "--solver", "pso", "--budget", "small", "--quiet", "--out", "s"}, dir.path());
  ASSERT_EQ(silent.code, 0) << silent.err;
  EXPECT_EQ(silent.err, "");
}

// bench's --seed N --seeds K runs the seeds N..N+K-1, each the same run as solve's --seed.
TEST(Flags, SeedMeansTheSameInSolveAndBench) {
  ScratchDir dir("flags");
  const RunResult bench = run_updraft({"bench", "--scenarios", "S1", "--solvers", "pso", "--budget",
                                       "small", "--seed", "7", "--seeds", "2", "--out", "b"},
                                      dir.path());
  ASSERT_EQ(bench.code, 0) << bench.err;
  const RunResult solve = run_updraft(
      {"solve", "S1", "--solver", "pso", "--budget", "small", "--seed", "8", "--out", "s"},
      dir.path());
  ASSERT_EQ(solve.code, 0) << solve.err;
  const auto runs = apptest::read_output_json(dir.path(), "b", "bench.json")["runs"];
  ASSERT_EQ(runs.size(), 2u) << runs;
  EXPECT_EQ(runs[0]["seed"], 7);
  EXPECT_EQ(runs[1]["seed"], 8);
  EXPECT_EQ(runs[1]["altitude_gain_m"],
            apptest::read_output_json(dir.path(), "s", "result.json")["altitude_gain_m"]);
}

}  // namespace
}  // namespace updraft
