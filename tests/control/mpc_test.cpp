// The receding-horizon controller in closed loop (short runs: the whole program stays fast), the
// plant settings of `updraft mpc --set`, and "no heap allocation inside the iteration loop".

#include "updraft/control/mpc.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <numbers>
#include <thread>
#include <variant>

#include "control/allocation_count.hpp"
#include "updraft/problems/receding_horizon.hpp"

namespace updraft::control {
using namespace updraft::sqp;
namespace {

std::atomic<bool>& g_counting = testing::counting();
std::atomic<long>& g_allocations = testing::allocations();

#ifdef UPDRAFT_COUNT_ALLOCATIONS
constexpr bool kCountsAllocations = true;
#define UPDRAFT_NEEDS_ALLOCATION_COUNT() (void)0
#else
constexpr bool kCountsAllocations = false;
#define UPDRAFT_NEEDS_ALLOCATION_COUNT() \
  GTEST_SKIP() << "allocation counting needs glibc without AddressSanitizer"
#endif

TEST(RiccatiSqp, IterationsAndControllerUpdatesDoNotAllocate) {
  UPDRAFT_NEEDS_ALLOCATION_COUNT();
  const Scenario s = load_scenario("M1");
  auto pr = make_soaring_problem(s);
  // The previous control of z_0 equal to the plan's: inside the rate bounds.
  pr->set_initial_state(s.receding_horizon.start_state.head<6>(), GliderControl2(0.2, 1.1));
  RiccatiSqp<8, 2> sqp(*pr, SqpOptions{});
  for (auto& u : sqp.controls()) u << 0.2, 1.1;
  g_allocations = 0;
  g_counting = true;
  sqp.rollout();
  SqpResult r;
  for (int k = 0; k < 3; ++k) sqp.iterate(r);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);

  RecedingHorizonController ctrl(make_soaring_problem(s), GliderControl2(0.01, 1.2), MpcOptions{});
  GliderState6 x = s.receding_horizon.start_state.head<6>();
  GliderControl2 u = ctrl.first_control();
  MpcUpdateInfo info;
  u = ctrl.update(x, u, info);  // warm-up
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 3; ++k) u = ctrl.update(x, u, info);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
}

// M1's horizon problem with two solvers on it: `one` (threads = 1) and `two` (threads = 2, the
// worker always in use: these tests examine it).
class OneAndTwoThreads : public ::testing::Test {
 protected:
  static SqpOptions with_threads(int threads, bool adaptive = false) {
    SqpOptions o;
    o.threads = threads;
    o.adaptive_threads = adaptive;
    return o;
  }
  // z_0's previous control, so that the tests' plans start inside the rate bounds.
  void set_previous_control(const GliderControl2& u) {
    problem_->set_initial_state(problem_->initial_state().head<6>(), u);
  }
  // Both solvers on the plan bank 0.3 sin(0.05 i), CL 1 from wings level, simulated; its first
  // iterations are indefinite.
  void start_on_the_sine_plan(RiccatiSqp<8, 2>& a, RiccatiSqp<8, 2>& b) {
    set_previous_control(GliderControl2(0.0, 1.0));
    for (int i = 0; i < a.horizon(); ++i) {
      a.controls()[i] << 0.3 * std::sin(0.05 * i), 1.0;
      b.controls()[i] = a.controls()[i];
    }
    a.rollout();
    b.rollout();
  }
  std::unique_ptr<SoaringStageProblem> problem_ = make_soaring_problem(load_scenario("M1"));
  RiccatiSqp<8, 2> one_{*problem_, with_threads(1)};
  RiccatiSqp<8, 2> two_{*problem_, with_threads(2)};
};

// adaptive_threads: once the worker's workspaces are made, WorkerProbe::kIterations iterations
// without it, then the first probe: a window without it, one with it (a switch whatever the
// timings), then the faster mode; the iterates are the single-threaded ones to the last bit through
// every switch.
TEST_F(OneAndTwoThreads, AdaptiveThreadsSwitchTheWorkerWithoutChangingTheIterates) {
  RiccatiSqp<8, 2>& a = one_;
  RiccatiSqp<8, 2> b(*problem_, with_threads(2, true));
  EXPECT_FALSE(b.parallel());  // until the probe's with-window
  // The workspaces are made at idle priority: sleeping leaves them a core.
  for (int k = 0; k < 10000 && !b.worker_ready(); ++k) {
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  ASSERT_TRUE(b.worker_ready());
  start_on_the_sine_plan(a, b);
  SqpResult ra, rb;
  constexpr int kWindow = sqp::WorkerProbe::kIterations;
  for (int k = 0; k < 3 * kWindow; ++k) {
    const SqpStatus sa = a.iterate(ra), sb = b.iterate(rb);
    ASSERT_EQ(sa, sb) << "iteration " << k;
    ASSERT_EQ(a.cost(), b.cost()) << "iteration " << k;
    if (k < kWindow + kWindow / 2 - 1) EXPECT_FALSE(b.parallel()) << "iteration " << k;
    if (k == kWindow + kWindow / 2 - 1) EXPECT_TRUE(b.parallel());  // the probe's with-window
    if (sa != SqpStatus::kMaxIterations) break;
  }
  EXPECT_GE(b.worker_switches(), 1);
  EXPECT_EQ(a.worker_switches(), 0);
  for (int i = 0; i < a.horizon(); ++i) EXPECT_EQ(a.controls()[i], b.controls()[i]) << i;
}

// threads = 2 (stage work shared with a worker, the first Riccati sweep pipelined behind the
// co-states) gives the single-threaded iterates to the last bit and allocates nothing inside the
// iterations either. This plan's first iterations are indefinite, so the further regularized
// sweeps after a failed first sweep are compared too.
TEST_F(OneAndTwoThreads, TwoThreadsGiveTheSameIteratesWithoutAllocating) {
  auto& pr = problem_;
  RiccatiSqp<8, 2>& a = one_;
  RiccatiSqp<8, 2>& b = two_;
  EXPECT_FALSE(a.parallel());
  ASSERT_TRUE(b.parallel());
  start_on_the_sine_plan(a, b);
  SqpResult ra, rb;
  int max_sweeps = 0;
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 5; ++k) {
    a.iterate(ra);
    b.iterate(rb);
    max_sweeps = std::max(max_sweeps, rb.riccati_sweeps);
    EXPECT_EQ(ra.riccati_sweeps, rb.riccati_sweeps) << "iteration " << k;
  }
  g_counting = false;
  // Without counting (under ASan) the iterates are still compared.
  if (kCountsAllocations) EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(a.cost(), b.cost());
  for (int i = 0; i < a.horizon(); ++i) {
    EXPECT_EQ(a.controls()[i], b.controls()[i]) << "stage " << i;
    EXPECT_EQ(a.du()[i], b.du()[i]) << "stage " << i;
  }
  EXPECT_EQ(ra.regularization, rb.regularization);
  EXPECT_GT(max_sweeps, 1);
  SqpOptions bad;
  bad.threads = 3;
  EXPECT_THROW((RiccatiSqp<8, 2>(*pr, bad)), std::invalid_argument);
}

// With threads = 2 the worker computes the dynamics' forward sweep of every stage while this
// thread simulates, and the following Newton step uses it: once the worker has caught up
// (wait_for_speculation(), whatever the scheduling), all n stages after rollout() and after an
// accepted line-search trial, with the single-threaded iterates to the last bit. Controls edited
// after the simulation invalidate the worker's stages: the Newton step then computes them all
// itself, at the edited controls.
TEST_F(OneAndTwoThreads, TwoThreadsReuseTheWorkersForwardStagesOnlyForTheSimulatedPlan) {
  RiccatiSqp<8, 2>& a = one_;
  RiccatiSqp<8, 2>& b = two_;
  ASSERT_TRUE(b.parallel());
  set_previous_control(GliderControl2(0.2, 1.0));
  const int n = a.horizon();
  for (int i = 0; i < n; ++i) {
    a.controls()[i] << 0.2 * std::cos(0.03 * i), 1.0;
    b.controls()[i] = a.controls()[i];
  }
  a.rollout();
  b.rollout();
  const auto timeout = std::chrono::milliseconds(20000);
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(b.wait_for_speculation(timeout)) << "iteration " << k;
    SqpResult ra, rb;
    a.iterate(ra);
    b.iterate(rb);
    EXPECT_EQ(ra.reused_forward_stages, 0);
    EXPECT_EQ(rb.reused_forward_stages, n) << "iteration " << k;
    ASSERT_GT(rb.last_alpha, 0.0) << "iteration " << k;
    EXPECT_EQ(a.cost(), b.cost()) << "iteration " << k;
  }
  for (int i = 0; i < n; ++i) EXPECT_EQ(a.du()[i], b.du()[i]) << "stage " << i;

  ASSERT_TRUE(b.wait_for_speculation(timeout));
  for (int i = 0; i < n; ++i) {
    a.controls()[i](0) += 0.01;
    b.controls()[i](0) += 0.01;
  }
  SqpResult ra, rb;
  ASSERT_TRUE(a.compute_newton_step());
  ASSERT_TRUE(b.compute_newton_step());
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(a.du()[i], b.du()[i]) << "stage " << i;
    EXPECT_EQ(a.lq_stages()[i].b, b.lq_stages()[i].b) << "stage " << i;
  }
  b.rollout();
  ASSERT_TRUE(b.wait_for_speculation(timeout));
  b.iterate(rb);
  EXPECT_EQ(rb.reused_forward_stages, n);
  b.controls();  // a plan edit, even an empty one: the next step recomputes every stage
  b.iterate(rb);
  EXPECT_EQ(rb.reused_forward_stages, 0);
}

// evaluate_cost() after a change of the barrier weight equals a fresh rollout (same states), to
// the last bit, and falls back to a rollout when the stored states are incomplete.
TEST(RiccatiSqp, EvaluateCostMatchesRolloutAfterBarrierWeightChange) {
  const Scenario s = load_scenario("M1");
  auto pr = make_soaring_problem(s);
  const GliderState6 x0 = s.receding_horizon.start_state.head<6>();
  pr->set_initial_state(x0, GliderControl2(0.2, 1.1));
  RiccatiSqp<8, 2> sqp(*pr, SqpOptions{});
  for (auto& u : sqp.controls()) u << 0.2, 1.1;
  const double c0 = sqp.rollout();
  ASSERT_TRUE(std::isfinite(c0));
  pr->set_barrier_weight(0.5);
  const double reevaluated = sqp.evaluate_cost();
  EXPECT_NE(reevaluated, c0);
  EXPECT_EQ(reevaluated, sqp.rollout());
  // A plan below the airspeed barrier (inside the rate bounds): +inf either way.
  pr->set_initial_state(x0, GliderControl2(0.0, -0.2));
  for (auto& u : sqp.controls()) u << 0.0, -0.2;
  EXPECT_FALSE(std::isfinite(sqp.rollout()));
  EXPECT_FALSE(std::isfinite(sqp.evaluate_cost()));
}

// A few seconds of M1: deterministic, feasible, climbing toward the core, and the recorded plant
// trajectory re-integrates exactly (the rows of trajectory.csv are these samples at %.17g).
TEST(ClosedLoop, M1ShortRunIsDeterministicFeasibleAndReintegrates) {
  const Scenario s = load_scenario("M1");
  const PlantModel plant = nominal_plant(s);
  MpcOptions o;
  const ClosedLoopResult a = run_closed_loop(s, plant, 3.0, o);
  const ClosedLoopResult b = run_closed_loop(s, plant, 3.0, o);
  ASSERT_EQ(a.samples.size(), 61u);
  ASSERT_EQ(b.samples.size(), a.samples.size());
  for (std::size_t k = 0; k < a.samples.size(); ++k) {
    EXPECT_EQ(a.samples[k].x, b.samples[k].x);
    EXPECT_EQ(a.samples[k].u, b.samples[k].u);
  }
  EXPECT_EQ(a.updates, 60);
  EXPECT_EQ(a.iterations, 120);
  EXPECT_EQ(a.unusable_updates, 0);
  EXPECT_GT(a.min_airspeed_mps(), s.airspeed_min_mps);
  EXPECT_LT(a.max_airspeed_mps(), s.airspeed_max_mps);
  // Heading for the core from x = -50 m: within 3 s it has closed in.
  const auto& last = a.samples.back().x;
  EXPECT_LT(std::hypot(last(kX), last(kY)), 35.0);
  // Controls within their bounds.
  for (const auto& q : a.samples) {
    EXPECT_LE(std::abs(q.u(kPhi)), s.control_bounds.upper(0) + 1e-12);
    EXPECT_LE(q.u(kCL), s.control_bounds.upper(1) + 1e-12);
    EXPECT_GE(q.u(kCL), s.control_bounds.lower(1) - 1e-12);
  }
  // Re-integrate the plant from the written rows.
  const GliderStepModel step(plant.glider, plant.wind, a.dt, a.plant_substeps);
  double err = 0.0;
  for (std::size_t k = 0; k + 1 < a.samples.size(); ++k) {
    GliderState6 xn;
    step.step(a.samples[k].x, a.samples[k].u, xn);
    err = std::max(err, (xn - a.samples[k + 1].x).cwiseAbs().maxCoeff());
    const Eigen::Vector3d w = plant.wind.evaluate<double>(a.samples[k].x.head<3>(), 0.0).velocity;
    EXPECT_LT((w - a.samples[k].wind).norm(), 1e-14);
  }
  EXPECT_LT(err, 1e-12);
}

// Real-time iteration: one SQP iteration per update whatever sqp.max_iterations says, a
// deterministic flight of its own (the plans differ from two iterations' from the first update).
TEST(ClosedLoop, RealTimeIterationRunsOneIterationPerUpdate) {
  const Scenario s = load_scenario("M1");
  const PlantModel plant = nominal_plant(s);
  MpcOptions o;
  o.real_time_iteration = true;
  o.sqp.max_iterations = 3;
  EXPECT_EQ(o.iterations_per_update(), 1);
  const ClosedLoopResult a = run_closed_loop(s, plant, 2.0, o);
  const ClosedLoopResult b = run_closed_loop(s, plant, 2.0, o);
  const ClosedLoopResult two = run_closed_loop(s, plant, 2.0, MpcOptions{});
  EXPECT_EQ(a.updates, 40);
  EXPECT_EQ(a.iterations, 40);
  EXPECT_EQ(a.iteration_times_s.size(), 40u);
  EXPECT_EQ(two.iterations, 80);
  EXPECT_EQ(a.unusable_updates, 0);
  EXPECT_GT(a.min_airspeed_mps(), s.airspeed_min_mps);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t k = 0; k < a.samples.size(); ++k) EXPECT_EQ(a.samples[k].x, b.samples[k].x);
  EXPECT_NE(a.samples[1].u, two.samples[1].u);
  EXPECT_GT(a.cpu_time_s, 0.0);
  EXPECT_GT(a.cpu_real_time_factor(), 0.0);
}

// Real-time iteration on M3: the plan's tail leaves the 30 m/s airspeed bound after about 13 s,
// and the updates whose shifted plan is outside the nominal bounds run rti_shifted_iterations (2)
// iterations, every other update one. With one iteration everywhere the plan stays outside (the
// bounds are shifted again update after update).
TEST(ClosedLoop, RealTimeIterationRunsMoreIterationsWhereTheBoundsShift) {
  const Scenario s = load_scenario("M3");
  const PlantModel plant = nominal_plant(s);
  MpcOptions o;
  o.real_time_iteration = true;
  EXPECT_EQ(o.rti_shifted_iterations, 2);
  EXPECT_EQ(o.max_iterations_per_update(), 2);
  const ClosedLoopResult a = run_closed_loop(s, plant, 20.0, o);
  o.rti_shifted_iterations = 1;
  EXPECT_EQ(o.max_iterations_per_update(), 1);
  const ClosedLoopResult plain = run_closed_loop(s, plant, 20.0, o);
  ASSERT_EQ(a.updates, 400);
  EXPECT_EQ(a.unusable_updates, 0);
  EXPECT_EQ(a.no_descent_iterations, 0);
  EXPECT_GT(a.bound_shifts, 0);
  EXPECT_EQ(a.iterations, a.updates + a.bound_shifts);
  EXPECT_EQ(a.iteration_times_s.size(), static_cast<std::size_t>(a.iterations));
  EXPECT_DOUBLE_EQ(a.mean_iterations_per_update(), static_cast<double>(a.iterations) / a.updates);
  EXPECT_EQ(plain.iterations, plain.updates);
  EXPECT_EQ(plain.mean_iterations_per_update(), 1.0);
  EXPECT_GT(plain.bound_shifts, 3 * a.bound_shifts);
  for (std::size_t k = 0; k < 260; ++k) EXPECT_EQ(a.samples[k].x, plain.samples[k].x);
  EXPECT_NE(a.samples.back().x, plain.samples.back().x);
}

// The plant and the controller's model are separate: perturbing the plant changes the flight,
// not the controller's model.
TEST(ClosedLoop, PlantPerturbationOnlyAffectsThePlant) {
  const Scenario s = load_scenario("M1");
  PlantModel weak = nominal_plant(s);
  apply_plant_setting(weak, "thermal.strength_mps=1.0");
  const ClosedLoopResult a = run_closed_loop(s, nominal_plant(s), 1.5, MpcOptions{});
  const ClosedLoopResult b = run_closed_loop(s, weak, 1.5, MpcOptions{});
  // The first control (from the same model and start) is identical; the flights then differ.
  EXPECT_EQ(a.samples[0].u, b.samples[0].u);
  EXPECT_GT((a.samples.back().x - b.samples.back().x).norm(), 1e-6);
}

// receding_horizon.model_wind_smoothing_m smooths the controller's model only; the plant flies the
// scenario's exact wind. On M3 the exact model's kinks (the thermal's cut-off ring at 52 m, the
// gradient's clamp at h = -1 m, both crossed by the first plans) stall the line search: the
// Newton direction is a descent direction of the model the derivatives see, but not of the cost
// across the kink. With the blend the same first 2 s need far fewer trial rollouts.
TEST(ClosedLoop, ModelWindSmoothingReachesTheModelNotThePlant) {
  const Scenario s = load_scenario("M3");
  ASSERT_EQ(s.receding_horizon.model_wind_smoothing_m, 0.5);
  const auto model = make_soaring_problem(s);
  const auto& thermal = std::get<CosineThermal>(model->model().wind().components()[0]);
  const auto& gradient = std::get<WindGradient>(model->model().wind().components()[1]);
  EXPECT_EQ(thermal.smoothing_m, 0.5);
  EXPECT_EQ(gradient.smoothing_m, 0.5);
  const PlantModel plant = nominal_plant(s);
  EXPECT_EQ(std::get<CosineThermal>(plant.wind.components()[0]).smoothing_m, 0.0);
  EXPECT_EQ(std::get<WindGradient>(plant.wind.components()[1]).smoothing_m, 0.0);

  Scenario exact = s;
  exact.receding_horizon.model_wind_smoothing_m = 0.0;
  const ClosedLoopResult a = run_closed_loop(s, plant, 2.0, MpcOptions{});
  const ClosedLoopResult b = run_closed_loop(exact, plant, 2.0, MpcOptions{});
  EXPECT_EQ(a.no_descent_iterations, 0);
  EXPECT_GT(b.no_descent_iterations, 0);
  EXPECT_LT(2 * a.line_search_rollouts, b.line_search_rollouts);
  EXPECT_EQ(a.unusable_updates, 0);
  EXPECT_GT(a.min_airspeed_mps(), s.airspeed_min_mps);
}

// The largest |u_k - u_{k-1}| / dt of each control over the flown controls, step by step from
// the scenario's guess (the controller's previous control at t = 0), with the first step that
// exceeds bound + 1e-9 (-1 if none).
struct FlownRates {
  Eigen::Vector2d max = Eigen::Vector2d::Zero();
  double first_violation_t[2] = {-1.0, -1.0};
};
FlownRates flown_rates(const ClosedLoopResult& r, const GliderControl2& u_guess,
                       const Eigen::Vector2d& bound) {
  FlownRates f;
  GliderControl2 prev = u_guess;
  for (const ClosedLoopSample& q : r.samples) {
    for (int j = 0; j < 2; ++j) {
      const double rate = std::abs(q.u(j) - prev(j)) / r.dt;
      f.max(j) = std::max(f.max(j), rate);
      if (rate > bound(j) + 1e-9 && f.first_violation_t[j] < 0.0) f.first_violation_t[j] = q.t;
    }
    prev = q.u;
  }
  return f;
}

// M3 for 22 s: without the rate boundary function its bank rate exceeds 45 deg/s from t = 20.25 s
// (56.8 deg/s at 20.65 s) and its CL rate 0.5 1/s from the first update (4.5 1/s). With it every
// flown step holds both bounds; the same run with the bounds removed from the scenario (rate_max
// = +inf: no term) exceeds them, so the check below can fail.
TEST(ClosedLoop, M3FlownControlsHoldTheRateBoundsAtEveryStep) {
  const Scenario s = load_scenario("M3");
  const Eigen::Vector2d bound = s.control_rate_bounds.upper.head<2>();
  EXPECT_NEAR(bound(kPhi), 45.0 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_EQ(bound(kCL), 0.5);
  const ClosedLoopResult r = run_closed_loop(s, nominal_plant(s), 22.0, MpcOptions{});
  ASSERT_EQ(r.samples.size(), 441u);
  EXPECT_EQ(r.initial_previous_control, s.receding_horizon.guess_controls);
  EXPECT_EQ(r.rate_bound, bound);
  const FlownRates f = flown_rates(r, s.receding_horizon.guess_controls, bound);
  EXPECT_EQ(f.first_violation_t[kPhi], -1.0)
      << "bank rate above 45 deg/s at t = " << f.first_violation_t[kPhi];
  EXPECT_EQ(f.first_violation_t[kCL], -1.0)
      << "CL rate above 0.5 1/s at t = " << f.first_violation_t[kCL];
  EXPECT_LE(f.max(kPhi), bound(kPhi));
  EXPECT_LE(f.max(kCL), bound(kCL));
  EXPECT_GT(f.max(kPhi), 0.5 * bound(kPhi));  // the bound matters: the controller banks hard
  EXPECT_EQ(r.max_control_rate(), f.max);
  EXPECT_TRUE(r.rate_bound_held(kPhi));
  EXPECT_TRUE(r.rate_bound_held(kCL));
  EXPECT_EQ(r.unusable_updates, 0);
  EXPECT_GT(r.altitude_gain_m(), 0.0);

  Scenario unbounded = s;
  unbounded.control_rate_bounds.upper.setConstant(std::numeric_limits<double>::infinity());
  unbounded.control_rate_bounds.lower.setConstant(-std::numeric_limits<double>::infinity());
  const ClosedLoopResult u = run_closed_loop(unbounded, nominal_plant(s), 22.0, MpcOptions{});
  const FlownRates g = flown_rates(u, s.receding_horizon.guess_controls, bound);
  EXPECT_GT(g.first_violation_t[kPhi], 0.0);
  EXPECT_GT(g.first_violation_t[kCL], 0.0);
  EXPECT_GT(g.max(kPhi), bound(kPhi));
  EXPECT_TRUE(std::isinf(u.rate_bound(kPhi)));  // no bound to hold: the verdict says held
  EXPECT_TRUE(u.rate_bound_held(kPhi));
}

// M1 with its bank-rate bound tightened to 30 deg/s (its closed loop reaches 30 deg/s at t = 3.75 s
// and 40.6 deg/s at 4.15 s with the 45 deg/s bound) and its CL rate bound to 0.3 1/s: every flown
// step holds them from the first one on.
TEST(ClosedLoop, M1FlownControlsHoldATighterBankRateBound) {
  Scenario s = load_scenario("M1");
  const double bank_rate = 30.0 * std::numbers::pi / 180.0;
  s.control_rate_bounds.upper << bank_rate, 0.3;
  s.control_rate_bounds.lower = -s.control_rate_bounds.upper;
  const Eigen::Vector2d bound = s.control_rate_bounds.upper.head<2>();
  const ClosedLoopResult r = run_closed_loop(s, nominal_plant(s), 6.0, MpcOptions{});
  ASSERT_EQ(r.samples.size(), 121u);
  const FlownRates f = flown_rates(r, s.receding_horizon.guess_controls, bound);
  EXPECT_EQ(f.first_violation_t[kPhi], -1.0)
      << "bank rate above 30 deg/s at t = " << f.first_violation_t[kPhi];
  EXPECT_EQ(f.first_violation_t[kCL], -1.0)
      << "CL rate above 0.3 1/s at t = " << f.first_violation_t[kCL];
  EXPECT_GT(f.max(kPhi), 0.9 * bank_rate);
  EXPECT_TRUE(r.rate_bound_held(kPhi));
  EXPECT_TRUE(r.rate_bound_held(kCL));
  EXPECT_EQ(r.unusable_updates, 0);
}

// max_control_rate() and rate_bound_held() on a hand-made history: the first step is measured
// from initial_previous_control and the last row counts; the verdicts compare exactly.
TEST(ClosedLoopResult, MaxControlRatesIncludeTheFirstStepAndTheVerdictsCompareExactly) {
  ClosedLoopResult r;
  r.dt = 0.05;
  r.initial_previous_control = GliderControl2(0.0, 1.2);
  r.rate_bound = Eigen::Vector2d(0.5, 0.5);
  for (const auto& [phi, cl] :
       {std::pair{0.03, 1.2}, std::pair{0.05, 1.19}, std::pair{0.06, 1.15}}) {
    ClosedLoopSample q;
    q.u = GliderControl2(phi, cl);
    r.samples.push_back(q);
  }
  const Eigen::Vector2d m = r.max_control_rate();
  EXPECT_NEAR(m(kPhi), 0.6, 1e-12);  // the first step, 0.03 in 0.05 s
  EXPECT_NEAR(m(kCL), 0.8, 1e-12);   // the last step, 0.04 in 0.05 s
  EXPECT_NEAR(r.max_bank_rate_dps(), 0.6 * 180.0 / std::numbers::pi, 1e-10);
  EXPECT_FALSE(r.rate_bound_held(kPhi));
  EXPECT_FALSE(r.rate_bound_held(kCL));
  r.rate_bound = m;
  EXPECT_TRUE(r.rate_bound_held(kPhi));
  EXPECT_TRUE(r.rate_bound_held(kCL));
  r.rate_bound(kCL) = std::nextafter(m(kCL), 0.0);
  EXPECT_FALSE(r.rate_bound_held(kCL));
}

// The controller starts from any initial controls inside the rate bounds of z_0's previous
// control: a first plan 0.5 rad of bank away is ramped at (1 - kRateMargin) r_max.
TEST(RecedingHorizonController, InitialPlanIsRateLimitedFromThePreviousControl) {
  const Scenario s = load_scenario("M1");
  auto pr = make_soaring_problem(s);
  const GliderControl2 prev = pr->initial_state().tail<2>();
  const double step = (1.0 - SoaringStageProblem::kRateMargin) * pr->cost_options().rate_max(kPhi) *
                      s.receding_horizon.update_interval_s;
  RecedingHorizonController ctrl(std::move(pr), GliderControl2(prev(kPhi) + 0.5, prev(kCL)),
                                 MpcOptions{});
  const auto& plan = ctrl.sqp().controls();
  EXPECT_NEAR(plan[0](kPhi), prev(kPhi) + step, 1e-15);
  EXPECT_NEAR(plan[1](kPhi), prev(kPhi) + 2.0 * step, 1e-15);
  EXPECT_EQ(plan[199](kPhi), prev(kPhi) + 0.5);
  GliderControl2 before = prev;
  for (const auto& u : plan) {
    EXPECT_TRUE(std::isfinite(ctrl.problem().rate_cost(u, before)));
    before = u;
  }
}

TEST(PlantSettings, KeysValuesAndErrors) {
  const Scenario s = load_scenario("M3");
  PlantModel p = nominal_plant(s);
  const double k0 = p.glider.induced_drag_factor();
  apply_plant_setting(p, "glider.cd0=0.05");
  EXPECT_DOUBLE_EQ(p.glider.cd0, 0.05);
  EXPECT_NEAR(p.glider.induced_drag_factor(), k0, 1e-15);
  apply_plant_setting(p, "glider.k", 2.0 * k0);
  EXPECT_DOUBLE_EQ(p.glider.cd0, 0.05);
  EXPECT_NEAR(p.glider.induced_drag_factor(), 2.0 * k0, 1e-15);
  apply_plant_setting(p, "gradient.w_min_mps=-5");
  EXPECT_EQ(std::get<WindGradient>(p.wind.components()[1]).w_min_mps, -5.0);
  apply_plant_setting(p, "wind.0.x_center_m=7.5");
  EXPECT_EQ(std::get<CosineThermal>(p.wind.components()[0]).x_center_m, 7.5);
  auto message = [&](const std::string& a) {
    try {
      apply_plant_setting(p, a);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("glider.span=3"),
            "--set glider.span: unknown glider parameter (mass_kg, wing_area_m2, "
            "air_density_kgpm3, gravity_mps2, cd0, k, lift_to_drag_max)");
  EXPECT_EQ(message("thermal.radius_m=abc"), "--set thermal.radius_m: value 'abc' is not a number");
  EXPECT_EQ(message("wind.5.shape=1"),
            "--set wind.5.shape: no wind component '5' (the plant has 2)");
  EXPECT_NE(message("thermal.radius_m=-3").find("radius_m must be > 0"), std::string::npos);
  EXPECT_EQ(message("noequals"), "--set 'noequals': expected key=value");
  // A failed setting leaves the plant unchanged.
  EXPECT_EQ(std::get<CosineThermal>(p.wind.components()[0]).radius_m, 30.0);
}

TEST(PlantSettings, ValueReadsBackWhatApplySets) {
  const Scenario s = load_scenario("M3");
  PlantModel p = nominal_plant(s);
  for (const std::string key :
       {"glider.mass_kg", "glider.cd0", "glider.k", "glider.lift_to_drag_max", "wind.0.radius_m",
        "thermal.strength_mps", "gradient.w_max_mps", "wind.1.h_max_m", "thermal.drift_x_mps"}) {
    const double v =
        1.25 * plant_setting_value(p, key) + (key == "thermal.drift_x_mps" ? 0.5 : 0.0);
    apply_plant_setting(p, key, v);
    EXPECT_NEAR(plant_setting_value(p, key), v, 1e-12 * std::abs(v)) << key;
  }
  auto message = [&](const std::string& key) {
    try {
      plant_setting_value(p, key);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("wind.5.shape"), "--set wind.5.shape: no wind component '5' (the plant has 2)");
  EXPECT_EQ(message("wind.0.peak_mps"), "--set wind.0.peak_mps: unknown field 'peak_mps'");
  EXPECT_EQ(message("mass"),
            "--set mass: unknown key (expected glider.*, wind.<i>.*, thermal.* or gradient.*)");
}

TEST(MpcOptions, ValidateNamesFieldAndValue) {
  MpcOptions o;
  o.barrier_raise_factor = 0.5;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "MpcOptions.barrier_raise_factor must be finite and > 1, got 0.5");
  }
  for (const int n : {0, 9}) {
    MpcOptions r;
    r.rti_shifted_iterations = n;
    try {
      r.validate();
      FAIL();
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()),
                "MpcOptions.rti_shifted_iterations must be in [1, 8], got " + std::to_string(n));
    }
  }
}

}  // namespace
}  // namespace updraft::control
