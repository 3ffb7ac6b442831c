// `updraft sweep` end to end: the sweep file's strict validation (exit 2, nothing written), a small
// real sweep of S1 whose rows agree with each case's result.json, resume after a kill (no row
// lost, none duplicated, completed cases not run again), failed and timed-out cases recorded while
// the sweep completes, and the same rows from MPI ranks as from local worker processes.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "apps/app_run.hpp"

namespace updraft {
namespace {

namespace fs = std::filesystem;
using apptest::expect_usage_error;

// Four cases of S1 by the sparse SQP from the scenario's guess (about 0.5 s each).
constexpr const char* kSmallSweep = R"(# S1 over thermal strength x radius
base = "S1"
solver = "sqp"
[vary]
"wind.0.peak_mps" = [1.45, 1.65]
"wind.0.outer_radius_m" = { from = 38.0, to = 44.0, count = 2 }
)";

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

nlohmann::json sweep_json(const fs::path& out) {
  return nlohmann::json::parse(read_text(out / "sweep.json"));
}

// The journal's row lines (after the header).
std::vector<nlohmann::json> journal_rows(const fs::path& out) {
  std::vector<nlohmann::json> rows;
  std::ifstream in(out / "rows.jsonl");
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_object()) rows.push_back(j);
  }
  return rows;
}

// The fields that must agree between two runs of the same sweep, at the printed digits.
std::string row_key(const nlohmann::json& r) {
  auto num = [](const nlohmann::json& v) {
    return v.is_number() ? fmt::format("{:.6g}", v.get<double>()) : std::string("null");
  };
  return fmt::format("{} {} {} {} {} {} {} {}", r["case"].get<std::string>(), r["parameters"].dump(),
                     r["status"].get<std::string>(), r["feasible"].get<bool>(), num(r["gain_m"]),
                     num(r["climb_rate_mps"]), num(r["tf_s"]), r["best_start"].dump());
}

TEST(SweepCommand, StrictValidationExitsTwoAndWritesNothing) {
  ScratchDir dir("sweep_bad");
  const std::string head = "base = \"S1\"\nsolver = \"sqp\"\n";
  struct Case {
    std::string text, expect;
  };
  const std::vector<Case> cases = {
      {head + "solvr = 1\n[vary]\n\"glider.mass_kg\" = [1.5]\n", "bad.toml: solvr: unknown key"},
      {head + "[vary]\n\"glider.mass_kg\" = { from = 1.4, to = 1.6, count = 0 }\n",
       "bad.toml: vary.glider.mass_kg.count: must be >= 1"},
      {head + "[vary]\n\"glider.mass_kg\" = { from = 1.6, to = 1.4, count = 2 }\n",
       "bad.toml: vary.glider.mass_kg: empty range"},
      {head + "[vary]\n\"wind.3.peak_mps\" = [1.5]\n", "bad.toml: vary.wind.3.peak_mps:"},
      {head + "[vary]\n\"thermal.radius_m\" = [30]\n",
       "bad.toml: vary.thermal.radius_m: thermal.radius_m = 30: unknown field 'radius_m'"},
      {head + "[vary]\n\"glider.mass_kg\" = [1.5, -1.0]\n", "bad.toml: vary.glider.mass_kg:"},
      {head + "[vary]\n\"glider.mass_kg\" = [1.5, inf]\n",
       "bad.toml: vary.glider.mass_kg[1]: must be finite"},
      {head + "[vary]\n\"glider.mass_kg\" = { from = 1.4, to = 1.6 }\n",
       "needs [latin_hypercube] samples = N"},
      {head + "[options]\nscren = 3\n[vary]\n\"glider.mass_kg\" = [1.5]\n",
       "bad.toml: options.scren: not a flag of `updraft solve`"},
      {head + "[options]\nscreen = \"many\"\n[vary]\n\"glider.mass_kg\" = [1.5]\n",
       "bad.toml: options:"},
      {"base = \"S1\"\nsolver = \"sqpp\"\n[vary]\n\"glider.mass_kg\" = [1.5]\n",
       "bad.toml: solver"},
      {"base = \"M1\"\nsolver = \"sqp\"\n[vary]\n\"glider.mass_kg\" = [1.5]\n",
       "bad.toml: base: 'M1' is not a closed-cycle scenario"},
      {"base = \"missing.toml\"\nsolver = \"sqp\"\n[vary]\n\"glider.mass_kg\" = [1.5]\n",
       "bad.toml: base:"},
  };
  for (const Case& c : cases) {
    write(dir.path() / "bad.toml", c.text);
    const RunResult r = run_updraft({"sweep", "bad.toml", "--out", "out"}, dir.path());
    expect_usage_error(r, c.expect);
    EXPECT_FALSE(fs::exists(dir.path() / "out")) << c.text;
  }
  // The default folder is not created either; flags are checked too.
  expect_usage_error(run_updraft({"sweep", "bad.toml"}, dir.path()), "bad.toml: base:");
  EXPECT_FALSE(fs::exists(dir.path() / "out"));
  write(dir.path() / "ok.toml", kSmallSweep);
  expect_usage_error(run_updraft({"sweep", "ok.toml", "--workers", "-1"}, dir.path()),
                     "--workers must be >= 0");
  expect_usage_error(run_updraft({"sweep", "ok.toml", "--case-timeout", "0"}, dir.path()),
                     "--case-timeout must be");
  expect_usage_error(run_updraft({"sweep", "nothere.toml"}, dir.path()),
                     "nothere.toml: cannot read the sweep file");
  // A non-empty folder that updraft did not write is refused, untouched.
  fs::create_directories(dir.path() / "mine");
  write(dir.path() / "mine" / "notes.txt", "mine\n");
  expect_usage_error(run_updraft({"sweep", "ok.toml", "--out", "mine"}, dir.path()),
                     "non-empty folder that updraft did not write");
  EXPECT_EQ(apptest::entries(dir.path() / "mine"), (std::vector<std::string>{"notes.txt"}));
  EXPECT_FALSE(fs::exists(dir.path() / "out"));
}

// --warm-start: a spread of cases cold, the others from the library of those solved before them;
// the sweep ends with the library of its feasible cases.
TEST(SweepCommand, WarmStartSolvesLaterCasesFromTheLibraryOfEarlierOnes) {
  ScratchDir dir("sweep_warm");
  write(dir.path() / "s1.toml", kSmallSweep);
  const RunResult r =
      run_updraft({"sweep", "s1.toml", "--workers", "2", "--warm-start", "--out", "w"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("4 cases (4 run now, 0 kept), 4 feasible"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("the trajectory library"), std::string::npos) << r.out;
  const fs::path out = dir.path() / "w";
  ASSERT_TRUE(fs::exists(out / "library" / "index.json"));
  int cold = 0, warm = 0;
  for (int i = 0; i < 4; ++i) {
    const nlohmann::json result = nlohmann::json::parse(
        read_text(out / "cases" / fmt::format("c{:04d}", i) / "result.json"));
    const std::string guess = result["guess"].get<std::string>();
    if (guess.rfind("library:", 0) == 0) {
      ++warm;
      EXPECT_TRUE(result.contains("library_guess")) << result.dump();
    } else {
      ++cold;
    }
  }
  EXPECT_GE(cold, 1);
  EXPECT_GE(warm, 1);
  EXPECT_EQ(cold + warm, 4);
}

TEST(SweepCommand, SmallS1SweepWritesCompleteRowsAndRefusesAnotherSweepInItsFolder) {
  ScratchDir dir("sweep_small");
  write(dir.path() / "s1.toml", kSmallSweep);
  const RunResult r = run_updraft({"sweep", "s1.toml", "--workers", "2", "--plot"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path out = dir.path() / "out" / "s1";  // the default folder
  EXPECT_NE(r.out.find("4 cases (4 run now, 0 kept), 4 feasible"), std::string::npos) << r.out;
  const nlohmann::json doc = sweep_json(out);
  EXPECT_EQ(doc["base"], "S1");
  EXPECT_EQ(doc["parameters"],
            (nlohmann::json{"wind.0.peak_mps", "wind.0.outer_radius_m"}));
  ASSERT_EQ(doc["rows"].size(), 4u);
  const double peaks[] = {1.45, 1.45, 1.65, 1.65}, radii[] = {38.0, 44.0, 38.0, 44.0};
  for (int i = 0; i < 4; ++i) {
    const nlohmann::json& row = doc["rows"][i];
    const std::string id = fmt::format("c{:04d}", i);
    EXPECT_EQ(row["case"], id);
    EXPECT_EQ(row["parameters"]["wind.0.peak_mps"].get<double>(), peaks[i]);
    EXPECT_EQ(row["parameters"]["wind.0.outer_radius_m"].get<double>(), radii[i]);
    EXPECT_EQ(row["dir"], "cases/" + id);
    EXPECT_GT(row["wall_s"].get<double>(), 0.0);
    // The row is the case's own result.json, which solved the case's scenario.
    const nlohmann::json result = nlohmann::json::parse(read_text(out / "cases" / id / "result.json"));
    EXPECT_EQ(row["status"], result["status"]);
    EXPECT_EQ(row["feasible"], result["feasible"]);
    EXPECT_TRUE(row["feasible"].get<bool>()) << row.dump();
    EXPECT_EQ(row["gain_m"].get<double>(), result["altitude_gain_m"].get<double>());
    EXPECT_EQ(row["tf_s"].get<double>(), result["tf_s"].get<double>());
    EXPECT_EQ(row["climb_rate_mps"].get<double>(), result["climb_rate_mps"].get<double>());
    EXPECT_EQ(row["best_start"].get<int>(), result["best_start"].get<int>() - 1);
    EXPECT_EQ(result["settings"], (nlohmann::json{fmt::format("wind.0.peak_mps={}", peaks[i]),
                                                  fmt::format("wind.0.outer_radius_m={}", radii[i])}));
    EXPECT_TRUE(fs::exists(out / "cases" / id / "trajectory.csv"));
  }
  // A stronger thermal lifts the glider more (same radius).
  EXPECT_GT(doc["rows"][2]["gain_m"].get<double>(), doc["rows"][0]["gain_m"].get<double>());
  // sweep.csv: the same rows in the layout's columns.
  const apptest::CsvTable csv = read_csv_table(out / "sweep.csv");
  ASSERT_EQ(csv.rows.size(), 4u);
  for (const char* column : {"case", "wind.0.peak_mps", "wind.0.outer_radius_m", "status",
                             "feasible", "gain_m", "climb_rate_mps", "tf_s", "wall_s",
                             "best_start", "reason"}) {
    EXPECT_GE(csv.column(column), 0) << column;
  }
  EXPECT_NEAR(csv.number(3, "gain_m"), doc["rows"][3]["gain_m"].get<double>(), 1e-9);
  const std::string md = read_text(out / "sweep.md");
  EXPECT_NE(md.find("| feasible | 4 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| c0003 |"), std::string::npos) << md;
  EXPECT_EQ(read_text(out / "sweep.toml"), kSmallSweep);
  EXPECT_TRUE(fs::exists(out / ".updraft-output"));
  if (apptest::has_gnuplot()) {
    for (const char* ext : {".png", ".pdf", ".svg"})
      EXPECT_EQ(apptest::figure_problem(out / (std::string("gain_map") + ext)), "");
    EXPECT_NE(md.find("![gain_map](gain_map.png)"), std::string::npos) << md;
  }

  // Run again: everything kept, nothing run.
  const std::string before = read_text(out / "rows.jsonl");
  const RunResult again = run_updraft({"sweep", "s1.toml"}, dir.path());
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.out.find("4 cases (0 run now, 4 kept)"), std::string::npos) << again.out;
  EXPECT_EQ(read_text(out / "rows.jsonl"), before);

  // Another sweep into the same folder: refused, the folder unchanged.
  std::string other = kSmallSweep;
  other.replace(other.find("1.65]"), 5, "1.75]");
  write(dir.path() / "s1.toml", other);
  expect_usage_error(run_updraft({"sweep", "s1.toml"}, dir.path()), "holds another sweep");
  EXPECT_EQ(read_text(out / "rows.jsonl"), before);
  EXPECT_EQ(read_text(out / "sweep.toml"), kSmallSweep);
}

// Starts `updraft args...` in its own process group in `cwd` (stdout, stderr into .spawn.out and
// .spawn.err there).
pid_t spawn_updraft(const std::vector<std::string>& args, const fs::path& cwd) {
  return apptest::spawn_updraft(args, cwd, {".spawn.out", ".spawn.err", true});
}

// Waits until the journal holds at least `rows` rows (or the process ended); true if it does.
bool wait_for_rows(const fs::path& out, std::size_t rows, pid_t pid) {
  for (int i = 0; i < 3000; ++i) {
    if (fs::exists(out / "rows.jsonl") && journal_rows(out).size() >= rows) return true;
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return journal_rows(out).size() >= rows;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// Waits (up to 60 s) until no process runs in `cwd`: the case a SIGKILLed sweep left running (the
// farm starts each case in its own process group) finishes on its own.
void wait_for_orphans(const fs::path& cwd) {
  for (int i = 0; i < 3000; ++i) {
    bool any = false;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator("/proc", ec)) {
      const std::string name = e.path().filename();
      if (name.find_first_not_of("0123456789") != std::string::npos) continue;
      std::error_code ec2;
      any = any || fs::read_symlink(e.path() / "cwd", ec2) == cwd;
    }
    if (!any) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

TEST(SweepCommand, ResumesAfterAKillWithoutLosingOrDuplicatingRows) {
  ScratchDir dir("sweep_resume");
  // Six cases of about 1 s each (two starts), one at a time, so that kills land mid-sweep.
  std::string text = kSmallSweep;
  text.replace(text.find("[vary]"), 6, "starts = 2\n[vary]");
  text.replace(text.find("[1.45, 1.65]"), 12, "[1.45, 1.55, 1.65]");
  write(dir.path() / "s.toml", text);
  const fs::path out = dir.path() / "res";
  const std::vector<std::string> args = {"sweep", "s.toml", "--out", "res", "--workers", "1"};

  // 1. SIGKILL to the sweep after the first row (its running case is left to finish).
  pid_t pid = spawn_updraft(args, dir.path());
  ASSERT_TRUE(wait_for_rows(out, 1, pid)) << read_text(dir.path() / ".spawn.err");
  ::kill(-pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  wait_for_orphans(dir.path());
  const std::vector<nlohmann::json> first = journal_rows(out);
  ASSERT_GE(first.size(), 1u);
  ASSERT_LT(first.size(), 6u) << "the sweep ended before the kill";

  // 2. SIGTERM after one more row: exit 143, every completed row kept, the others cancelled.
  pid = spawn_updraft(args, dir.path());
  ASSERT_TRUE(wait_for_rows(out, first.size() + 1, pid)) << read_text(dir.path() / ".spawn.err");
  ::kill(pid, SIGTERM);
  ::waitpid(pid, &status, 0);
  const std::string err = read_text(dir.path() / ".spawn.err");
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    GTEST_LOG_(INFO) << "the sweep completed before SIGTERM reached it";
  } else {
    ASSERT_TRUE(WIFEXITED(status)) << err;
    EXPECT_EQ(WEXITSTATUS(status), 143) << err;
    EXPECT_NE(err.find("updraft: interrupted by SIGTERM: the sweep stopped with"),
              std::string::npos)
        << err;
  }
  const nlohmann::json partial = sweep_json(out);
  std::size_t completed_rows = 0;
  for (const auto& row : partial["rows"]) {
    const std::string s = row["status"];
    if (s != "cancelled" && s != "failed" && s != "crashed" && s != "timed_out") ++completed_rows;
  }
  EXPECT_GE(completed_rows, first.size() + 1);

  // 3. The same command completes the sweep.
  const RunResult r = run_updraft(args, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("resuming"), std::string::npos) << r.err;
  const nlohmann::json doc = sweep_json(out);
  ASSERT_EQ(doc["rows"].size(), 6u);
  std::set<std::string> ids;
  for (const auto& row : doc["rows"]) {
    ids.insert(row["case"].get<std::string>());
    EXPECT_TRUE(row["feasible"].get<bool>()) << row.dump();
    EXPECT_EQ(row["reason"], "") << row.dump();
  }
  EXPECT_EQ(ids.size(), 6u) << "a case has two rows";
  EXPECT_EQ(read_csv_table(out / "sweep.csv").rows.size(), 6u);
  // The rows of the first run are kept as they were (same wall time: not run again), and every
  // case completed exactly once in the journal.
  for (const nlohmann::json& row : first) {
    const nlohmann::json& now = doc["rows"][std::stoi(row["case"].get<std::string>().substr(1))];
    EXPECT_EQ(now["wall_s"], row["wall_s"]) << row["case"];
    EXPECT_EQ(now["gain_m"], row["gain_m"]) << row["case"];
  }
  std::map<std::string, int> completions;
  for (const nlohmann::json& row : journal_rows(out)) {
    const std::string s = row["status"];
    if (s != "cancelled" && s != "failed" && s != "crashed" && s != "timed_out")
      ++completions[row["case"].get<std::string>()];
  }
  EXPECT_EQ(completions.size(), 6u);
  for (const auto& [id, n] : completions) EXPECT_EQ(n, 1) << id << " was completed twice";
}

TEST(SweepCommand, FailedAndTimedOutCasesAreRecordedAndRerunOnResume) {
  ScratchDir dir("sweep_fail");
  // A guess file that does not exist: every case's solve exits 2, recorded as failed.
  std::string failing = kSmallSweep;
  failing.replace(failing.find("[vary]"), 6, "[options]\nguess = \"no_such_result.json\"\n[vary]");
  write(dir.path() / "f.toml", failing);
  RunResult r = run_updraft({"sweep", "f.toml", "--out", "f"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json doc = sweep_json(dir.path() / "f");
  ASSERT_EQ(doc["rows"].size(), 4u);
  for (const auto& row : doc["rows"]) {
    EXPECT_EQ(row["status"], "failed") << row.dump();
    EXPECT_FALSE(row["feasible"].get<bool>());
    EXPECT_TRUE(row["gain_m"].is_null());
    EXPECT_NE(row["reason"].get<std::string>().find("exit code 2"), std::string::npos) << row.dump();
    EXPECT_NE(row["reason"].get<std::string>().find("no_such_result.json"), std::string::npos)
        << row.dump();
  }

  // A time limit far below a case's time: every case is stopped and recorded, the sweep ends.
  std::string slow = kSmallSweep;
  slow.replace(slow.find("solver = \"sqp\""), 14,
               "solver = \"hybrid+sqp\"\nbudget = \"fast\"\ncase_timeout_s = 0.2");
  write(dir.path() / "t.toml", slow);
  r = run_updraft({"sweep", "t.toml", "--out", "t", "--workers", "2"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  doc = sweep_json(dir.path() / "t");
  ASSERT_EQ(doc["rows"].size(), 4u);
  for (const auto& row : doc["rows"]) {
    EXPECT_EQ(row["status"], "timed_out") << row.dump();
    EXPECT_NE(row["reason"].get<std::string>().find("timed out"), std::string::npos) << row.dump();
    EXPECT_LT(row["wall_s"].get<double>(), 10.0);
  }
  EXPECT_NE(r.out.find("0 feasible, 4 failed, crashed, timed out or cancelled"), std::string::npos)
      << r.out;
  // The same sweep with a larger limit (the limit is not part of the sweep's hash) resumes and
  // runs them again, each case once.
  r = run_updraft({"sweep", "t.toml", "--out", "t", "--workers", "2", "--case-timeout", "300"},
                  dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("4 cases (4 run now, 0 kept), 4 feasible"), std::string::npos) << r.out;
  doc = sweep_json(dir.path() / "t");
  ASSERT_EQ(doc["rows"].size(), 4u);
  for (const auto& row : doc["rows"]) EXPECT_TRUE(row["feasible"].get<bool>()) << row.dump();
}

TEST(SweepCommand, MpiRanksAndWorkerProcessesGiveTheSameRows) {
#ifndef UPDRAFT_TEST_WITH_MPI
  GTEST_SKIP() << "updraft was built without MPI";
#else
  ScratchDir dir("sweep_mpi");
  write(dir.path() / "s.toml", kSmallSweep);
  const RunResult local = run_updraft({"sweep", "s.toml", "--out", "local", "--workers", "2"},
                                      dir.path());
  ASSERT_EQ(local.code, 0) << local.err;
  const std::string cmd =
      "cd " + apptest::shell_quote(dir.path().string()) +
      " && env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun -np 2 "
      "--oversubscribe " +
      apptest::shell_quote(apptest::kBinary) +
      " sweep s.toml --out mpi >mpi.out 2>mpi.err";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << read_text(dir.path() / "mpi.err") << read_text(dir.path() / "mpi.out");
  const nlohmann::json a = sweep_json(dir.path() / "local"), b = sweep_json(dir.path() / "mpi");
  ASSERT_EQ(a["rows"].size(), 4u);
  ASSERT_EQ(b["rows"].size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(row_key(a["rows"][i]), row_key(b["rows"][i]));
  // Both ranks ran cases, and only one summary was printed (rank 0 writes).
  std::set<int> workers;
  for (const auto& row : b["rows"]) workers.insert(row["worker"].get<int>());
  EXPECT_EQ(workers.size(), 2u) << b.dump();
  const std::string printed = read_text(dir.path() / "mpi.out");
  EXPECT_EQ(printed.find("sweep s.toml"), printed.rfind("sweep s.toml")) << printed;
#endif
}

}  // namespace
}  // namespace updraft
