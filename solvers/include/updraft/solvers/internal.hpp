#pragma once
// Support of the solver layer and the modules built on it (cycles, studies): argument checks,
// portable random numbers, a parallel loop and progress bookkeeping. Not part of the API: the
// names may change between versions.

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "updraft/solvers/solver.hpp"

namespace updraft::internal {

// Throws std::invalid_argument("<field> must be <requirement>, got <value>") unless ok.
template <typename T>
void require(bool ok, const char* field, const char* requirement, const T& value) {
  if (ok) return;
  std::ostringstream os;
  os << field << " must be " << requirement << ", got " << value;
  throw std::invalid_argument(os.str());
}

// SplitMix64, used to seed and to derive sub-seeds.
inline std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// xoshiro256** (Blackman and Vigna): portable, so results do not depend on the standard library.
class Random {
 public:
  explicit Random(std::uint64_t seed) {
    for (auto& s : s_) s = splitmix64(seed);
  }
  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

// A fixed set of worker threads for parallel loops; the calling thread takes part. Tasks are
// handed out by an atomic counter; the first exception thrown by a task is rethrown by run().
class ParallelFor {
 public:
  // `num_threads` counts the caller; 1 means no extra threads.
  explicit ParallelFor(int num_threads);
  ~ParallelFor();
  ParallelFor(const ParallelFor&) = delete;
  ParallelFor& operator=(const ParallelFor&) = delete;

  int num_threads() const { return static_cast<int>(workers_.size()) + 1; }
  // Calls task(i) for i = 0..count-1, concurrently, and waits for all of them.
  void run(int count, const std::function<void(int)>& task);

 private:
  void worker_loop();
  void drain();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(int)>* task_ = nullptr;
  int count_ = 0;
  int next_ = 0;
  int active_ = 0;
  std::uint64_t generation_ = 0;
  bool shutdown_ = false;
  std::exception_ptr error_;
};

// Resolves num_threads = 0 to the hardware concurrency, capped at max_useful (>= 1).
int resolve_threads(int num_threads, int max_useful);

// The progress bookkeeping shared by SolveContext and NlpSolveContext: appends `record` to the
// history, logs "<objective_label> = <objective> <measure_label> = <measure>" at verbosity 2
// (format_iteration(record) when measure_label is null: the constrained solvers),
// then calls the callback and checks the wall-time budget. Returns false (and sets stopped /
// stop_status) when the solver must stop.
bool record_progress(const CommonOptions& options, const IterationRecord& record,
                     const char* objective_label, const char* measure_label, double measure,
                     std::vector<IterationRecord>& history, bool& stopped,
                     SolverStatus& stop_status);
// Appends a closing record at the returned point (`objective`, `violation`; the last record's
// phase) when evaluations were spent after the last record, e.g. in a failed line search, so
// that the history's last counts are the result's. Calls no callback: the solve is over.
void close_history(std::vector<IterationRecord>& history, double objective, double violation,
                   long cost_evals, long grad_evals, double elapsed_s);
// "" if `b` has `size` entries with lower <= upper, no NaN and no infinite wrong side; else
// "[inconsistent ]<what> bounds ..." naming the entry by name(i). `what` may be empty.
std::string check_bounds(const Bounds& b, int size, const std::string& what,
                         const std::function<std::string(int)>& name);
// The message matching a stop status ("" when not stopped).
std::string stop_message(bool stopped, SolverStatus stop_status);
// Sends a line to the options' log sink (or stderr) if verbosity >= level.
void write_log(const CommonOptions& options, int level, const std::string& line);

}  // namespace updraft::internal
