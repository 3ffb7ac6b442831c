#pragma once
// WorkerProbe: the policy of SqpOptions::adaptive_threads, whether RiccatiSqp's worker thread runs
// the next iteration, from the measured wall times of the iterations so far.
//
// A probe times kIterations / 2 iterations without the worker (window 0), kIterations with it
// (window 1) and kIterations / 2 without again (window 2), so that a cost drifting with the
// flight weighs alike on both sides. The worker is kept if window 1's total is at most kMargin
// times the other two's (a tie is not worth it: a worker on a shared core also stalls, rarely,
// for whole time slices, which a short window may miss). Window 1 ends, and the probe with it, as
// soon as the worker could be kept only if window 2 came out a quarter dearer than window 0
// (kForetold): once its running total exceeds kForetold kMargin times twice window 0's, or, after
// kForetellAfter more iterations than its first (which may pay the worker's wake-up), once their
// mean foretells that total. So a worker that stalls for
// a time slice, or runs slower than this thread alone, costs the probe a few iterations, not a
// window. The verdict holds for kPeriod iterations, twice as many each time a probe confirms it (up
// to 16 kPeriod), then the next probe starts. The first probe follows kIterations iterations
// without the worker (a controller's first, costlier updates).
//
// Plain data, no clock: the caller times its iterations. Not thread-safe (the solver's thread).

#include <algorithm>
#include <array>

namespace updraft::sqp {

class WorkerProbe {
 public:
  static constexpr int kIterations = 16;     // a probe's iterations with the worker
  static constexpr int kPeriod = 1024;       // iterations from a verdict to the next probe
  static constexpr double kMargin = 0.9;     // the worker stays if 10 % faster in the probe
  static constexpr double kForetold = 1.25;  // the drift allowed for before a probe ends early
  static constexpr int kForetellAfter = 4;   // window 1's iterations past its first before
                                             // its projection counts

  // Whether the worker runs the next iteration.
  bool worker_wanted() const { return wanted_; }
  // Probes completed so far.
  int probes() const { return probes_; }

  // Records the wall time (s) of the iteration that just ran (with the worker if
  // worker_wanted() was true for it); returns worker_wanted() for the next one.
  bool account(double seconds) {
    if (window_ == kNone) {
      if (++since_probe_ >= period_) start_window(0, false);
      return wanted_;
    }
    times_[window_][count_++] = seconds;
    bool lost = false;
    if (window_ == 1) {
      // What window 1 may take for the worker to stay, were window 2 as dear as window 0, with
      // kForetold's allowance for a cost that drifts upwards with the flight. The first
      // iteration with the worker may pay its wake-up: it counts, but is not projected.
      const double allowed = kForetold * kMargin * 2.0 * total(0, kHalf);
      const double so_far = total(1, count_), first = times_[1][0];
      lost = so_far > allowed ||
             (count_ > kForetellAfter &&
              first + (so_far - first) / (count_ - 1) * (kIterations - 1) > allowed);
    }
    if (count_ < (window_ == 1 ? kIterations : kHalf) && !lost) return wanted_;
    if (window_ == 0) {
      start_window(1, true);
    } else if (window_ == 1 && !lost) {
      start_window(2, false);
    } else {
      const bool with_worker =
          !lost && total(1, kIterations) < kMargin * (total(0, kHalf) + total(2, kHalf));
      // The same verdict again doubles the time to the next probe.
      period_ = with_worker == chose_worker_ && probes_ > 0 ? std::min(2 * period_, 16 * kPeriod)
                                                            : kPeriod;
      chose_worker_ = with_worker;
      ++probes_;
      window_ = kNone;
      since_probe_ = 0;
      wanted_ = with_worker;
    }
    return wanted_;
  }

 private:
  static constexpr int kHalf = kIterations / 2;
  static constexpr int kNone = 3;
  void start_window(int w, bool with_worker) {
    window_ = w;
    count_ = 0;
    wanted_ = with_worker;
  }
  // A window's total over its first `iterations`: the mean, not the median, since throughput is
  // what counts and a worker preempted by another job stalls a few iterations for a time slice.
  double total(int w, int iterations) const {
    double t = 0.0;
    for (int k = 0; k < iterations; ++k) t += times_[w][k];
    return t;
  }

  bool wanted_ = false;
  int window_ = kNone;  // 0 and 2 without the worker, 1 with it, kNone between probes
  int count_ = 0, since_probe_ = 0;
  int period_ = kIterations, probes_ = 0;  // the first probe after kIterations iterations
  bool chose_worker_ = false;
  std::array<std::array<double, kIterations>, 3> times_{};
};

}  // namespace updraft::sqp
