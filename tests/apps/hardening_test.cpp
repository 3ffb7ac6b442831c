// Issue 34's findings, each re-run against the `updraft` binary: interrupts (SIGINT, SIGTERM) in
// every long-running command, output sets that are one run's or the previous one's, write failures
// on a full and on a read-only file system, a diverging solve that still writes its status, input
// files that are not regular files, and out-of-memory.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <optional>
#include <thread>

#include "app_run.hpp"

namespace updraft {
namespace {

namespace fs = std::filesystem;
using apptest::entries;
using apptest::expect_usage_error;

// `updraft args...` started in `cwd`, stdout and stderr to cwd/.stdout and cwd/.stderr.
class Child {
 public:
  Child(const std::vector<std::string>& args, const fs::path& cwd)
      : cwd_(cwd), pid_(apptest::spawn_updraft(args, cwd)) {}
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  // Polls `ready` every 10 ms for up to `seconds`; false if the child ended first or time ran out.
  bool wait_until(const std::function<bool()>& ready, int seconds) {
    for (int i = 0; i < seconds * 100; ++i) {
      if (ready()) return true;
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        reaped_ = true;
        status_ = status;
        return false;
      }
      ::usleep(10000);
    }
    return false;
  }
  // Sends `signal` and waits (at most `seconds`, then SIGKILL: a hang fails, it does not block).
  int signal_and_wait(int signal, int seconds) {
    if (reaped_) return -1;
    ::kill(pid_, signal);
    int status = 0;
    for (int i = 0; i < seconds * 100; ++i) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        reaped_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 1000 + WTERMSIG(status);
      }
      ::usleep(10000);
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, &status, 0);
    reaped_ = true;
    return -2;  // did not stop in time
  }
  std::string err() const { return apptest::read_text(cwd_ / ".stderr"); }
  int early_status() const { return status_; }

 private:
  fs::path cwd_;
  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = 0;
};

// The last line of stderr is the interrupt summary, and the only "updraft:" line.
void expect_interrupt_line(const std::string& err, const std::string& signal,
                           const std::string& fragment) {
  const std::string prefix = "updraft: interrupted by " + signal + ": ";
  const std::size_t at = err.find(prefix);
  ASSERT_NE(at, std::string::npos) << err;
  EXPECT_EQ(err.find('\n', at), err.size() - 1) << "not one final line: " << err;
  EXPECT_NE(err.find(fragment, at), std::string::npos) << err;
  EXPECT_EQ(err.find("updraft: error"), std::string::npos) << err;
}

// SIGINT mid-bench, in a folder that holds an older complete bench: the run in hand is abandoned,
// bench.partial.json keeps the completed one (valid JSON) and is the folder's only bench file (the
// older bench's files do not stay beside it: the folder is replaced whole), exit code 130, one
// summary line.
TEST(Interrupt, SigintMidBenchKeepsTheCompletedRunsAlone) {
  ScratchDir dir("harden");
  const fs::path out = dir.path() / "b";
  fs::create_directories(out);
  for (const char* name : {"bench.json", "bench.csv", "bench.md", ".updraft-output"}) {
    std::ofstream(out / name) << "an older bench\n";
  }
  Child bench(
      {"bench", "--scenarios", "S1", "--solvers", "sqp,hybrid", "--seeds", "1", "--out", "b"},
      dir.path());
  // The second run (hybrid, about 10 s of CPU) is in progress once its progress line shows.
  ASSERT_TRUE(bench.wait_until(
      [&] { return bench.err().find("[2/2] S1 hybrid seed 1: ") != std::string::npos; }, 300))
      << bench.err();
  EXPECT_EQ(bench.signal_and_wait(SIGINT, 120), 130) << bench.err();
  expect_interrupt_line(bench.err(), "SIGINT", "the bench stopped after 1 of 2 runs");
  EXPECT_EQ(entries(out), (std::vector<std::string>{".updraft-output", "bench.partial.json"}));
  const auto j = nlohmann::json::parse(apptest::read_text(out / "bench.partial.json"));
  EXPECT_EQ(j["runs_completed"], 1);
  EXPECT_EQ(j["runs_total"], 2);
  ASSERT_EQ(j["runs"].size(), 1u);
  EXPECT_EQ(j["runs"][0]["solver"], "sqp");
}

// SIGTERM mid-solve: the solver stops at its next iteration, the best cycle so far is written
// (result.json says "interrupted"), exit code 143.
TEST(Interrupt, SigtermMidSolveWritesTheBestSoFar) {
  ScratchDir dir("harden");
  Child solve({"solve", "S1", "--solver", "hybrid+sqp", "--budget", "screened", "--out", "s"},
              dir.path());
  ASSERT_TRUE(solve.wait_until(
      [&] { return solve.err().find("solve S1 hybrid+sqp seed 1: ") != std::string::npos; }, 300))
      << solve.err();
  EXPECT_EQ(solve.signal_and_wait(SIGTERM, 120), 143) << solve.err();
  expect_interrupt_line(solve.err(), "SIGTERM", "wrote s/trajectory.csv and s/result.json");
  EXPECT_EQ(entries(dir.path() / "s"),
            (std::vector<std::string>{".updraft-output", "result.json", "trajectory.csv"}));
  const auto j = apptest::read_output_json(dir.path(), "s", "result.json");
  EXPECT_EQ(j["interrupted"], "SIGTERM");
  EXPECT_TRUE(j["status"].is_string());
  EXPECT_TRUE(j["trajectory_finite"].get<bool>());
}

// The closed loop (mpc, sensitivity) and the 6DOF simulation (static-soar, trade-study) stop at an
// interrupt between two updates or steps; nothing is written; 130 / 143.
TEST(Interrupt, EveryLongRunningCommandStopsAndWritesNothing) {
  const std::vector<std::vector<std::string>> commands = {
      {"mpc", "M1", "--duration", "86400", "--out", "o"},
      {"sensitivity", "--duration", "86400", "--out", "o"},
      {"static-soar", "day.toml", "--out", "o"},
      {"trade-study", "drag", "--out", "o"}};
  for (const auto& args : commands) {
    for (const int signal : {SIGINT, SIGTERM}) {
      SCOPED_TRACE(args[0] + (signal == SIGINT ? " SIGINT" : " SIGTERM"));
      ScratchDir dir("harden");
      // The static-soaring mission for a day of simulated time (the builtin's 900 s take 0.2 s).
      std::string day =
          apptest::read_text(fs::path(UPDRAFT_SOURCE_DIR) / "problems/scenarios/static_soar.toml");
      const std::size_t at = day.find("duration_s = 900.0");
      ASSERT_NE(at, std::string::npos);
      day.replace(at, 18, "duration_s = 86400.0");
      std::ofstream(dir.path() / "day.toml") << day;
      Child run(args, dir.path());
      // Running for a second: past loading, inside the simulation.
      run.wait_until([] { return false; }, 1);
      const int code = run.signal_and_wait(signal, 120);
      EXPECT_EQ(code, signal == SIGINT ? 130 : 143) << run.err();
      expect_interrupt_line(run.err(), signal == SIGINT ? "SIGINT" : "SIGTERM", "stopped at t = ");
      EXPECT_NE(run.err().find("nothing written"), std::string::npos) << run.err();
      EXPECT_FALSE(fs::exists(dir.path() / "o"));
    }
  }
}

// The reference catalogue stops between its runs: the run in hand finishes, nothing is written.
TEST(Interrupt, ReferenceStopsBetweenRunsAndWritesNothing) {
  for (const int signal : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(signal == SIGINT ? "SIGINT" : "SIGTERM");
    ScratchDir dir("harden");
    Child run({"reference", "all", "--transcription", "trapezoidal,hermite-simpson,radau",
               "--solver", "ipopt,sqp", "--out", "o"},
              dir.path());
    run.wait_until([] { return false; }, 1);
    const int code = run.signal_and_wait(signal, 120);
    EXPECT_EQ(code, signal == SIGINT ? 130 : 143) << run.err();
    expect_interrupt_line(run.err(), signal == SIGINT ? "SIGINT" : "SIGTERM",
                          "reference stopped after ");
    EXPECT_NE(run.err().find("nothing written"), std::string::npos) << run.err();
    EXPECT_FALSE(fs::exists(dir.path() / "o"));
  }
}

// A cycle whose re-simulation diverges (an extreme shear) wrote nothing at all; now result.json
// holds the status and where the cycle diverged, under every kind of solver and under
// collocation; exit code 1.
TEST(SolveOutputs, ADivergingCycleStillWritesItsStatus) {
  ScratchDir dir("harden");
  std::ofstream(dir.path() / "shear.toml") << "base = \"S2\"\nid = \"S2-shear\"\n"
                                              "[[wind.components]]\ntype = \"wind_gradient\"\n"
                                              "h_min_m = 40.0\nh_max_m = 70.0\nw_min_mps = 0.0\n"
                                              "w_max_mps = 100000.0\nshape = 1.0\n"
                                              "direction_deg = 180.0\n";
  for (const std::string solver : {"hybrid", "ipopt", "sqp"}) {
    SCOPED_TRACE(solver);
    const RunResult r = run_updraft(
        {"solve", "shear.toml", "--solver", solver, "--budget", "small", "--out", solver},
        dir.path());
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("the re-simulated cycle diverged"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("(wrote " + solver + "/result.json)"), std::string::npos) << r.err;
    ASSERT_EQ(entries(dir.path() / solver),
              (std::vector<std::string>{".updraft-output", "result.json"}));
    const auto j = apptest::read_output_json(dir.path(), solver, "result.json");
    EXPECT_TRUE(j["status"].is_string());
    EXPECT_FALSE(j["trajectory_finite"].get<bool>());
    EXPECT_FALSE(j["feasible"].get<bool>());
    EXPECT_NE(j["diverged"].get<std::string>().find("non-finite"), std::string::npos);
    // The verdict names the divergence, and no NaN gain or closure is printed or written.
    EXPECT_NE(j["violation"].get<std::string>().find("diverged"), std::string::npos);
    EXPECT_TRUE(j["max_closure_ratio"].is_null());
    EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
  }
  // The same under collocation, whose re-integration diverges.
  const RunResult r = run_updraft({"solve", "shear.toml", "--transcription", "trapezoidal",
                                   "--intervals", "10", "--max-refinements", "0", "--out", "coll"},
                                  dir.path());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("the re-integrated cycle diverged"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
  const auto j = apptest::read_output_json(dir.path(), "coll", "result.json");
  EXPECT_NE(j["violation"].get<std::string>().find("diverged"), std::string::npos);
  EXPECT_TRUE(j["max_closure_ratio"].is_null());
}

// A new run's set replaces the previous run's folder whole (its figures and any other file too);
// a symlink to a folder is written through; temporaries of killed runs (their
// process gone) are removed, a live run's are left alone.
TEST(OutputSets, ANewSetReplacesThePreviousOneAndStaleTemporariesGo) {
  ScratchDir dir("harden");
  ASSERT_EQ(run_updraft({"simulate", "S1", "--out", "a"}, dir.path()).code, 0);
  const fs::path a = dir.path() / "a";
  std::ofstream(a / "altitude_wind.png") << "a figure of the older trajectory";
  std::ofstream(a / "notes.txt") << "mine\n";
  fs::create_directory_symlink("a", dir.path() / "link");
  // A dead process's pid: a child that has exited and been reaped.
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  ::waitpid(dead, nullptr, 0);
  const std::string d = std::to_string(dead), live = std::to_string(::getpid());
  fs::create_directories(dir.path() / (".a.updraft-tmp." + d + ".0"));
  std::ofstream(dir.path() / (".a.updraft-tmp." + d + ".0") / "trajectory.csv") << "half";
  std::ofstream(a / (".summary.json.tmp." + d + ".3")) << "half";
  fs::create_directories(dir.path() / (".a.updraft-tmp." + live + ".0"));

  const RunResult r = run_updraft({"simulate", "S1", "--out", "link/"}, dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(dir.path() / "link"));
  EXPECT_EQ(entries(a),
            (std::vector<std::string>{".updraft-output", "summary.json", "trajectory.csv"}));
  EXPECT_EQ(entries(dir.path()),
            (std::vector<std::string>{".a.updraft-tmp." + live + ".0", "a", "link"}));
}

// Runs `script` (sh) in a private mount namespace, where it may mount a tmpfs; nullopt if this
// system does not allow that (no unshare, no user namespaces).
std::optional<RunResult> run_in_mount_namespace(const std::string& script, const fs::path& cwd) {
  if (std::system("unshare -rm true >/dev/null 2>&1") != 0) return std::nullopt;
  const fs::path out = cwd / ".stdout", err = cwd / ".stderr";
  const std::string cmd = "cd " + apptest::shell_quote(cwd.string()) +
                          " && U=" + apptest::shell_quote(apptest::kBinary) +
                          " unshare -rm sh -c " + apptest::shell_quote(script) + " >" +
                          apptest::shell_quote(out.string()) + " 2>" +
                          apptest::shell_quote(err.string());
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = apptest::read_text(out);
  r.err = apptest::read_text(err);
  return r;
}

// A full disk (a 48 KiB tmpfs: room for one simulate set, not for two; a 4 KiB one for a bench) and
// a read-only one: one line naming the file and the system's reason, exit code 2, the previous set
// untouched, no temporaries; a bench on a full disk fails the same way instead of exiting 0.
TEST(OutputSets, FullAndReadOnlyDisksFailWithOneLineAndKeepThePreviousSet) {
  ScratchDir dir("harden");
  fs::create_directory(dir.path() / "mnt");
  const std::string script =
      "mount -t tmpfs -o size=48k tmpfs mnt || exit 99\n"
      "$U simulate S1 --out mnt/a >/dev/null 2>&1 || exit 98\n"
      "md5sum mnt/a/* > before.md5\n"
      "$U simulate S1 --out mnt/a 2>full.err; echo $? > full.code\n"
      "md5sum -c --quiet before.md5 > full.check 2>&1; ls -A mnt mnt/a > full.ls\n"
      "mkdir tiny && mount -t tmpfs -o size=4k tmpfs tiny || exit 96\n"
      "$U bench --scenarios S1 --solvers hybrid --seeds 1 --budget small --out tiny/b "
      ">/dev/null 2>bench.all; echo $? > bench.code; tail -n 1 bench.all > bench.err\n"
      "mount -o remount,ro mnt || exit 97\n"
      "$U simulate S1 --out mnt/a 2>ro.err; echo $? > ro.code\n"
      "$U simulate S1 --out mnt/c 2>ro_new.err; echo $? > ro_new.code\n"
      "md5sum -c --quiet before.md5 > ro.check 2>&1; ls -A mnt mnt/a > ro.ls\n";
  const auto r = run_in_mount_namespace(script, dir.path());
  if (!r) GTEST_SKIP() << "cannot mount a tmpfs here (unshare -rm is not permitted)";
  ASSERT_EQ(r->code, 0) << r->err;
  const auto text = [&](const char* name) { return apptest::read_text(dir.path() / name); };
  const auto expect_one_line = [](const std::string& err, const std::string& fragment) {
    EXPECT_EQ(err.rfind("updraft: error: ", 0), 0u) << err;
    EXPECT_EQ(err.find('\n'), err.size() - 1) << "not one line: " << err;
    EXPECT_NE(err.find(fragment), std::string::npos) << err;
  };
  EXPECT_EQ(text("full.code"), "2\n");
  expect_one_line(text("full.err"), "No space left on device");
  EXPECT_EQ(text("full.check"), "");  // the previous set, byte for byte
  EXPECT_EQ(text("full.ls"), "mnt:\na\n\nmnt/a:\n.updraft-output\nsummary.json\ntrajectory.csv\n");
  EXPECT_EQ(text("bench.code"), "2\n");
  expect_one_line(text("bench.err"), "No space left on device");
  EXPECT_EQ(text("ro.code"), "2\n");
  expect_one_line(text("ro.err"), "Read-only file system");
  EXPECT_EQ(text("ro_new.code"), "2\n");
  expect_one_line(text("ro_new.err"), "Read-only file system");
  EXPECT_EQ(text("ro.check"), "");
  EXPECT_EQ(text("ro.ls"), "mnt:\na\n\nmnt/a:\n.updraft-output\nsummary.json\ntrajectory.csv\n");
}

// static-soar and trade-study read their scenario file like show does: a device that never ends
// or a FIFO nobody writes is refused at once instead of hanging.
TEST(InputFiles, StaticSoaringScenariosMustBeRegularFiles) {
  ScratchDir dir("harden");
  ASSERT_EQ(::mkfifo((dir.path() / "fifo").c_str(), 0600), 0);
  const auto run_limited = [&](const std::vector<std::string>& args) {
    std::vector<std::string> a = {"-s", "KILL", "20", apptest::kBinary};
    a.insert(a.end(), args.begin(), args.end());
    const fs::path out = dir.path() / ".stdout", err = dir.path() / ".stderr";
    std::string cmd = "cd " + apptest::shell_quote(dir.path().string()) + " && timeout";
    for (const std::string& x : a) cmd += " " + apptest::shell_quote(x);
    cmd += " >" + apptest::shell_quote(out.string()) + " 2>" + apptest::shell_quote(err.string());
    const int status = std::system(cmd.c_str());
    RunResult r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.err = apptest::read_text(err);
    return r;
  };
  for (const std::string file : {"/dev/zero", "fifo", "."}) {
    SCOPED_TRACE(file);
    expect_usage_error(run_limited({"static-soar", file, "--out", "o"}),
                       file + ": not a regular file");
    expect_usage_error(run_limited({"trade-study", "bank", "--scenario", file, "--out", "o"}),
                       file + ": not a regular file");
  }
  EXPECT_FALSE(fs::exists(dir.path() / "o"));
}

// Running out of memory (an address-space limit of 300 MB, below what Ipopt on 20 000 RK4 steps of
// multiple shooting needs) is one line saying so, exit code 2, not "internal error:
// std::bad_alloc" nor a solver failure; result.json still records the status.
TEST(Resources, OutOfMemoryIsOneLineNamingIt) {
  ScratchDir dir("harden");
  std::ofstream(dir.path() / "long.toml") << "base = \"S1\"\nid = \"S1-long\"\n"
                                             "[closed_cycle]\nsteps = 20000\n";
  const fs::path err = dir.path() / ".stderr";
  const std::string cmd = "cd " + apptest::shell_quote(dir.path().string()) +
                          " && ulimit -v 300000 && " + apptest::shell_quote(apptest::kBinary) +
                          " solve long.toml --solver ipopt --budget small --out o >/dev/null 2>" +
                          apptest::shell_quote(err.string());
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = apptest::read_text(err);
  if (r.code == 0) GTEST_SKIP() << "the solve fitted into the limit";
  // The last line (progress lines come before it).
  ASSERT_FALSE(r.err.empty());
  const std::size_t last = r.err.rfind('\n', r.err.size() - 2);
  r.err = last == std::string::npos ? r.err : r.err.substr(last + 1);
  expect_usage_error(r, "out of memory");
  const auto j = apptest::read_output_json(dir.path(), "o", "result.json");
  EXPECT_FALSE(j["usable"].get<bool>());
}

}  // namespace
}  // namespace updraft
