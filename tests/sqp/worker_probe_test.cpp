// WorkerProbe (SqpOptions::adaptive_threads' policy) on synthetic iteration times.

#include "updraft/sqp/worker_probe.hpp"

#include <gtest/gtest.h>

#include <functional>

namespace updraft::sqp {
namespace {

constexpr int kWindow = WorkerProbe::kIterations;

// Runs `iterations` iterations whose wall time is time(k, with_worker); returns the iterations
// that ran with the worker.
int run(WorkerProbe& p, int iterations, const std::function<double(int, bool)>& time) {
  int with = 0;
  for (int k = 0; k < iterations; ++k) {
    const bool w = p.worker_wanted();
    with += w;
    p.account(time(k, w));
  }
  return with;
}

// Iteration times of 1e-4 s without the worker; with it, `first` for its first iteration and
// `rest` for every later one.
std::function<double(int, bool)> with_worker_first_then(double first, double rest) {
  return [first, rest, seen = false](int, bool w) mutable {
    if (!w) return 1.0e-4;
    const double t = seen ? rest : first;
    seen = true;
    return t;
  };
}

TEST(WorkerProbe, KeepsAWorkerThatHalvesTheIterationAfterTheFirstProbe) {
  WorkerProbe p;
  EXPECT_FALSE(p.worker_wanted());
  // kWindow iterations before the probe, then 8 without, 16 with, 8 without.
  const int warm_up = kWindow, probe = 2 * kWindow;
  EXPECT_EQ(run(p, warm_up + probe, [](int, bool w) { return w ? 1.0e-4 : 2.0e-4; }), kWindow);
  EXPECT_TRUE(p.worker_wanted());
  EXPECT_EQ(p.probes(), 1);
  // The verdict holds for kPeriod iterations, then the next probe starts without the worker.
  EXPECT_EQ(run(p, WorkerProbe::kPeriod - 1, [](int, bool w) { return w ? 1.0e-4 : 2.0e-4; }),
            WorkerProbe::kPeriod - 1);
  p.account(1.0e-4);
  EXPECT_FALSE(p.worker_wanted());
}

TEST(WorkerProbe, ATieIsNotWorthAWorker) {
  WorkerProbe p;
  run(p, 3 * kWindow, [](int, bool w) { return w ? 0.95e-4 : 1.0e-4; });  // 5 % faster
  EXPECT_EQ(p.probes(), 1);
  EXPECT_FALSE(p.worker_wanted());
}

TEST(WorkerProbe, ACostDriftingWithTheFlightWeighsAlikeOnBothSides) {
  // The iterations get dearer by 2 % each, whoever runs them: a with-window after a
  // without-window would look 30 % dearer, one before it 30 % cheaper.
  WorkerProbe p;
  run(p, 3 * kWindow, [](int k, bool) { return 1.0e-4 * (1.0 + 0.02 * k); });
  EXPECT_EQ(p.probes(), 1);
  EXPECT_FALSE(p.worker_wanted());
  // With the worker 20 % faster under the same drift it is kept.
  WorkerProbe q;
  run(q, 3 * kWindow, [](int k, bool w) { return (w ? 0.8e-4 : 1.0e-4) * (1.0 + 0.02 * k); });
  EXPECT_TRUE(q.worker_wanted());
}

TEST(WorkerProbe, AWorkerThatCannotWinEndsTheProbeEarly) {
  // A worker five times slower: at its 4th iteration the window's running total exceeds what it
  // may take.
  WorkerProbe p;
  EXPECT_EQ(run(p, 3 * kWindow, [](int, bool w) { return w ? 5.0e-4 : 1.0e-4; }), 4);
  EXPECT_EQ(p.probes(), 1);
  EXPECT_FALSE(p.worker_wanted());
  // One 30 % slower (a second core shared with another guest) likewise.
  WorkerProbe q;
  EXPECT_EQ(run(q, 3 * kWindow, [](int, bool w) { return w ? 1.3e-4 : 1.0e-4; }),
            WorkerProbe::kForetellAfter + 1);
  EXPECT_FALSE(q.worker_wanted());
  // A worker that stalls for a 4 ms time slice in its first iteration ends the window there.
  WorkerProbe r;
  EXPECT_EQ(run(r, 3 * kWindow, with_worker_first_then(4.0e-3, 0.5e-4)), 1);
  EXPECT_EQ(r.probes(), 1);
  EXPECT_FALSE(r.worker_wanted());
}

TEST(WorkerProbe, AWorkerThatWakesSlowlyAndThenPaysIsKept) {
  // The first iteration with the worker pays its wake-up (four times an iteration), the others
  // are 40 % faster than without it.
  WorkerProbe p;
  EXPECT_EQ(run(p, 3 * kWindow, with_worker_first_then(4.0e-4, 0.6e-4)), kWindow);
  EXPECT_EQ(p.probes(), 1);
  EXPECT_TRUE(p.worker_wanted());
}

TEST(WorkerProbe, AConfirmedVerdictDoublesTheTimeToTheNextProbe) {
  WorkerProbe p;
  auto slower = [](int, bool w) { return w ? 1.5e-4 : 1.0e-4; };
  // Iterations until the next with-window starts.
  auto to_next_window = [&] {
    int k = 0;
    for (; !p.worker_wanted(); ++k) p.account(slower(k, false));
    return k;
  };
  auto finish_probe = [&] {
    for (int k = 0; p.worker_wanted(); ++k) p.account(slower(k, true));
  };
  EXPECT_EQ(to_next_window(), kWindow + kWindow / 2);  // the first probe: without
  finish_probe();
  ASSERT_EQ(p.probes(), 1);
  EXPECT_EQ(to_next_window(), WorkerProbe::kPeriod + kWindow / 2);  // the second, confirming it
  finish_probe();
  ASSERT_EQ(p.probes(), 2);
  EXPECT_EQ(to_next_window(), 2 * WorkerProbe::kPeriod + kWindow / 2);  // the third
}

}  // namespace
}  // namespace updraft::sqp
