#pragma once
// RiccatiSqp<Nx, Nu>: the SQP optimal-control algorithm of seed paper 3 (Table 3-4) for a
// StageProblem (OP2, Table 3-2), with the exact Hessian of the Lagrangian:
//
//   Step 1  states from a forward simulation of the current controls (eq 114);
//   Step 2  one backward sweep: the co-states P_N = dl_N/dx, P_i = dl_i/dx + A_i' P_{i+1}
//           (eq 130), the Hessian blocks of the Lagrangian Q_i, M_i, R_i (second derivatives of
//           l_i + P_{i+1}' F_i), the reduced gradient g_i = dl_i/du + B_i' P_{i+1} = dJ/du_i, the
//           active set of eq 124; then the Riccati recursion (eqs 138-140, riccati.hpp) with the
//           modified Hessian of eq 123 and the documented PD modification (R_i + mu I);
//   Step 3  the Newton control step du by the forward sweep (eqs 138, 132);
//   Step 4  u <- [u + alpha du]_# (eq 121: projection onto the control bounds) with the line
//           search of eq 141: alpha = beta^m, the first m = 0, 1, ... that reduces the cost
//           (at the cost's rounding level, see iterate(): the full step is accepted if its cost
//           is within that level).
//
// With feasible states the QP1 step is the exact Newton step of the reduced problem
// min_u J(u) (for an LQ problem it is the solution: tested). State inequalities live in the
// problem's cost as an interior-point boundary function returning +inf outside its domain, so
// the line search keeps every accepted iterate strictly feasible.
//
// Memory: every per-node workspace (and the worker thread of SqpOptions::threads = 2) is made in
// the constructor, but the worker's batch workspaces, which its own threads make (see
// adaptive_threads); set_initial_state(), iterate() and solve() do not allocate (tested).
// Thread safety: one RiccatiSqp per thread; the problem may be shared if nobody mutates it. Not
// copyable or movable (its worker refers to it). With threads = 2 the worker may still read the
// problem's dynamics after rollout() or iterate() return (see settle()).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include "updraft/core/stage_problem.hpp"
#include "updraft/sqp/riccati.hpp"
#include "updraft/sqp/sqp_options.hpp"
#include "updraft/sqp/stage_linearization.hpp"
#include "updraft/sqp/thread_support.hpp"
#include "updraft/sqp/worker_probe.hpp"

namespace updraft::sqp {

template <int Nx, int Nu>
class RiccatiSqp {
 public:
  using Problem = StageProblem<Nx, Nu>;
  using VectorX = typename Problem::VectorX;
  using VectorU = typename Problem::VectorU;
  using MatrixXX = typename Problem::MatrixXX;
  using MatrixXU = typename Problem::MatrixXU;
  using MatrixUX = typename Problem::MatrixUX;
  using MatrixUU = typename Problem::MatrixUU;
  using Mask = Eigen::Matrix<bool, Nu, 1>;

  RiccatiSqp(const Problem& problem, SqpOptions options)
      : problem_(&problem),
        options_(options),
        riccati_(options.min_curvature),
        linearization_(problem, problem.horizon(), options.threads == 2) {
    options_.validate();
    n_ = problem.horizon();
    if (n_ < 1) throw std::invalid_argument("RiccatiSqp: horizon must be >= 1");
    u_.assign(n_, VectorU::Zero());
    u_trial_.assign(n_, VectorU::Zero());
    x_.assign(n_ + 1, VectorX::Zero());
    x_trial_.assign(n_ + 1, VectorX::Zero());
    p_.assign(n_ + 1, VectorX::Zero());
    du_.assign(n_, VectorU::Zero());
    dx_.assign(n_ + 1, VectorX::Zero());
    g_.assign(n_, VectorU::Zero());
    active_.assign(n_, Mask::Constant(false));
    lq_.assign(n_, LqStage<Nx, Nu>());
    if (options_.threads == 2) {
      if (linearization_.ready()) {
        // A block is one batch of stages, or kBlock stages.
        groups_per_block_ = linearization_.batched() ? 1 : kBlock;
        num_blocks_ = (linearization_.num_groups() + groups_per_block_ - 1) / groups_per_block_;
        block_gradient_norm_.assign(num_blocks_, 0.0);
        block_active_count_.assign(num_blocks_, 0);
        block_reused_count_.assign(num_blocks_, 0);
        hessian_generation_ = std::make_unique<std::atomic<std::uint32_t>[]>(num_blocks_);
        for (int k = 0; k < num_blocks_; ++k) hessian_generation_[k].store(0);
        forward_state_ = std::make_unique<std::atomic<std::uint64_t>[]>(n_);
        for (int i = 0; i < n_; ++i) forward_state_[i].store(0);
        claim_.store(static_cast<std::uint64_t>(num_blocks_), std::memory_order_release);  // none
        worker_enabled_ = !options_.adaptive_threads;  // adaptive: on from the first probe
        park_.store(options_.adaptive_threads, std::memory_order_relaxed);
        start_threads();
      }
    }
  }
  ~RiccatiSqp() {
    stop_maker();
    if (worker_.joinable()) {
      settle();
      stop_.store(true, std::memory_order_release);
      claim_.fetch_add(std::uint64_t{1} << 32, std::memory_order_acq_rel);
      wake_worker();
      worker_.join();
    }
  }
  RiccatiSqp(const RiccatiSqp&) = delete;
  RiccatiSqp& operator=(const RiccatiSqp&) = delete;

  // True when the two-phase Hessian runs in a worker thread (threads = 2 and the problem has it)
  // and, with SqpOptions::adaptive_threads, the worker is in use for the current iterations.
  bool parallel() const { return worker_.joinable() && worker_enabled_; }
  // Whether the worker's workspaces are made (false without a worker; see start_threads()).
  bool worker_ready() const { return worker_state_.load(std::memory_order_acquire) == kReady; }
  // How often adaptive_threads switched the worker on or off (0 without a worker).
  int worker_switches() const { return worker_switches_; }

  const SqpOptions& options() const { return options_; }
  int horizon() const { return n_; }
  const Problem& problem() const { return *problem_; }

  // The controls (edit freely between solves; they are projected onto the bounds by rollout()).
  std::vector<VectorU>& controls() {
    settle();
    x_version_ = next_version();  // the stored states no longer belong to the controls
    return u_;
  }
  const std::vector<VectorU>& controls() const { return u_; }
  // States of the last rollout (x_0 .. x_N).
  const std::vector<VectorX>& states() const { return x_; }
  double cost() const { return cost_; }

  // Shifts the plan one step (Figure 3-2): u_i <- u_{i+1}, the last control repeated.
  void shift_controls() {
    settle();
    x_version_ = next_version();
    for (int i = 0; i + 1 < n_; ++i) u_[i] = u_[i + 1];
  }

  // With threads = 2 the worker, otherwise idle while this thread simulates (rollout() and the
  // line search), computes the dynamics' forward sweep of each stage whose state is ready, for
  // the Newton step that follows (it is used only if that step's states are the simulated ones).
  // After rollout() or iterate() it may still be doing so; settle() waits until it has stopped
  // reading the problem and the plan. Every method that changes the plan calls it; call it
  // before changing the problem's dynamics between iterations.
  void settle() {
    if (!parallel() || rollout_progress_.load(std::memory_order_relaxed) == 0) return;
    rollout_progress_.store(0, std::memory_order_seq_cst);
    while (speculating_.load(std::memory_order_seq_cst)) cpu_relax();
  }

  // For tests and benchmarks: waits (sleeping in 100 us steps) until the worker has computed
  // every stage of the last simulation's published states, so that the next Newton step reuses
  // them all whatever the scheduling. Returns false if that takes longer than `timeout`, or if
  // there is no worker or no simulation to follow (none yet, or cancelled by settle()).
  bool wait_for_speculation(std::chrono::milliseconds timeout) const {
    if (!parallel()) return false;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const std::uint64_t p = rollout_progress_.load(std::memory_order_acquire);
      const std::uint32_t version = static_cast<std::uint32_t>(p >> 32);
      const int ready = static_cast<int>(p & kLowMask);
      if (version == 0 || ready < 1) return false;
      if (forward_state_[ready - 1].load(std::memory_order_acquire) == forward_done(version)) {
        return true;
      }
      if (std::chrono::steady_clock::now() > deadline) return false;
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  }

  // Projects the controls onto the bounds, simulates from the problem's initial state and stores
  // states and cost (+inf if outside the barrier domain). Returns the cost.
  double rollout() {
    settle();
    for (int i = 0; i < n_; ++i) project(u_[i]);
    const std::uint32_t version = begin_simulation(u_, x_);
    cost_ = simulate(u_, x_, version, cost_magnitude_);
    x_version_ = version;
    return cost_;
  }

  // Re-evaluates cost() on the stored controls and states, without simulating: for a change of
  // the problem's cost parameters that leaves its dynamics unchanged (the controller's barrier
  // weight). The states are complete only after a rollout() with a finite cost; otherwise this
  // simulates (rollout()).
  double evaluate_cost() {
    if (!std::isfinite(cost_)) return rollout();
    const Problem& pr = *problem_;
    double c = 0.0, magnitude = 0.0;
    for (int i = 0; i < n_ && std::isfinite(c); ++i) {
      const double l = pr.stage_cost(i, x_[i], u_[i]);
      c += l;
      magnitude += std::abs(l);
    }
    if (std::isfinite(c)) {
      const double l = pr.terminal_cost(x_[n_]);
      c += l;
      magnitude += std::abs(l);
    }
    cost_ = std::isfinite(c) ? c : std::numeric_limits<double>::infinity();
    cost_magnitude_ = magnitude;
    return cost_;
  }

  // Computes the Newton step at the current controls (after rollout()): co-states, Lagrangian
  // Hessian, active set and Riccati recursion; fills du(), dx(), lq_stages(). Returns false on
  // non-finite data.
  bool compute_newton_step() {
    const Problem& pr = *problem_;
    settle();
    newton_version_ = x_version_;
    terminal_.qx.setZero();
    pr.terminal_cost_derivatives(x_[n_], terminal_.qx, terminal_.q);
    p_[n_] = terminal_.qx;
    active_count_ = 0;
    reused_count_ = 0;
    double gnorm = 0.0;
    // The first Riccati sweep (with the mu regularized_backward would start from) runs stage by
    // stage behind the co-state sweep; only if it meets an indefinite stage are further sweeps
    // run afterwards. The arithmetic is regularized_backward's, to the last bit.
    const double mu0 = mu_ / options_.regularization_factor;
    first_mu_ = mu0 >= options_.regularization_min ? mu0 : 0.0;
    riccati_.begin(terminal_);
    bool first_sweep_ok = true;
    if (parallel()) {
      first_sweep_ok = run_blocks_in_parallel();
      for (int k = 0; k < num_blocks_; ++k) {
        gnorm = std::max(gnorm, block_gradient_norm_[k]);
        active_count_ += block_active_count_[k];
        reused_count_ += block_reused_count_[k];
      }
    } else if (linearization_.batched()) {
      for (int g = 0; g < linearization_.num_groups(); ++g) {
        const int hi = linearization_.group_first(g), lo = linearization_.group_last(g);
        const int reused = forward_group(g, true);
        reused_count_ += reused;
        for (int i = hi; i >= lo; --i) costate_stage(i, gnorm, active_count_);
        linearization_.add_hessians(g, p_.data(), lq_.data(), reused == 0);
        for (int i = hi; i >= lo && first_sweep_ok; --i) first_sweep_ok = riccati_stage(i);
      }
    } else {
      for (int i = n_ - 1; i >= 0; --i) {
        backward_stage(i, gnorm, active_count_);
        if (first_sweep_ok) first_sweep_ok = riccati_stage(i);
      }
    }
    if (first_sweep_ok) {
      mu_ = first_mu_;
      sweeps_ = 1;
    } else {
      const double next = first_mu_ <= 0.0 ? options_.regularization_min
                                           : first_mu_ * options_.regularization_factor;
      int more = 0;
      mu_ = riccati_.regularized_backward(
          lq_, terminal_, active_, g_, next, options_.regularization_min,
          options_.regularization_factor, options_.max_regularization_sweeps - 1, &more);
      sweeps_ = 1 + more;
    }
    if (mu_ < 0.0) {
      mu_ = 0.0;
      return false;
    }
    RiccatiRecursion<Nx, Nu>::forward(lq_, du_, dx_);
    gradient_norm_ = gnorm;
    step_norm_ = 0.0;
    predicted_decrease_ = 0.0;
    for (int i = 0; i < n_; ++i) {
      step_norm_ = std::max(step_norm_, du_[i].template lpNorm<Eigen::Infinity>());
      for (int j = 0; j < Nu; ++j) {
        if (!active_[i](j)) predicted_decrease_ -= g_[i](j) * du_[i](j);
      }
    }
    return std::isfinite(step_norm_) && std::isfinite(gnorm);
  }

  // One iteration (Table 3-4). Requires a finite cost() (rollout() first). A trial is accepted if
  // its cost is below cost(); the full step (alpha = 1) also if the step's predicted decrease
  // -g'du over the free components and the trial's cost increase are both at most the rounding
  // level rounding_allowance * eps * sum_i |l_i| (SqpOptions::rounding_allowance).
  SqpStatus iterate(SqpResult& res) {
    // adaptive_threads: the probes start once the worker has made its workspaces.
    if (!worker_.joinable() || !options_.adaptive_threads || !worker_ready()) {
      return iterate_once(res);
    }
    const auto start = std::chrono::steady_clock::now();
    const SqpStatus s = iterate_once(res);
    set_worker_enabled(probe_.account(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()));
    return s;
  }

 private:
  SqpStatus iterate_once(SqpResult& res) {
    if (!compute_newton_step()) return SqpStatus::kNumericalFailure;
    res.projected_gradient_norm = gradient_norm_;
    res.step_norm = step_norm_;
    res.regularization = mu_;
    res.riccati_sweeps = sweeps_;
    res.active_bounds = active_count_;
    res.reused_forward_stages = reused_count_;
    if (gradient_norm_ <= options_.gradient_tolerance) {
      res.last_alpha = 0.0;
      return SqpStatus::kConverged;
    }
    const double rounding =
        options_.rounding_allowance * std::numeric_limits<double>::epsilon() * cost_magnitude_;
    const bool below_rounding = predicted_decrease_ <= rounding;
    double alpha = 1.0;
    for (int m = 0; m < options_.max_line_search_steps; ++m, alpha *= options_.line_search_beta) {
      settle();
      for (int i = 0; i < n_; ++i) {
        u_trial_[i] = u_[i] + alpha * du_[i];
        project(u_trial_[i]);
      }
      const std::uint32_t version = begin_simulation(u_trial_, x_trial_);
      double magnitude = 0.0;
      const double c = simulate(u_trial_, x_trial_, version, magnitude);
      ++res.cost_evaluations;
      if (c < cost_ || (m == 0 && below_rounding && c <= cost_ + rounding)) {
        u_.swap(u_trial_);  // swaps the buffers: the worker's pointers stay valid
        x_.swap(x_trial_);
        x_version_ = version;
        cost_ = c;
        cost_magnitude_ = magnitude;
        res.last_alpha = alpha;
        return SqpStatus::kMaxIterations;
      }
    }
    res.last_alpha = 0.0;
    return SqpStatus::kNoDescent;
  }
  void set_worker_enabled(bool on) {
    if (on == worker_enabled_) return;
    settle();  // the worker stops reading the plan before this thread works without it
    worker_enabled_ = on;
    // Off, the worker sleeps at once (its core is then free: for this thread, if the scheduler
    // had put it beside another job); on, it is woken now, to be spinning when work comes.
    park_.store(!on, std::memory_order_relaxed);
    if (on) wake_worker();
    ++worker_switches_;
  }

 public:
  // rollout() and up to max_iterations iterations.
  SqpResult solve() { return solve(options_.max_iterations); }
  SqpResult solve(int iterations) {
    SqpResult res;
    res.initial_cost = rollout();
    res.cost = cost_;
    if (!std::isfinite(cost_)) {
      res.status = SqpStatus::kInfeasibleStart;
      return res;
    }
    res.status = SqpStatus::kMaxIterations;
    for (int k = 0; k < iterations; ++k) {
      const SqpStatus s = iterate(res);
      ++res.iterations;
      res.cost = cost_;
      if (s != SqpStatus::kMaxIterations) {
        res.status = s;
        break;
      }
    }
    settle();
    return res;
  }

  // The last Newton step and the QP data it solved: each stage's linearization and Lagrangian
  // Hessian blocks with the recursion's outputs (solved_qp_stage() applies the eq-123 and PD
  // modifications; to_lq_problem_data() does so).
  const std::vector<VectorU>& du() const { return du_; }
  const std::vector<VectorX>& dx() const { return dx_; }
  const std::vector<LqStage<Nx, Nu>>& lq_stages() const { return lq_; }
  const LqTerminal<Nx, Nu>& lq_terminal() const { return terminal_; }
  const std::vector<VectorU>& reduced_gradient() const { return g_; }
  const std::vector<VectorX>& costates() const { return p_; }
  const std::vector<Mask>& active_set() const { return active_; }

 private:
  void project(VectorU& u) const {
    u = u.cwiseMax(problem_->control_lower()).cwiseMin(problem_->control_upper());
  }
  std::uint32_t next_version() {
    if (++version_counter_ == 0) ++version_counter_;  // 0 means "no simulation"
    return version_counter_;
  }
  // A new version for a simulation of (u, x); with the worker, points it at the buffers (the
  // worker reads them only after simulate() publishes the version).
  std::uint32_t begin_simulation(const std::vector<VectorU>& u, const std::vector<VectorX>& x) {
    if (parallel()) {
      speculation_x_ = x.data();
      speculation_u_ = u.data();
    }
    return next_version();
  }
  // With the worker, publishes (version << 32 | stages whose state is ready) as it goes.
  // magnitude receives sum_i |l_i| (stage and terminal costs; up to a non-finite one).
  double simulate(const std::vector<VectorU>& u, std::vector<VectorX>& x, std::uint32_t version,
                  double& magnitude) {
    const Problem& pr = *problem_;
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const bool publish = parallel();
    const std::uint64_t tag = static_cast<std::uint64_t>(version) << 32;
    x[0] = pr.initial_state();
    if (publish) {
      rollout_progress_.store(tag | 1, std::memory_order_release);
      wake_worker();
    }
    double c = 0.0;
    magnitude = 0.0;
    for (int i = 0; i < n_; ++i) {
      const double l = pr.stage_cost(i, x[i], u[i]);
      c += l;
      magnitude += std::abs(l);
      if (!std::isfinite(c)) break;
      pr.dynamics(i, x[i], u[i], x[i + 1]);
      if (publish && i + 2 <= n_) {
        rollout_progress_.store(tag | static_cast<std::uint64_t>(i + 2), std::memory_order_release);
      }
    }
    // The stores above wake no one: a worker that stopped spinning while this thread was slow
    // (preempted) would sleep through the rest of the simulation and the Newton step.
    if (publish) wake_worker();
    if (!std::isfinite(c)) return kInf;
    const double l = pr.terminal_cost(x[n_]);
    c += l;
    magnitude += std::abs(l);
    return std::isfinite(c) ? c : kInf;
  }

  // Stage i of the backward sweep: the Lagrangian's Hessian blocks and the co-state with
  // lambda = p_{i+1}, the reduced gradient, the active set of eq 124; folds the free
  // components' |g| into gnorm and counts the active ones.
  void backward_stage(int i, double& gnorm, int& active_count) {
    const Problem& pr = *problem_;
    VectorX lx, xn;
    MatrixXX lxx, hxx;
    VectorU lu;
    MatrixUX lux, hux;
    MatrixUU luu, huu;
    LqStage<Nx, Nu>& st = lq_[i];
    pr.dynamics_hessian(i, x_[i], u_[i], p_[i + 1], xn, st.a, st.b, hxx, hux, huu);
    pr.stage_cost_derivatives(i, x_[i], u_[i], lx, lu, lxx, lux, luu);
    st.q = lxx + hxx;
    st.m = lux + hux;
    st.r = luu + huu;
    st.qx = lx;
    st.qu = lu;
    costate_stage(i, gnorm, active_count);
  }
  // The same in three parts, for the two-thread sweep and the batched one. forward_group: the
  // lambda-free part of a group of stages (the dynamics' forward sweep into its workspace, A, B
  // and the stage costs' derivatives). The dynamics part is skipped when the worker computed it
  // during the simulation of these states (then it is marked used, so that a repeated Newton
  // step recomputes it). `scratch`: a part computed here goes into the linearization's scratch
  // workspace (the one-thread sweep). Returns the number of stages whose dynamics part was the
  // worker's.
  int forward_group(int g, bool scratch = false) {
    const Problem& pr = *problem_;
    const int hi = linearization_.group_first(g), lo = linearization_.group_last(g);
    const bool reused = forward_state_ && forward_state_[lo].load(std::memory_order_relaxed) ==
                                              forward_done(newton_version_);
    if (reused) {
      for (int i = lo; i <= hi; ++i) forward_state_[i].store(0, std::memory_order_relaxed);
    } else {
      linearization_.forward(g, x_.data(), u_.data(), lq_.data(), scratch);
    }
    for (int i = hi; i >= lo; --i) {
      LqStage<Nx, Nu>& st = lq_[i];
      pr.stage_cost_derivatives(i, x_[i], u_[i], st.qx, st.qu, st.q, st.m, st.r);
    }
    return reused ? hi - lo + 1 : 0;
  }
  static std::uint64_t forward_done(std::uint32_t version) {
    return 2 * static_cast<std::uint64_t>(version) + 1;
  }
  // Worker: the next stage of the published simulation, if its state is ready. The speculating_
  // flag and settle() form a Dekker handshake (both sequentially consistent): either settle()
  // sees the flag and waits, or the worker sees the cancelled version and computes nothing.
  bool speculation_pending() const {
    const std::uint64_t p = rollout_progress_.load(std::memory_order_relaxed);
    const std::uint32_t version = static_cast<std::uint32_t>(p >> 32);
    return version != 0 && (version != speculation_version_ ||
                            next_group_ready(speculation_next_, static_cast<int>(p & kLowMask)));
  }
  // Whether the group starting at stage `next` (< n) has its states among the `ready` first.
  bool next_group_ready(int next, int ready) const {
    return next < n_ && linearization_.group_first(linearization_.group_of(next)) < ready;
  }
  bool speculate_once() {
    const std::uint64_t p = rollout_progress_.load(std::memory_order_acquire);
    const std::uint32_t version = static_cast<std::uint32_t>(p >> 32);
    if (version == 0) return false;
    if (version != speculation_version_) {
      speculation_version_ = version;
      speculation_next_ = 0;
    }
    if (!next_group_ready(speculation_next_, static_cast<int>(p & kLowMask))) return false;
    const int g = linearization_.group_of(speculation_next_);
    const int hi = linearization_.group_first(g), lo = linearization_.group_last(g);
    speculating_.store(true, std::memory_order_seq_cst);
    if ((rollout_progress_.load(std::memory_order_seq_cst) >> 32) == version) {
      for (int i = lo; i <= hi; ++i) forward_state_[i].store(0, std::memory_order_relaxed);
      linearization_.forward(g, speculation_x_, speculation_u_, lq_.data());
      for (int i = lo; i <= hi; ++i) {
        forward_state_[i].store(forward_done(version), std::memory_order_relaxed);
      }
    }
    speculation_next_ = hi + 1;
    speculating_.store(false, std::memory_order_seq_cst);
    return true;
  }
  // The co-state p_i, the reduced gradient and the active set from stage i's A, B, qx, qu and
  // p_{i+1}.
  void costate_stage(int i, double& gnorm, int& active_count) {
    const LqStage<Nx, Nu>& st = lq_[i];
    g_[i] = st.qu;
    g_[i].noalias() += st.b.transpose() * p_[i + 1];
    p_[i] = st.qx;
    p_[i].noalias() += st.a.transpose() * p_[i + 1];
    const VectorU& lo = problem_->control_lower();
    const VectorU& hi = problem_->control_upper();
    const double eps = options_.bound_tolerance;
    Mask act = Mask::Constant(false);
    for (int j = 0; j < Nu; ++j) {
      const double uj = u_[i](j), gj = g_[i](j);
      act(j) = (uj >= hi(j) - eps && gj < 0.0) || (uj <= lo(j) + eps && gj > 0.0);
      if (act(j)) {
        ++active_count;
      } else {
        gnorm = std::max(gnorm, std::abs(gj));
      }
    }
    active_[i] = act;
  }
  // Stage i of the first Riccati sweep (regularized_backward's first, with first_mu_): false if
  // the stage is indefinite.
  bool riccati_stage(int i) { return riccati_.backward(lq_[i], active_[i], g_[i], first_mu_); }

  // The backward sweep on two threads. The stages form blocks from the end: one batch of the
  // linearization's (StageLinearization), or kBlock stages when the problem does not batch (block
  // k: stages n-1-k*kBlock down to ...). A thread claims the next block and runs the lambda-free
  // part of its stages; waits until the blocks before it are swept (p at the block's end is then
  // known); sweeps the block's co-states (cheap: two matrix-vector products a stage), which lets
  // the other thread sweep the next block; then contracts the block's Hessians (the costly
  // part, so the two threads do it side by side) and claims again. So each block's data stay in
  // the cache of the thread that claimed it. Whichever thread finds the next block's Hessians
  // ready runs the first Riccati sweep over it (one thread at a time: riccati_busy_). If the
  // worker is late the main thread simply does everything. claim_ packs (generation << 32 |
  // next block), swept_ and riccati_done_ (generation << 32 | blocks done), and
  // hessian_generation_[k] is the generation whose Hessians block k holds; x_, u_ are only read
  // meanwhile, and every stage is computed exactly as in the single-threaded sweep.
  static constexpr int kBlock = 10;
  static constexpr std::uint64_t kLowMask = 0xffffffffu;
  // Block k holds groups block_first_group(k) .. block_last_group(k) (of the linearization),
  // stages block_first_stage(k) down to block_last_stage(k).
  int block_first_group(int k) const { return k * groups_per_block_; }
  int block_last_group(int k) const {
    return std::min(linearization_.num_groups(), (k + 1) * groups_per_block_) - 1;
  }
  int block_first_stage(int k) const { return linearization_.group_first(block_first_group(k)); }
  int block_last_stage(int k) const { return linearization_.group_last(block_last_group(k)); }
  // Until swept_ == value, advancing the Riccati sweep meanwhile.
  void wait_until_swept(std::uint64_t value) {
    for (int spins = 0; swept_.load(std::memory_order_acquire) != value; ++spins) {
      advance_riccati(value >> 32);
      pause_or_yield(spins);
    }
  }
  // Runs the first Riccati sweep over every block whose Hessians are ready, unless another thread
  // is doing so. After an indefinite stage it marks every block done and sets riccati_failed_.
  void advance_riccati(std::uint64_t gen) {
    const std::uint64_t all = (gen << 32) | static_cast<std::uint64_t>(num_blocks_);
    {  // Read-only checks first: a waiting thread calls this in its spin loop.
      const std::uint64_t d = riccati_done_.load(std::memory_order_relaxed);
      if ((d >> 32) != gen || d == all || riccati_busy_.load(std::memory_order_relaxed)) return;
      if (hessian_generation_[d & kLowMask].load(std::memory_order_relaxed) !=
          static_cast<std::uint32_t>(gen)) {
        return;
      }
    }
    if (riccati_busy_.exchange(true, std::memory_order_acquire)) return;
    std::uint64_t d = riccati_done_.load(std::memory_order_relaxed);
    while ((d >> 32) == gen && d != all) {
      const int k = static_cast<int>(d & kLowMask);
      if (hessian_generation_[k].load(std::memory_order_acquire) !=
          static_cast<std::uint32_t>(gen)) {
        break;
      }
      const int hi = block_first_stage(k), lo = block_last_stage(k);
      bool ok = true;
      for (int i = hi; i >= lo && ok; --i) ok = riccati_stage(i);
      if (ok) {
        ++d;
      } else {
        riccati_failed_.store(true, std::memory_order_relaxed);
        d = all;
      }
      riccati_done_.store(d, std::memory_order_release);
    }
    riccati_busy_.store(false, std::memory_order_release);
  }
  // Until the generation's first Riccati sweep is done or failed (or a later generation began).
  void finish_riccati(std::uint64_t gen) {
    const std::uint64_t all = (gen << 32) | static_cast<std::uint64_t>(num_blocks_);
    for (int spins = 0; riccati_done_.load(std::memory_order_acquire) != all; ++spins) {
      advance_riccati(gen);
      if (riccati_done_.load(std::memory_order_acquire) == all) break;
      if ((claim_.load(std::memory_order_acquire) >> 32) != gen) break;
      pause_or_yield(spins);
    }
  }
  // Claims and runs blocks of the generation in v's high bits until none is left.
  void run_blocks(std::uint64_t v) {
    const std::uint64_t gen = v >> 32;
    while (static_cast<int>(v & kLowMask) < num_blocks_ && (v >> 32) == gen) {
      if (!claim_.compare_exchange_weak(v, v + 1, std::memory_order_acq_rel,
                                        std::memory_order_acquire)) {
        continue;
      }
      const int k = static_cast<int>(v & kLowMask);
      const int hi = block_first_stage(k), lo = block_last_stage(k);
      int reused = 0;
      for (int g = block_first_group(k); g <= block_last_group(k); ++g) reused += forward_group(g);
      block_reused_count_[k] = reused;
      const std::uint64_t ready = (gen << 32) | static_cast<std::uint64_t>(k);
      wait_until_swept(ready);
      double gnorm = 0.0;
      int active = 0;
      for (int i = hi; i >= lo; --i) costate_stage(i, gnorm, active);
      block_gradient_norm_[k] = gnorm;
      block_active_count_[k] = active;
      swept_.store(ready + 1, std::memory_order_release);
      for (int g = block_first_group(k); g <= block_last_group(k); ++g) {
        linearization_.add_hessians(g, p_.data(), lq_.data());
      }
      hessian_generation_[k].store(static_cast<std::uint32_t>(gen), std::memory_order_release);
      advance_riccati(gen);
      v = claim_.load(std::memory_order_acquire);
    }
  }
  // Returns whether the first Riccati sweep met no indefinite stage (every block's co-states and
  // Hessians are complete either way).
  bool run_blocks_in_parallel() {
    ++generation_;
    const std::uint64_t gen = generation_;
    const std::uint64_t start = gen << 32;
    swept_.store(start, std::memory_order_release);
    riccati_failed_.store(false, std::memory_order_relaxed);
    riccati_done_.store(start, std::memory_order_relaxed);
    claim_.store(start, std::memory_order_release);
    wake_worker();
    run_blocks(start);
    finish_riccati(gen);
    if (!riccati_failed_.load(std::memory_order_acquire)) return true;
    wait_until_swept(start | static_cast<std::uint64_t>(num_blocks_));
    for (int k = 0; k < num_blocks_; ++k) {
      for (int spins = 0; hessian_generation_[k].load(std::memory_order_acquire) !=
                          static_cast<std::uint32_t>(gen);
           ++spins) {
        pause_or_yield(spins);
      }
    }
    return false;
  }
  // With nothing to do the worker spins for up to kWorkerSpin (a rollout and a Riccati sweep
  // take less), so that it is running when the next blocks or simulation appear, then sleeps
  // until wake_worker(). The publishers store claim_ or rollout_progress_ before bumping wake_,
  // and the worker reads wake_ before looking at them, so no wake-up is lost.
  static constexpr std::chrono::microseconds kWorkerSpin{1000};
  void wake_worker() {
    wake_.fetch_add(1, std::memory_order_release);
    wake_.notify_one();
  }
  // The worker and (adaptive_threads) the maker of its workspaces, off this thread's core in the
  // idle class: their page faults (milliseconds on a virtual machine) take only time no other
  // thread wants; where another job holds the other core they wait, and so do the probes. Always
  // on, waits for them.
  void start_threads() {
    try {
      if (options_.adaptive_threads) {
        maker_ = std::thread([this, cpu = current_cpu()] {
          make_this_thread_background(cpu);
          make_workspaces();
        });
      }
      worker_ = std::thread([this] { worker_loop(); });
    } catch (...) {
      stop_maker();
      throw;
    }
    if (options_.adaptive_threads) return;
    for (int spins = 0; worker_state_.load(std::memory_order_acquire) == kStarting; ++spins) {
      pause_or_yield(spins);
    }
    if (worker_ready()) return;
    worker_.join();
    throw std::runtime_error("RiccatiSqp: the worker thread could not make its workspaces");
  }
  void stop_maker() {
    if (!maker_.joinable()) return;
    cancel_making_.store(true, std::memory_order_relaxed);
    let_run_anywhere(maker_);  // it may take this thread's core while this one waits
    maker_.join();
  }
  // The groups' workspaces, then worker_state_; if that fails (or the solver is destroyed first)
  // the worker is never used (adaptive_threads) or the constructor throws.
  void make_workspaces() {
    bool made = false;
    try {
      made = linearization_.make_group_workspaces(&cancel_making_);
    } catch (...) {  // made stays false
    }
    worker_state_.store(made ? kReady : kFailed, std::memory_order_release);
  }
  void worker_loop() {
    if (!options_.adaptive_threads) make_workspaces();  // always on: here (start_threads waits)
    if (worker_state_.load(std::memory_order_acquire) == kFailed) return;
    while (!stop_.load(std::memory_order_acquire)) {
      const std::uint32_t w = wake_.load(std::memory_order_acquire);
      const std::uint64_t v = claim_.load(std::memory_order_acquire);
      if (static_cast<int>(v & kLowMask) < num_blocks_) {
        run_blocks(v);
        finish_riccati(v >> 32);
        continue;
      }
      if (speculate_once()) continue;
      const auto spin_end = std::chrono::steady_clock::now() + kWorkerSpin;
      bool changed = false;
      for (int k = 1; !changed; ++k) {
        cpu_relax();
        changed = claim_.load(std::memory_order_acquire) != v || speculation_pending();
        if (k % 256 == 0 && std::chrono::steady_clock::now() > spin_end) break;
        if (park_.load(std::memory_order_relaxed)) break;
      }
      if (!changed) wake_.wait(w, std::memory_order_acquire);
    }
  }

  const Problem* problem_;
  SqpOptions options_;
  // adaptive_threads: whether parallel() uses the worker now, and the probe that decides it.
  bool worker_enabled_ = true;
  int worker_switches_ = 0;
  WorkerProbe probe_;
  RiccatiRecursion<Nx, Nu> riccati_;
  int n_ = 0;
  std::vector<VectorU> u_, u_trial_, du_, g_;
  std::vector<VectorX> x_, x_trial_, p_, dx_;
  std::vector<Mask> active_;
  std::vector<LqStage<Nx, Nu>> lq_;
  LqTerminal<Nx, Nu> terminal_;
  double cost_ = std::numeric_limits<double>::infinity();
  double cost_magnitude_ = 0.0;      // sum_i |l_i| of the current plan (its cost's scale)
  double predicted_decrease_ = 0.0;  // -g'du over the free components of the last Newton step
  double gradient_norm_ = 0.0, step_norm_ = 0.0;
  int active_count_ = 0, sweeps_ = 0;
  double mu_ = 0.0;
  StageLinearization<Nx, Nu> linearization_;
  int groups_per_block_ = kBlock;
  int num_blocks_ = 0;
  std::vector<double> block_gradient_norm_;
  std::vector<int> block_active_count_;
  std::uint32_t generation_ = 0;
  // The shared counters on separate cache lines (a spinning thread reads them all the time).
  alignas(64) std::atomic<std::uint64_t> claim_{0};
  alignas(64) std::atomic<std::uint64_t> swept_{0};
  alignas(64) std::atomic<std::uint64_t> riccati_done_{0};
  alignas(64) std::atomic<bool> riccati_busy_{false};
  std::atomic<bool> riccati_failed_{false};
  std::unique_ptr<std::atomic<std::uint32_t>[]> hessian_generation_;
  // Speculative forward stages. Main thread only: the versions of simulations and of x_ (the
  // states the next Newton step linearizes about). Written before claim_ is published:
  // newton_version_. Written before a version is published: the simulated buffers. Per stage:
  // forward_done(v) when its dynamics part holds the worker's result for simulation v.
  // Worker only: the simulation it follows and its next stage.
  std::uint32_t version_counter_ = 0, x_version_ = 0, newton_version_ = 0;
  const VectorX* speculation_x_ = nullptr;
  const VectorU* speculation_u_ = nullptr;
  std::unique_ptr<std::atomic<std::uint64_t>[]> forward_state_;
  std::uint32_t speculation_version_ = 0;
  int speculation_next_ = 0;
  alignas(64) std::atomic<std::uint64_t> rollout_progress_{0};  // version << 32 | ready; 0: none
  alignas(64) std::atomic<bool> speculating_{false};
  alignas(64) std::atomic<std::uint32_t> wake_{0};
  std::vector<int> block_reused_count_;
  int reused_count_ = 0;
  double first_mu_ = 0.0;
  std::atomic<bool> stop_{false};
  static constexpr int kStarting = 0, kReady = 1, kFailed = 2;
  std::atomic<int> worker_state_{kStarting};  // whether the groups' workspaces are made
  std::atomic<bool> cancel_making_{false};    // the destructor stops make_workspaces()
  std::atomic<bool> park_{false};  // adaptive_threads: the worker is off (set_worker_enabled)
  std::thread maker_;              // adaptive_threads: makes the worker's workspaces, then ends
  std::thread worker_;             // last: started after every other member exists
};

}  // namespace updraft::sqp
