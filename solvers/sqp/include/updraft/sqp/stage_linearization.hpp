#pragma once
// StageLinearization<Nx, Nu>: the two-phase dynamics derivatives of a StageProblem for the
// Riccati SQP (riccati_sqp.hpp), stage by stage or in the problem's batches, with their
// workspaces.
//
// If the problem batches (batch_width() > 1 and a workspace per batch can be made) the stages form
// groups of width() from the end (group 0 holds stages n - width() .. n - 1, the last group starts
// at stage 0) and each group's derivatives are computed at once (for the glider: eight stages in
// SIMD lanes). Otherwise, when asked for per-stage workspaces, each stage has its own; otherwise
// there are none (ready() is false) and the solver uses the one-phase dynamics_hessian().
// The results are the one-phase ones to the last bit either way (the problem's contract).
//
// Memory: the constructor makes every workspace but the groups' (make_group_workspaces()).
// Thread safety: forward calls for different groups (or stages) may run concurrently; a Hessian
// call reads its group's workspace only.

#include <algorithm>
#include <atomic>
#include <memory>
#include <stdexcept>
#include <vector>

#include "updraft/core/stage_problem.hpp"
#include "updraft/sqp/riccati.hpp"

namespace updraft::sqp {

template <int Nx, int Nu>
class StageLinearization {
 public:
  using Problem = StageProblem<Nx, Nu>;
  using VectorX = typename Problem::VectorX;
  using VectorU = typename Problem::VectorU;
  using MatrixXX = typename Problem::MatrixXX;
  using MatrixXU = typename Problem::MatrixXU;
  using MatrixUX = typename Problem::MatrixUX;
  using MatrixUU = typename Problem::MatrixUU;
  using Stage = LqStage<Nx, Nu>;
  static constexpr int kMaxWidth = 16;

  StageLinearization(const Problem& problem, int n, bool per_stage_workspaces)
      : problem_(&problem), n_(n) {
    const int width = problem.batch_width();
    if (width > 1 && width <= kMaxWidth) {
      scratch_ = problem.make_batch_workspace();
      if (scratch_) {
        width_ = width;
        return;
      }
    }
    if (!per_stage_workspaces) return;
    for (int i = 0; i < n; ++i) {
      std::unique_ptr<StageWorkspace> w = problem.make_stage_workspace();
      if (!w) break;
      workspaces_.push_back(std::move(w));
    }
    if (static_cast<int>(workspaces_.size()) != n) workspaces_.clear();
  }

  // Batched: makes the workspace of every group, which forward() and add_hessians() use without
  // `scratch` (the constructor makes only the scratch one). Call it on the thread that is to fault
  // their pages in, before any call without `scratch`: a workspace's pages are faulted in where
  // the problem's factory first writes it (SoaringStageProblem zeroes the part in use), which on
  // a virtual machine takes milliseconds for a horizon's worth. Stops early, returning false, once
  // *cancel is true (checked between groups); throws std::runtime_error if the problem makes no
  // workspace. Not thread-safe. Otherwise (not batched) it does nothing and returns true.
  bool make_group_workspaces(const std::atomic<bool>* cancel = nullptr) {
    if (!batched()) return true;
    workspaces_.reserve(num_groups());
    while (static_cast<int>(workspaces_.size()) < num_groups()) {
      if (cancel && cancel->load(std::memory_order_relaxed)) return false;
      std::unique_ptr<StageWorkspace> w = problem_->make_batch_workspace();
      if (!w) throw std::runtime_error("StageLinearization: make_batch_workspace() failed");
      workspaces_.push_back(std::move(w));
    }
    return true;
  }

  // Whether the two-phase derivatives are available (in batches, or per stage).
  bool ready() const { return batched() || !workspaces_.empty(); }
  bool batched() const { return width_ > 1; }
  // Stages per group (1 unless batched).
  int width() const { return width_; }
  int num_groups() const { return (n_ + width_ - 1) / width_; }
  // Group g holds stages group_last(g) .. group_first(g).
  int group_first(int g) const { return n_ - 1 - g * width_; }
  int group_last(int g) const { return std::max(0, group_first(g) - width_ + 1); }
  int group_of(int stage) const { return (n_ - 1 - stage) / width_; }

  // The lambda-free part of group g into its workspace(s), each stage's A and B into lq[i]; x, u
  // and lq are indexed by stage. Batched, `scratch` puts it into one workspace shared by all
  // groups instead of the group's own (a sweep that computes each group's Hessians right after
  // its forward part keeps that workspace in the cache).
  void forward(int g, const VectorX* x, const VectorU* u, Stage* lq, bool scratch = false) {
    const int hi = group_first(g), lo = group_last(g);
    if (!batched()) {
      VectorX xn;
      problem_->dynamics_forward(hi, x[hi], u[hi], *workspaces_[hi]);
      problem_->dynamics_jacobian_from(hi, *workspaces_[hi], xn, lq[hi].a, lq[hi].b);
      return;
    }
    MatrixXX* a[kMaxWidth];
    MatrixXU* b[kMaxWidth];
    for (int i = lo; i <= hi; ++i) {
      a[i - lo] = &lq[i].a;
      b[i - lo] = &lq[i].b;
    }
    problem_->dynamics_forward_batch(lo, hi - lo + 1, x + lo, u + lo, batch_workspace(g, scratch),
                                     a, b);
  }
  // Adds group g's dynamics Hessians of p[i + 1]' F_i to lq[i].q, m and r (after forward() with
  // the same `scratch`).
  void add_hessians(int g, const VectorX* p, Stage* lq, bool scratch = false) const {
    const int hi = group_first(g), lo = group_last(g);
    MatrixXX hxx[kMaxWidth];
    MatrixUX hux[kMaxWidth];
    MatrixUU huu[kMaxWidth];
    if (batched()) {
      problem_->dynamics_hessian_batch(lo, hi - lo + 1, batch_workspace(g, scratch), p + lo + 1,
                                       hxx, hux, huu);
    } else {
      VectorX xn;
      MatrixXX a;
      MatrixXU b;
      problem_->dynamics_hessian_from(hi, *workspaces_[hi], p[hi + 1], xn, a, b, hxx[0], hux[0],
                                      huu[0]);
    }
    for (int i = hi; i >= lo; --i) {
      lq[i].q += hxx[i - lo];
      lq[i].m += hux[i - lo];
      lq[i].r += huu[i - lo];
    }
  }

 private:
  StageWorkspace& batch_workspace(int g, bool scratch) const {
    return scratch ? *scratch_ : *workspaces_[static_cast<std::size_t>(g)];
  }

  const Problem* problem_;
  int n_;
  int width_ = 1;
  std::unique_ptr<StageWorkspace> scratch_;                  // batched: the shared workspace
  std::vector<std::unique_ptr<StageWorkspace>> workspaces_;  // per group, or per stage
};

}  // namespace updraft::sqp
