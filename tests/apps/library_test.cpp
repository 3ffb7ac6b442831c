// The trajectory library end to end: a tiny sweep of S1 (three cases solved by the sparse SQP from
// the scenario's guess, in `updraft sweep`'s layout), `updraft library`, and `updraft solve S1
// --guess library:DIR` at a point between them; bad library: guesses exit 2 with one line.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/app_run.hpp"

namespace updraft {
namespace {

namespace fs = std::filesystem;
using apptest::expect_usage_error;
using apptest::read_text;
using apptest::run_updraft;
using apptest::RunResult;
using apptest::ScratchDir;
using Json = nlohmann::json;

void write_json(const fs::path& p, const Json& j) { std::ofstream(p) << j.dump(1); }

// A tiny sweep of S1 over wind.0.peak_mps, solved by the SQP (under a second each).
class TinyLibrary : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir("library");
    const std::vector<double> peaks = {1.45, 1.55, 1.65};
    Json rows = Json::array();
    for (std::size_t k = 0; k < peaks.size(); ++k) {
      const std::string id = "c000" + std::to_string(k);
      const RunResult r = run_updraft(
          {"solve", "S1", "--solver", "sqp", "--set", "wind.0.peak_mps=" + std::to_string(peaks[k]),
           "--out", "sweep/cases/" + id, "--quiet"},
          dir_->path());
      ASSERT_EQ(r.code, 0) << r.err;
      const Json res = Json::parse(read_text(dir_->path() / "sweep/cases" / id / "result.json"));
      rows.push_back({{"case", id},
                      {"parameters", {{"wind.0.peak_mps", peaks[k]}}},
                      {"status", "converged"},
                      {"feasible", res["feasible"]},
                      {"gain_m", res["altitude_gain_m"]},
                      {"tf_s", res["tf_s"]},
                      {"dir", "cases/" + id}});
    }
    write_json(dir_->path() / "sweep/sweep.json", {{"sweep_hash", "test"},
                                                   {"base", "S1"},
                                                   {"solver", "sqp"},
                                                   {"parameters", {"wind.0.peak_mps"}},
                                                   {"rows", rows}});
    const RunResult lib = run_updraft({"library", "sweep"}, dir_->path());
    ASSERT_EQ(lib.code, 0) << lib.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static ScratchDir* dir_;
};
ScratchDir* TinyLibrary::dir_ = nullptr;

TEST_F(TinyLibrary, IndexHoldsTheFeasibleCasesWithTheSweptRangeAsScale) {
  const Json index = Json::parse(read_text(dir_->path() / "sweep/library/index.json"));
  EXPECT_EQ(index["format"], "updraft-trajectory-library");
  EXPECT_EQ(index["base"], "S1");
  EXPECT_EQ(index["parameters"], Json({"wind.0.peak_mps"}));
  EXPECT_NEAR(index["scales"][0].get<double>(), 0.2, 1e-12);
  const Json sweep = Json::parse(read_text(dir_->path() / "sweep/sweep.json"));
  int feasible = 0;
  for (const auto& row : sweep["rows"]) feasible += row["feasible"].get<bool>() ? 1 : 0;
  ASSERT_GE(feasible, 2);
  ASSERT_EQ(index["cases"].size(), static_cast<std::size_t>(feasible));
  // Each case file holds the solve's decision vector as it was.
  for (const auto& c : index["cases"]) {
    const std::string id = c["case"];
    const Json file =
        Json::parse(read_text(dir_->path() / "sweep/library" / c["file"].get<std::string>()));
    const Json res = Json::parse(read_text(dir_->path() / "sweep/cases" / id / "result.json"));
    EXPECT_EQ(file["decision"]["values"], res["solution"]) << id;
    EXPECT_EQ(file["tau"].front(), 0.0);
    EXPECT_EQ(file["tau"].back(), 1.0);
    EXPECT_EQ(file["states"].size(), 201u);  // S1's 200 RK4 steps
  }
}

TEST_F(TinyLibrary, SolveWarmStartsFromTheNearestCasesAndRecordsThem) {
  const RunResult r = run_updraft({"solve", "S1", "--solver", "sqp", "--guess", "library:sweep",
                                   "--set", "wind.0.peak_mps=1.6", "--out", "warm"},
                                  dir_->path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("library guess: "), std::string::npos) << r.out;
  const Json res = Json::parse(read_text(dir_->path() / "warm/result.json"));
  EXPECT_EQ(res["status"], "CONVERGED");
  EXPECT_TRUE(res["feasible"].get<bool>());
  EXPECT_EQ(res["guess"], "library:sweep");
  const Json& lg = res["library_guess"];
  EXPECT_DOUBLE_EQ(lg["query"]["wind.0.peak_mps"].get<double>(), 1.6);
  ASSERT_GE(lg["cases"].size(), 2u);
  // 1.6 lies halfway between 1.55 and 1.65 (scaled distance 0.25 each, equal weights).
  const Json index = Json::parse(read_text(dir_->path() / "sweep/library/index.json"));
  if (index["cases"].size() == 3) {
    EXPECT_EQ(lg["cases"][0]["case"], "c0001");
    EXPECT_EQ(lg["cases"][1]["case"], "c0002");
    EXPECT_EQ(lg["cases"][2]["case"], "c0000");
    EXPECT_NEAR(lg["cases"][0]["distance"].get<double>(), 0.25, 1e-9);
    EXPECT_NEAR(lg["cases"][1]["distance"].get<double>(), 0.25, 1e-9);
    EXPECT_NEAR(lg["cases"][0]["weight"].get<double>(), lg["cases"][1]["weight"].get<double>(),
                1e-9);
  }
  double sum = 0.0;
  for (const auto& c : lg["cases"]) sum += c["weight"].get<double>();
  EXPECT_NEAR(sum, 1.0, 1e-12);
  // Candidates: the blend, then each case; the chosen one started the solve.
  ASSERT_EQ(lg["candidates"].size(), lg["cases"].size() + 1);
  EXPECT_EQ(lg["candidates"][0]["name"], "blend");
  const std::string chosen = lg["chosen"];
  EXPECT_EQ(res["start_outcomes"][0]["guess"], "library:sweep (" + chosen + ")");
  EXPECT_FALSE(lg["resampled"].get<bool>());

  // An exact match takes that case alone.
  const RunResult exact =
      run_updraft({"solve", "S1", "--solver", "sqp", "--guess", "library:sweep", "--neighbours",
                   "2", "--set", "wind.0.peak_mps=1.55", "--out", "exact"},
                  dir_->path());
  ASSERT_EQ(exact.code, 0) << exact.err;
  const Json ex = Json::parse(read_text(dir_->path() / "exact/result.json"));
  EXPECT_EQ(ex["library_guess"]["cases"].size(), 2u);
  EXPECT_EQ(ex["library_guess"]["cases"][0]["case"], "c0001");
  EXPECT_EQ(ex["library_guess"]["cases"][0]["weight"], 1.0);
  EXPECT_EQ(ex["library_guess"]["candidates"][0]["name"], "c0001");  // no blend
  EXPECT_TRUE(ex["feasible"].get<bool>());
}

// --library-starts N: the first N starts begin from the N best-ranked candidates, each solved;
// the best feasible start is kept and "chosen" names the candidate it began from.
TEST_F(TinyLibrary, LibraryStartsSolveFromTheBestRankedCandidatesAndKeepTheBest) {
  const std::vector<std::string> base = {"solve", "S1", "--solver", "sqp", "--guess",
                                         "library:sweep", "--set", "wind.0.peak_mps=1.6"};
  auto with = [&base](std::vector<std::string> more) {
    std::vector<std::string> a = base;
    a.insert(a.end(), more.begin(), more.end());
    return a;
  };
  const RunResult one = run_updraft(with({"--out", "one"}), dir_->path());
  ASSERT_EQ(one.code, 0) << one.err;
  const RunResult three = run_updraft(with({"--library-starts", "3", "--out", "three"}),
                                      dir_->path());
  ASSERT_EQ(three.code, 0) << three.err;
  const Json r1 = Json::parse(read_text(dir_->path() / "one/result.json"));
  const Json r3 = Json::parse(read_text(dir_->path() / "three/result.json"));
  const Json& lg = r3["library_guess"];
  ASSERT_EQ(lg["candidates"].size(), 4u);  // the blend and three cases: all distinct
  EXPECT_EQ(lg["library_starts"], 3);
  EXPECT_EQ(r3["starts"], 3);  // --starts defaults to --library-starts
  ASSERT_EQ(lg["started"].size(), 3u);
  ASSERT_EQ(r3["start_outcomes"].size(), 3u);
  // The best-evaluated candidate starts first, as the single warm start does; the three started
  // are distinct.
  EXPECT_EQ(lg["started"][0], lg["best_evaluated"]);
  EXPECT_EQ(lg["started"][0], r1["library_guess"]["chosen"]);
  EXPECT_NE(lg["started"][0], lg["started"][1]);
  EXPECT_NE(lg["started"][1], lg["started"][2]);
  EXPECT_NE(lg["started"][0], lg["started"][2]);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(r3["start_outcomes"][k]["guess"],
              "library:sweep (" + lg["started"][k].get<std::string>() + ")");
  }
  // Start 0 is the single warm start's solve, exactly.
  EXPECT_EQ(r3["start_outcomes"][0]["altitude_gain_m"], r1["altitude_gain_m"]);
  // The kept start is the best feasible of the three; chosen names its candidate.
  double best = -1e300;
  int best_k = -1;
  for (int k = 0; k < 3; ++k) {
    const Json& o = r3["start_outcomes"][k];
    if (o["feasible"].get<bool>() && o["altitude_gain_m"].get<double>() > best) {
      best = o["altitude_gain_m"].get<double>();
      best_k = k;
    }
  }
  ASSERT_GE(best_k, 0);
  EXPECT_EQ(r3["best_start"], best_k + 1);
  EXPECT_EQ(r3["altitude_gain_m"].get<double>(), best);
  EXPECT_GE(best, r1["altitude_gain_m"].get<double>());
  EXPECT_EQ(lg["chosen"], lg["started"][best_k]);

  // More starts than library starts: the later ones are random; on worker processes the same.
  const RunResult workers = run_updraft(
      with({"--library-starts", "2", "--starts", "3", "--workers", "2", "--out", "workers"}),
      dir_->path());
  ASSERT_EQ(workers.code, 0) << workers.err;
  const Json rw = Json::parse(read_text(dir_->path() / "workers/result.json"));
  ASSERT_EQ(rw["start_outcomes"].size(), 3u);
  EXPECT_EQ(rw["start_outcomes"][0]["guess"], r3["start_outcomes"][0]["guess"]);
  EXPECT_EQ(rw["start_outcomes"][1]["guess"], r3["start_outcomes"][1]["guess"]);
  EXPECT_EQ(rw["start_outcomes"][2]["guess"], "random");
  EXPECT_EQ(rw["start_outcomes"][0]["altitude_gain_m"], r3["start_outcomes"][0]["altitude_gain_m"]);
  EXPECT_EQ(rw["start_outcomes"][1]["altitude_gain_m"], r3["start_outcomes"][1]["altitude_gain_m"]);
  const int kept = rw["best_start"].get<int>() - 1;
  EXPECT_EQ(rw["library_guess"]["chosen"],
            kept < 2 ? rw["library_guess"]["started"][kept] : Json());
}

// A composition (hybrid+sqp under the smoke-test budget): each library start runs the global
// phase from its own candidate, then the local solve.
TEST_F(TinyLibrary, LibraryStartsWorkWithACompositionToo) {
  const RunResult r = run_updraft(
      {"solve", "S1", "--solver", "hybrid+sqp", "--budget", "small", "--guess", "library:sweep",
       "--library-starts", "2", "--set", "wind.0.peak_mps=1.6", "--out", "composed"},
      dir_->path());
  ASSERT_EQ(r.code, 0) << r.err;
  const Json res = Json::parse(read_text(dir_->path() / "composed/result.json"));
  // A warm start never ends below a feasible guess, whatever the smoke budget finds.
  EXPECT_TRUE(res["feasible"].get<bool>());
  const Json& lg = res["library_guess"];
  ASSERT_EQ(lg["started"].size(), 2u);
  ASSERT_EQ(res["start_outcomes"].size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(res["start_outcomes"][k]["guess"],
              "library:sweep (" + lg["started"][k].get<std::string>() + ")");
  }
  EXPECT_EQ(lg["chosen"], lg["started"][res["best_start"].get<int>() - 1]);
}

TEST_F(TinyLibrary, BadLibraryStartsExitTwoWithOneLine) {
  const fs::path d = dir_->path();
  const std::vector<std::string> lib = {"solve", "S1", "--solver", "sqp", "--guess",
                                        "library:sweep", "--out", "x"};
  auto with = [&lib](std::vector<std::string> more) {
    std::vector<std::string> a = lib;
    a.insert(a.end(), more.begin(), more.end());
    return a;
  };
  expect_usage_error(run_updraft(with({"--library-starts", "0"}), d),
                     "--library-starts must be in [1, --neighbours + 1 = 5] (the nearest cases "
                     "and their blend), got 0");
  expect_usage_error(run_updraft(with({"--library-starts", "4", "--neighbours", "2"}), d),
                     "--library-starts must be in [1, --neighbours + 1 = 3]");
  expect_usage_error(run_updraft(with({"--library-starts", "3", "--starts", "2"}), d),
                     "--starts 2 is fewer than --library-starts 3");
  expect_usage_error(
      run_updraft({"solve", "S1", "--solver", "sqp", "--library-starts", "2", "--out", "x"}, d),
      "--library-starts applies to --guess library:DIR");
  EXPECT_FALSE(fs::exists(d / "x"));
}

TEST_F(TinyLibrary, BadLibraryGuessesExitTwoWithOneLine) {
  const fs::path d = dir_->path();
  expect_usage_error(
      run_updraft({"solve", "S1", "--solver", "sqp", "--guess", "library:nowhere", "--out", "x"},
                  d),
      "--guess library:nowhere: nowhere: no such folder");
  expect_usage_error(
      run_updraft({"solve", "S1", "--solver", "sqp", "--guess", "library:", "--out", "x"}, d),
      "--guess library:DIR needs the folder");
  expect_usage_error(
      run_updraft({"solve", "S1", "--solver", "sqp", "--neighbours", "2", "--out", "x"}, d),
      "--neighbours applies to --guess library:DIR");
  expect_usage_error(run_updraft({"solve", "S1", "--solver", "sqp", "--guess", "library:sweep",
                                  "--neighbours", "0", "--out", "x"},
                                 d),
                     "--neighbours must be >= 1, got 0");
  expect_usage_error(run_updraft({"library", "nowhere"}, d), "nowhere/sweep.json: no such file");
  EXPECT_FALSE(fs::exists(d / "x"));

  // A library indexed on a key S1 does not have (S1's wind has no gradient).
  fs::create_directories(d / "other");
  Json index = Json::parse(read_text(d / "sweep/library/index.json"));
  for (const auto& c : index["cases"]) {
    Json file = Json::parse(read_text(d / "sweep/library" / c["file"].get<std::string>()));
    file["parameters"] = {{"gradient.w_max_mps", 2.0}};
    write_json(d / "other" / c["file"].get<std::string>(), file);
  }
  index["parameters"] = {"gradient.w_max_mps"};
  for (auto& c : index["cases"]) c["parameters"] = {{"gradient.w_max_mps", 2.0}};
  write_json(d / "other/index.json", index);
  expect_usage_error(
      run_updraft({"solve", "S1", "--solver", "sqp", "--guess", "library:other", "--out", "x"}, d),
      "parameters: 'gradient.w_max_mps' is not a key of scenario S1");
  // An empty library.
  index["cases"] = Json::array();
  write_json(d / "other/index.json", index);
  expect_usage_error(
      run_updraft({"solve", "S1", "--solver", "sqp", "--guess", "library:other", "--out", "x"}, d),
      "cases: the library is empty");
  EXPECT_FALSE(fs::exists(d / "x"));
}

}  // namespace
}  // namespace updraft
