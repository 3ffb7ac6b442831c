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

TEST(WorkerProbe, AStallingWorkerEndsItsWindowEarly) {
  WorkerProbe p;
  // The with-window's mean exceeds twice the first window's after its 4th iteration.
  const int with = run(p, 3 * kWindow, [](int, bool w) { return w ? 5.0e-4 : 1.0e-4; });
  EXPECT_EQ(with, 4);
  EXPECT_EQ(p.probes(), 1);
  EXPECT_FALSE(p.worker_wanted());
}

TEST(WorkerProbe, AConfirmedVerdictDoublesTheTimeToTheNextProbe) {
  WorkerProbe p;
  auto slower = [](int, bool w) { return w ? 1.5e-4 : 1.0e-4; };
  run(p, 3 * kWindow, slower);  // the first probe: without
  ASSERT_EQ(p.probes(), 1);
  run(p, WorkerProbe::kPeriod + 2 * kWindow, slower);  // the second, confirming it
  ASSERT_EQ(p.probes(), 2);
  // The third starts 2 kPeriod iterations later.
  run(p, 2 * WorkerProbe::kPeriod - 1, slower);
  EXPECT_FALSE(p.worker_wanted());
  run(p, kWindow / 2 + 1, slower);
  EXPECT_TRUE(p.worker_wanted());  // inside the third probe's with-window
}

}  // namespace
}  // namespace updraft::sqp
