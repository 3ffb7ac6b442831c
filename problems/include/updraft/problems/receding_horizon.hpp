#pragma once
// The receding-horizon soaring problem of ../shared/spec/MODELS.md section 5 (seed paper 3):
// problem OP1 (Table 3-1) rewritten as OP2 (Table 3-2) by augmenting the glider state with the
// previous control (eqs 111-113), over one horizon of N piecewise-constant control steps of length
// dt, each integrated by RK4.
//
// Augmented state z = [x, y, h, V, gamma, psi, phi_prev, CL_prev] (8), control u = [phi, CL] (2):
//     z_{i+1} = [F(x_i, u_i); u_i]                F: `substeps` RK4 steps of dt / substeps
//     l_i(z_i, u_i) = 0.5 (u_i - C z_i)' D (u_i - C z_i) + R(u_i, C z_i) + [i >= 1] e(z_i)
//                                                                                   (eq 113)
//     l_N(z_N)      = e(z_N)
//     e(z) = w_p (h0 - h) + w_k (V0^2 - V^2) / (2 g)                           (eq 168, metres)
//            + w_c ((x - x_c)^2 + (y - y_c)^2)           (light pull toward the thermal core)
//            + F_B(V)                       (eq 142, the interior-point boundary function)
//     F_B(V) = c / (V - V_min) + c / (V_max - V)   (kInverse, eq 142), or
//            = -c [log(V - V_min) + log(V_max - V)]  (kLog); +inf outside (V_min, V_max);
//            plus the same function of gamma on (-gamma_max, gamma_max) (see SoaringCostOptions).
// C extracts the previous control, (h0, V0) are the altitude and airspeed of z_0, and the control
// bounds are simple bounds (section 4: |phi| <= 130 deg, -0.2 <= CL <= 1.2).
// The rate bounds of section 4 (|phidot| <= 45 deg/s, |CLdot| <= 0.5 1/s, the scenario's
// [bounds]) are held by every plan: R is the same boundary function of eq 142 on each control's
// rate over the step, r_j = (u_j - u_prev_j) / dt, on (-r_max_j, r_max_j), in every stage cost
// (stage 0 included: u_prev of z_0 is the control being flown),
//     R = sum_j c_r [1 / (1 + s_j) + 1 / (1 - s_j)]   (kInverse), s_j = r_j / r_max_j, or
//       = -sum_j c_r [log(1 + s_j) + log(1 - s_j)]    (kLog);  +inf unless |r_j| < r_max_j,
// c_r = SoaringCostOptions::rate_barrier_weight (m). As with the airspeed barrier the line search
// rejects +inf, so every accepted plan, and so every flown control step, has |u_i - u_{i-1}| <
// r_max dt (in floating point: |fl(u_i - u_{i-1}) / dt| < r_max). rate_limited() makes a plan
// feasible for R (the receding-horizon controller applies it to its initial plan and to every
// shifted warm start; both are already feasible unless the caller's previous control is not).
// D still shapes the rates inside the bounds, as in the seed.
//
// Derivatives are exact and analytic: the RK4 step's Jacobian by the chain rule through the four
// stages and the Hessian of lambda' F by the RK4 second-order adjoint (a reverse sweep for the
// stage weights nu_s, then sum_s dZ_s' H_s(nu_s) dZ_s), both by the step kernel
// (glider_step_kernel.hpp: the glider's analytic point derivatives, fixed-size and
// allocation-free, on one step or on eight in SIMD lanes with the same result to the last bit).
// Tested against the HyperDual<8> pass over the whole step (step_hessian_hyperdual) and the
// nested-AD Hessians of StagewiseDynamics to 1e-10. Time does not enter: the wind models of
// section 5 are steady (the scenario's wind is evaluated at t = 0).
//
// Units: SI, radians; costs in metres of energy height.

#include <Eigen/Core>
#include <limits>
#include <memory>

#include "updraft/core/stage_problem.hpp"
#include "updraft/problems/glider.hpp"
#include "updraft/problems/glider_step_kernel.hpp"
#include "updraft/problems/scenario.hpp"
#include "updraft/problems/wind.hpp"

namespace updraft {

using GliderState6 = Eigen::Matrix<double, 6, 1>;
using GliderControl2 = Eigen::Matrix<double, 2, 1>;

// One step of length dt with constant control, `substeps` RK4 sub-steps, for any scalar type.
template <class T>
void glider_rk4_step(const GliderParameters& glider, const WindField& wind, double dt, int substeps,
                     const Eigen::Matrix<T, 6, 1>& x, const Eigen::Matrix<T, 2, 1>& u,
                     Eigen::Matrix<T, 6, 1>& x_next) {
  using std::cos;
  using std::sin;
  const double h = dt / substeps;
  const T t0(0.0);
  const T cphi = cos(u(kPhi)), sphi = sin(u(kPhi));
  Eigen::Matrix<T, 6, 1> xs = x, k1, k2, k3, k4, tmp;
  for (int s = 0; s < substeps; ++s) {
    glider_dynamics<T>(glider, wind, t0, xs, u, cphi, sphi, k1);
    tmp = xs + (0.5 * h) * k1;
    glider_dynamics<T>(glider, wind, t0, tmp, u, cphi, sphi, k2);
    tmp = xs + (0.5 * h) * k2;
    glider_dynamics<T>(glider, wind, t0, tmp, u, cphi, sphi, k3);
    tmp = xs + h * k3;
    glider_dynamics<T>(glider, wind, t0, tmp, u, cphi, sphi, k4);
    xs += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  x_next = xs;
}

// The glider over one control step: value, exact Jacobian, exact Hessian of lambda' F.
// Immutable and thread-safe.
class GliderStepModel {
 public:
  GliderStepModel() = default;
  // Throws std::invalid_argument naming the bad field (dt <= 0, substeps < 1, bad glider / wind).
  GliderStepModel(GliderParameters glider, WindField wind, double dt, int substeps = 1);

  const GliderParameters& glider() const { return glider_; }
  const WindField& wind() const { return wind_; }
  double dt() const { return dt_; }
  int substeps() const { return substeps_; }

  void step(const GliderState6& x, const GliderControl2& u, GliderState6& x_next) const;
  void step_jacobian(const GliderState6& x, const GliderControl2& u, GliderState6& x_next,
                     Eigen::Matrix<double, 6, 6>& a, Eigen::Matrix<double, 6, 2>& b) const;
  // Also the Hessian (8 x 8, variables [x (6), u (2)]) of lambda' F. Analytic for substeps <=
  // kMaxAnalyticSubsteps, else the HyperDual path below.
  void step_hessian(const GliderState6& x, const GliderControl2& u, const GliderState6& lambda,
                    GliderState6& x_next, Eigen::Matrix<double, 6, 6>& a,
                    Eigen::Matrix<double, 6, 2>& b, Eigen::Matrix<double, 8, 8>& hessian) const;
  // step_hessian in two phases: the lambda-free forward sweep (the RK4 stage points with their
  // derivatives and sensitivities) and the second-order adjoint that needs lambda.
  // step_hessian(x, u, lambda, ...) == step_forward(x, u, f); step_hessian_from(f, lambda, ...)
  // to the last bit. Analytic path only: requires substeps <= kMaxAnalyticSubsteps.
  using Forward = StepKernelForward<double>;
  void step_forward(const GliderState6& x, const GliderControl2& u, Forward& f) const;
  void step_hessian_from(const Forward& f, const GliderState6& lambda, GliderState6& x_next,
                         Eigen::Matrix<double, 6, 6>& a, Eigen::Matrix<double, 6, 2>& b,
                         Eigen::Matrix<double, 8, 8>& hessian) const;
  // The same by one HyperDual<8> pass over the whole step (reference for tests; ~30x slower).
  void step_hessian_hyperdual(const GliderState6& x, const GliderControl2& u,
                              const GliderState6& lambda, GliderState6& x_next,
                              Eigen::Matrix<double, 6, 6>& a, Eigen::Matrix<double, 6, 2>& b,
                              Eigen::Matrix<double, 8, 8>& hessian) const;
  static constexpr int kMaxAnalyticSubsteps = Forward::kMaxSubsteps;

 private:
  GliderParameters glider_;
  WindField wind_;
  double dt_ = 0.05;
  int substeps_ = 1;
};

enum class BarrierForm { kInverse, kLog };

// Stage-cost weights (from the scenario's [receding_horizon.cost]) and the airspeed bounds.
struct SoaringCostOptions {
  double potential_weight = 1.0;             // w_p
  double kinetic_weight = 1.0;               // w_k
  double core_distance_weight_per_m2 = 0.0;  // w_c (m / m^2)
  double core_x_m = 0.0, core_y_m = 0.0;     // thermal core (the first thermal's centre)
  Eigen::Vector2d rate_weight = Eigen::Vector2d::Zero();  // diag(D): [m/rad^2, m]
  double barrier_weight = 0.01;  // c of eq 142 (m * m/s for kInverse, m for kLog)
  BarrierForm barrier_form = BarrierForm::kInverse;
  double airspeed_min_mps = 2.5;
  double airspeed_max_mps = 30.0;
  // A second boundary function of eq 142 on the flight-path angle, |gamma| < gamma_max (same form
  // and weight c). Not in the seed: the point-mass model is singular at |gamma| = 90 deg
  // (psidot has V cos(gamma) in the denominator), and without it the controller flies loops in
  // the M2/M3 wind fields and the plant's trajectory diverges. Our choice: 75 deg.
  double flight_path_max_rad = 1.3089969389957472;
  // The rate bounds [phidot (rad/s), CLdot (1/s)] held by the boundary function R of the header
  // (> 0; +inf: that control's rate is unbounded and R has no term for it), and R's weight c_r
  // (m, > 0; the same for both controls: R is a function of the normalized rate s = r / r_max).
  Eigen::Vector2d rate_max = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  double rate_barrier_weight = 0.01;
  // Throws std::invalid_argument "SoaringCostOptions.<field> must be ..., got <value>".
  void validate() const;
};

// OP2 for the glider. Mutable configuration (initial state, barrier weight and bounds) is set by
// the receding-horizon controller between solves, never during one.
class SoaringStageProblem : public StageProblem<8, 2> {
 public:
  SoaringStageProblem(GliderStepModel model, SoaringCostOptions cost, int horizon,
                      const Eigen::Vector2d& control_lower, const Eigen::Vector2d& control_upper);

  // z_0 = [x0; u_prev]; also sets the energy reference (h0, V0).
  void set_initial_state(const GliderState6& x0, const GliderControl2& u_prev);
  void set_barrier_weight(double c) { cost_.barrier_weight = c; }
  void set_airspeed_bounds(double lower, double upper) {
    cost_.airspeed_min_mps = lower;
    cost_.airspeed_max_mps = upper;
  }
  void set_flight_path_bound(double gamma_max) { cost_.flight_path_max_rad = gamma_max; }
  // Replaces the model's wind (the same glider, dt and substeps; validated, throws
  // std::invalid_argument) and the thermal core of the cost's distance term (m).
  void set_wind(WindField wind, double core_x_m, double core_y_m) {
    model_ = GliderStepModel(model_.glider(), std::move(wind), model_.dt(), model_.substeps());
    cost_.core_x_m = core_x_m;
    cost_.core_y_m = core_y_m;
  }
  const SoaringCostOptions& cost_options() const { return cost_; }
  const GliderStepModel& model() const { return model_; }

  // Energy height e(z) without the barrier (m), for diagnostics.
  double energy_cost(const VectorX& z) const;
  // The rate boundary function R(u, u_prev) of the header (m); +inf outside its domain.
  double rate_cost(const VectorU& u, const VectorU& u_prev) const;
  // u moved into R's domain from u_prev and onto the control bounds: each component whose rate
  // |u_j - u_prev_j| / dt is not below r_max_j is set to u_prev_j +- (1 - kRateMargin) r_max_j dt
  // (the side of u_j), then clipped to the control bounds. Components inside R's domain are kept
  // to the last bit, so a feasible plan is left unchanged. u_prev must lie within the bounds.
  VectorU rate_limited(const VectorU& u, const VectorU& u_prev) const;
  static constexpr double kRateMargin = 1e-3;

  int horizon() const override { return horizon_; }
  const VectorX& initial_state() const override { return z0_; }
  const VectorU& control_lower() const override { return u_lower_; }
  const VectorU& control_upper() const override { return u_upper_; }
  void dynamics(int i, const VectorX& x, const VectorU& u, VectorX& x_next) const override;
  void dynamics_jacobian(int i, const VectorX& x, const VectorU& u, VectorX& x_next, MatrixXX& a,
                         MatrixXU& b) const override;
  void dynamics_hessian(int i, const VectorX& x, const VectorU& u, const VectorX& lambda,
                        VectorX& x_next, MatrixXX& a, MatrixXU& b, MatrixXX& hxx, MatrixUX& hux,
                        MatrixUU& huu) const override;
  // Two-phase Hessian (GliderStepModel::step_forward / step_hessian_from); a workspace only when
  // the step model's analytic path applies (substeps <= kMaxAnalyticSubsteps), else nullptr.
  std::unique_ptr<StageWorkspace> make_stage_workspace() const override;
  void dynamics_forward(int i, const VectorX& x, const VectorU& u,
                        StageWorkspace& w) const override;
  void dynamics_jacobian_from(int i, const StageWorkspace& w, VectorX& x_next, MatrixXX& a,
                              MatrixXU& b) const override;
  void dynamics_hessian_from(int i, const StageWorkspace& w, const VectorX& lambda, VectorX& x_next,
                             MatrixXX& a, MatrixXU& b, MatrixXX& hxx, MatrixUX& hux,
                             MatrixUU& huu) const override;
  // Batches of kLanes (8) stages in SIMD lanes (glider_step_kernel.hpp) in an AVX-512 build with
  // the step kernel's analytic path (substeps <= kMaxAnalyticSubsteps); else 1 (no batches).
  int batch_width() const override;
  std::unique_ptr<StageWorkspace> make_batch_workspace() const override;
  void dynamics_forward_batch(int first, int count, const VectorX* x, const VectorU* u,
                              StageWorkspace& w, MatrixXX* const* a,
                              MatrixXU* const* b) const override;
  void dynamics_hessian_batch(int first, int count, const StageWorkspace& w, const VectorX* lambda,
                              MatrixXX* hxx, MatrixUX* hux, MatrixUU* huu) const override;
  double stage_cost(int i, const VectorX& x, const VectorU& u) const override;
  double stage_cost_derivatives(int i, const VectorX& x, const VectorU& u, VectorX& lx, VectorU& lu,
                                MatrixXX& lxx, MatrixUX& lux, MatrixUU& luu) const override;
  double terminal_cost(const VectorX& x) const override;
  double terminal_cost_derivatives(const VectorX& x, VectorX& lx, MatrixXX& lxx) const override;

 private:
  // The augmented-state blocks of z = [x; u_prev] from the step's value, Jacobian and Hessian.
  static void augment(const GliderState6& xn, const Eigen::Matrix<double, 6, 6>& ax,
                      const Eigen::Matrix<double, 6, 2>& bx, const Eigen::Matrix<double, 8, 8>& h,
                      const VectorU& u, VectorX& z_next, MatrixXX& a, MatrixXU& b, MatrixXX& hxx,
                      MatrixUX& hux, MatrixUU& huu);
  static void augment_hessian(const Eigen::Matrix<double, 8, 8>& h, MatrixXX& hxx, MatrixUX& hux,
                              MatrixUU& huu);

  // e(z) with gradient and (diagonal-block) Hessian; +inf outside the barrier's domain. Without g
  // and h (the rollouts' costs) the barrier's derivatives are skipped; the value is the same.
  double state_cost(const VectorX& z, VectorX* g, MatrixXX* h) const;
  // The control terms 0.5 du' D du + R of l_i; with derivatives, adds them to lx, lxx (the
  // previous-control block) and sets lu, lux, luu; lu == nullptr: the value alone (the same).
  // +inf outside R's domain.
  double control_cost(const VectorX& z, const VectorU& u, VectorX* lx, VectorU* lu, MatrixXX* lxx,
                      MatrixUX* lux, MatrixUU* luu) const;
  // Adds R(du) to l and, unless g is nullptr, its gradient and (diagonal) Hessian with respect
  // to u to *g, *h; false outside R's domain. l is the same to the last bit either way.
  bool add_rate_terms(const VectorU& du, double& l, Eigen::Vector2d* g, Eigen::Vector2d* h) const;

  GliderStepModel model_;
  SoaringCostOptions cost_;
  int horizon_;
  VectorU u_lower_, u_upper_;
  VectorX z0_ = VectorX::Zero();
  double h0_ = 0.0, v0_ = 0.0;
};

// The controller's stage problem of a receding-horizon scenario (kind kRecedingHorizon): its
// glider, wind (smoothed by receding_horizon.model_wind_smoothing_m when > 0), dt =
// update_interval_s, N = steps, cost weights, control bounds, control rate bounds (rate_max from
// [bounds] bank_rate_max and cl_rate_max_per_s, weight receding_horizon.cost.rate_barrier_weight)
// and airspeed bounds. Throws ScenarioError if the scenario is not a receding-horizon one.
SoaringCostOptions soaring_cost_options(const Scenario& scenario);
std::unique_ptr<SoaringStageProblem> make_soaring_problem(const Scenario& scenario);

}  // namespace updraft
