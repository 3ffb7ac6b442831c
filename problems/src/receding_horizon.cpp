#include "updraft/problems/receding_horizon.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <unsupported/Eigen/AutoDiff>
#include <variant>

#include "glider_lanes.hpp"
#include "updraft/core/hyper_dual.hpp"

namespace updraft {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

[[noreturn]] void fail(const std::string& type, const std::string& field,
                       const std::string& requirement, double value) {
  std::ostringstream s;
  s.precision(10);
  s << type << "." << field << " must be " << requirement << ", got " << value;
  throw std::invalid_argument(s.str());
}

using Dual8 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 8, 1>>;
using Hyper8 = HyperDual<8>;

}  // namespace

GliderStepModel::GliderStepModel(GliderParameters glider, WindField wind, double dt, int substeps)
    : glider_(std::move(glider)), wind_(std::move(wind)), dt_(dt), substeps_(substeps) {
  if (!(dt_ > 0.0) || !std::isfinite(dt_)) fail("GliderStepModel", "dt", "finite and > 0", dt_);
  if (substeps_ < 1) fail("GliderStepModel", "substeps", ">= 1", substeps_);
  glider_.validate();
  wind_.validate();
}

void GliderStepModel::step(const GliderState6& x, const GliderControl2& u,
                           GliderState6& x_next) const {
  glider_rk4_step<double>(glider_, wind_, dt_, substeps_, x, u, x_next);
}

namespace {
// The step kernel's arguments and results in the model's types.
void to_arrays(const GliderState6& x, const GliderControl2& u, double (&xa)[6], double (&ua)[2]) {
  for (int r = 0; r < 6; ++r) xa[r] = x(r);
  for (int r = 0; r < 2; ++r) ua[r] = u(r);
}
// x_next, A and B of lane l of a forward sweep (a double sweep has one lane).
template <class T>
void from_forward(const StepKernelForward<T>& f, int l, GliderState6& x_next,
                  Eigen::Matrix<double, 6, 6>& a, Eigen::Matrix<double, 6, 2>& b) {
  for (int r = 0; r < 6; ++r) {
    x_next(r) = lanes::get(f.x_next[r], l);
    for (int c = 0; c < 6; ++c) a(r, c) = lanes::get(f.step_jacobian[r][c], l);
    for (int c = 0; c < 2; ++c) b(r, c) = lanes::get(f.step_jacobian[r][6 + c], l);
  }
}
// Lane l of a step Hessian.
template <class T>
Eigen::Matrix<double, 8, 8> hessian_lane(const T (&h)[8][8], int l) {
  Eigen::Matrix<double, 8, 8> m;
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 8; ++c) m(r, c) = lanes::get(h[r][c], l);
  return m;
}
}  // namespace

void GliderStepModel::step_jacobian(const GliderState6& x, const GliderControl2& u,
                                    GliderState6& x_next, Eigen::Matrix<double, 6, 6>& a,
                                    Eigen::Matrix<double, 6, 2>& b) const {
  if (substeps_ <= kMaxAnalyticSubsteps) {
    Forward f;
    step_forward(x, u, f);
    from_forward(f, 0, x_next, a, b);
    return;
  }
  Eigen::Matrix<Dual8, 6, 1> xs, xn;
  Eigen::Matrix<Dual8, 2, 1> us;
  for (int i = 0; i < 6; ++i) xs(i) = Dual8(x(i), Eigen::Matrix<double, 8, 1>::Unit(i));
  for (int i = 0; i < 2; ++i) us(i) = Dual8(u(i), Eigen::Matrix<double, 8, 1>::Unit(6 + i));
  glider_rk4_step<Dual8>(glider_, wind_, dt_, substeps_, xs, us, xn);
  for (int r = 0; r < 6; ++r) {
    x_next(r) = xn(r).value();
    const auto& d = xn(r).derivatives();
    for (int c = 0; c < 6; ++c) a(r, c) = d(c);
    for (int c = 0; c < 2; ++c) b(r, c) = d(6 + c);
  }
}

void GliderStepModel::step_hessian(const GliderState6& x, const GliderControl2& u,
                                   const GliderState6& lambda, GliderState6& x_next,
                                   Eigen::Matrix<double, 6, 6>& a, Eigen::Matrix<double, 6, 2>& b,
                                   Eigen::Matrix<double, 8, 8>& hessian) const {
  if (substeps_ > kMaxAnalyticSubsteps) {
    step_hessian_hyperdual(x, u, lambda, x_next, a, b, hessian);
    return;
  }
  Forward f;
  step_forward(x, u, f);
  step_hessian_from(f, lambda, x_next, a, b, hessian);
}

void GliderStepModel::step_forward(const GliderState6& x, const GliderControl2& u,
                                   Forward& f) const {
  if (substeps_ > kMaxAnalyticSubsteps) {
    throw std::logic_error("GliderStepModel::step_forward: substeps > kMaxAnalyticSubsteps");
  }
  double xa[6], ua[2];
  to_arrays(x, u, xa, ua);
  step_kernel_forward(glider_, wind_, dt_, substeps_, xa, ua, f);
}

void GliderStepModel::step_hessian_from(const Forward& f, const GliderState6& lambda,
                                        GliderState6& x_next, Eigen::Matrix<double, 6, 6>& a,
                                        Eigen::Matrix<double, 6, 2>& b,
                                        Eigen::Matrix<double, 8, 8>& hessian) const {
  from_forward(f, 0, x_next, a, b);
  double lam[6], h[8][8];
  for (int r = 0; r < 6; ++r) lam[r] = lambda(r);
  step_kernel_hessian(dt_, substeps_, f, lam, h);
  hessian = hessian_lane(h, 0);
}

void GliderStepModel::step_hessian_hyperdual(const GliderState6& x, const GliderControl2& u,
                                             const GliderState6& lambda, GliderState6& x_next,
                                             Eigen::Matrix<double, 6, 6>& a,
                                             Eigen::Matrix<double, 6, 2>& b,
                                             Eigen::Matrix<double, 8, 8>& hessian) const {
  Eigen::Matrix<Hyper8, 6, 1> xs, xn;
  Eigen::Matrix<Hyper8, 2, 1> us;
  for (int i = 0; i < 6; ++i) xs(i) = Hyper8::variable(x(i), i);
  for (int i = 0; i < 2; ++i) us(i) = Hyper8::variable(u(i), 6 + i);
  glider_rk4_step<Hyper8>(glider_, wind_, dt_, substeps_, xs, us, xn);
  std::array<double, Hyper8::kPacked> packed{};
  for (int r = 0; r < 6; ++r) {
    const Hyper8& y = xn(r);
    x_next(r) = y.v;
    for (int c = 0; c < 6; ++c) a(r, c) = y.g[c];
    for (int c = 0; c < 2; ++c) b(r, c) = y.g[6 + c];
    const double l = lambda(r);
    for (int k = 0; k < Hyper8::kPacked; ++k) packed[k] += l * y.h[k];
  }
  int k = 0;
  for (int i = 0; i < 8; ++i) {
    for (int j = i; j < 8; ++j, ++k) {
      hessian(i, j) = packed[k];
      hessian(j, i) = packed[k];
    }
  }
}

void SoaringCostOptions::validate() const {
  const char* n = "SoaringCostOptions";
  auto finite = [&](const char* f, double v) {
    if (!std::isfinite(v)) fail(n, f, "finite", v);
  };
  finite("potential_weight", potential_weight);
  finite("kinetic_weight", kinetic_weight);
  finite("core_distance_weight_per_m2", core_distance_weight_per_m2);
  if (core_distance_weight_per_m2 < 0.0)
    fail(n, "core_distance_weight_per_m2", ">= 0", core_distance_weight_per_m2);
  finite("core_x_m", core_x_m);
  finite("core_y_m", core_y_m);
  for (int i = 0; i < 2; ++i) {
    finite("rate_weight", rate_weight(i));
    if (rate_weight(i) < 0.0) fail(n, "rate_weight", ">= 0", rate_weight(i));
  }
  finite("barrier_weight", barrier_weight);
  if (!(barrier_weight > 0.0)) fail(n, "barrier_weight", "> 0", barrier_weight);
  finite("airspeed_min_mps", airspeed_min_mps);
  finite("airspeed_max_mps", airspeed_max_mps);
  if (!(airspeed_min_mps > 0.0)) fail(n, "airspeed_min_mps", "> 0", airspeed_min_mps);
  if (!(airspeed_max_mps > airspeed_min_mps))
    fail(n, "airspeed_max_mps", "> airspeed_min_mps", airspeed_max_mps);
  if (!(flight_path_max_rad > 0.0 && flight_path_max_rad < 1.5707963267948966))
    fail(n, "flight_path_max_rad", "in (0, pi/2)", flight_path_max_rad);
  if (!(rate_max(0) > 0.0)) fail(n, "rate_max[0] (bank rate, rad/s)", "> 0", rate_max(0));
  if (!(rate_max(1) > 0.0)) fail(n, "rate_max[1] (CL rate, 1/s)", "> 0", rate_max(1));
  finite("rate_barrier_weight", rate_barrier_weight);
  if (!(rate_barrier_weight > 0.0)) fail(n, "rate_barrier_weight", "> 0", rate_barrier_weight);
}

SoaringStageProblem::SoaringStageProblem(GliderStepModel model, SoaringCostOptions cost,
                                         int horizon, const Eigen::Vector2d& control_lower,
                                         const Eigen::Vector2d& control_upper)
    : model_(std::move(model)),
      cost_(cost),
      horizon_(horizon),
      u_lower_(control_lower),
      u_upper_(control_upper) {
  cost_.validate();
  if (horizon_ < 1) fail("SoaringStageProblem", "horizon", ">= 1", horizon_);
  for (int i = 0; i < 2; ++i) {
    if (!(u_lower_(i) < u_upper_(i)))
      fail("SoaringStageProblem", "control_upper", "> control_lower", u_upper_(i));
  }
}

void SoaringStageProblem::set_initial_state(const GliderState6& x0, const GliderControl2& u_prev) {
  z0_.head<6>() = x0;
  z0_.tail<2>() = u_prev;
  h0_ = x0(kH);
  v0_ = x0(kV);
}

double SoaringStageProblem::energy_cost(const VectorX& z) const {
  const double g = model_.glider().gravity_mps2;
  const double dx = z(kX) - cost_.core_x_m, dy = z(kY) - cost_.core_y_m;
  return cost_.potential_weight * (h0_ - z(kH)) +
         cost_.kinetic_weight * (v0_ * v0_ - z(kV) * z(kV)) / (2.0 * g) +
         cost_.core_distance_weight_per_m2 * (dx * dx + dy * dy);
}

namespace {
// Eq 142 on (lo, hi) at v: its value f and, when d1 and d2 are given, its first two derivatives
// (the rollouts' costs skip them); false outside the domain. f is the same either way.
bool boundary_function(BarrierForm form, double c, double lo_bound, double hi_bound, double v,
                       double& f, double* d1 = nullptr, double* d2 = nullptr) {
  const double lo = v - lo_bound, hi = hi_bound - v;
  if (!(lo > 0.0) || !(hi > 0.0)) return false;
  if (form == BarrierForm::kInverse) {
    f = c / lo + c / hi;
    if (d1) {
      *d1 = -c / (lo * lo) + c / (hi * hi);
      *d2 = 2.0 * c / (lo * lo * lo) + 2.0 * c / (hi * hi * hi);
    }
  } else {
    f = -c * (std::log(lo) + std::log(hi));
    if (d1) {
      *d1 = -c / lo + c / hi;
      *d2 = c / (lo * lo) + c / (hi * hi);
    }
  }
  return true;
}
}  // namespace

double SoaringStageProblem::state_cost(const VectorX& z, VectorX* grad, MatrixXX* hess) const {
  const double v = z(kV);
  const double c = cost_.barrier_weight;
  const bool derivatives = grad || hess;
  double fb, d1 = 0.0, d2 = 0.0, fg, e1 = 0.0, e2 = 0.0;
  if (!boundary_function(cost_.barrier_form, c, cost_.airspeed_min_mps, cost_.airspeed_max_mps, v,
                         fb, derivatives ? &d1 : nullptr, &d2))
    return kInf;
  const double gm = cost_.flight_path_max_rad;
  if (!boundary_function(cost_.barrier_form, c, -gm, gm, z(kGamma), fg, derivatives ? &e1 : nullptr,
                         &e2))
    return kInf;
  const double g = model_.glider().gravity_mps2;
  const double wc = cost_.core_distance_weight_per_m2;
  if (grad) {
    grad->setZero();
    (*grad)(kX) = 2.0 * wc * (z(kX) - cost_.core_x_m);
    (*grad)(kY) = 2.0 * wc * (z(kY) - cost_.core_y_m);
    (*grad)(kH) = -cost_.potential_weight;
    (*grad)(kV) = -cost_.kinetic_weight * v / g + d1;
    (*grad)(kGamma) = e1;
  }
  if (hess) {
    hess->setZero();
    (*hess)(kX, kX) = 2.0 * wc;
    (*hess)(kY, kY) = 2.0 * wc;
    (*hess)(kV, kV) = -cost_.kinetic_weight / g + d2;
    (*hess)(kGamma, kGamma) = e2;
  }
  return energy_cost(z) + fb + fg;
}

namespace {
// The augmented-state value and Jacobian blocks of z = [x; u_prev] from the glider step's value xn
// (6) and Jacobians ax (6 x 6), bx (6 x 2): z_next = [xn; u], a = [ax 0; 0 0], b = [bx; I].
template <class Xn, class Ax, class Bx>
void augment_first_order(const Xn& xn, const Ax& ax, const Bx& bx,
                         const SoaringStageProblem::VectorU& u,
                         SoaringStageProblem::VectorX& z_next, SoaringStageProblem::MatrixXX& a,
                         SoaringStageProblem::MatrixXU& b) {
  z_next.head<6>() = xn;
  z_next.tail<2>() = u;
  a.setZero();
  a.topLeftCorner<6, 6>() = ax;
  b.topRows<6>() = bx;
  b.bottomRows<2>().setIdentity();
}
}  // namespace

void SoaringStageProblem::dynamics(int, const VectorX& z, const VectorU& u, VectorX& z_next) const {
  GliderState6 xn;
  model_.step(z.head<6>(), u, xn);
  z_next.head<6>() = xn;
  z_next.tail<2>() = u;
}

void SoaringStageProblem::dynamics_jacobian(int, const VectorX& z, const VectorU& u,
                                            VectorX& z_next, MatrixXX& a, MatrixXU& b) const {
  GliderState6 xn;
  Eigen::Matrix<double, 6, 6> ax;
  Eigen::Matrix<double, 6, 2> bx;
  model_.step_jacobian(z.head<6>(), u, xn, ax, bx);
  augment_first_order(xn, ax, bx, u, z_next, a, b);
}

void SoaringStageProblem::dynamics_hessian(int, const VectorX& z, const VectorU& u,
                                           const VectorX& lambda, VectorX& z_next, MatrixXX& a,
                                           MatrixXU& b, MatrixXX& hxx, MatrixUX& hux,
                                           MatrixUU& huu) const {
  GliderState6 xn;
  Eigen::Matrix<double, 6, 6> ax;
  Eigen::Matrix<double, 6, 2> bx;
  Eigen::Matrix<double, 8, 8> h;
  model_.step_hessian(z.head<6>(), u, lambda.head<6>(), xn, ax, bx, h);
  augment(xn, ax, bx, h, u, z_next, a, b, hxx, hux, huu);
}

void SoaringStageProblem::augment(const GliderState6& xn, const Eigen::Matrix<double, 6, 6>& ax,
                                  const Eigen::Matrix<double, 6, 2>& bx,
                                  const Eigen::Matrix<double, 8, 8>& h, const VectorU& u,
                                  VectorX& z_next, MatrixXX& a, MatrixXU& b, MatrixXX& hxx,
                                  MatrixUX& hux, MatrixUU& huu) {
  augment_first_order(xn, ax, bx, u, z_next, a, b);
  augment_hessian(h, hxx, hux, huu);
}

void SoaringStageProblem::augment_hessian(const Eigen::Matrix<double, 8, 8>& h, MatrixXX& hxx,
                                          MatrixUX& hux, MatrixUU& huu) {
  hxx.setZero();
  hxx.topLeftCorner<6, 6>() = h.topLeftCorner<6, 6>();
  hux.setZero();
  hux.leftCols<6>() = h.block<2, 6>(6, 0);
  huu = h.block<2, 2>(6, 6);
}

namespace {
struct SoaringStageWorkspace : StageWorkspace {
  GliderStepModel::Forward forward;
  GliderControl2 u = GliderControl2::Zero();
};
}  // namespace

std::unique_ptr<StageWorkspace> SoaringStageProblem::make_stage_workspace() const {
  if (model_.substeps() > GliderStepModel::kMaxAnalyticSubsteps) return nullptr;
  // Default-initialized, not value-initialized: the workspace is written by dynamics_forward()
  // before it is read, and zeroing its 35 KB (room for kMaxAnalyticSubsteps) would touch every
  // page.
  return std::make_unique_for_overwrite<SoaringStageWorkspace>();
}

void SoaringStageProblem::dynamics_forward(int, const VectorX& z, const VectorU& u,
                                           StageWorkspace& w) const {
  auto& ws = static_cast<SoaringStageWorkspace&>(w);
  model_.step_forward(z.head<6>(), u, ws.forward);
  ws.u = u;
}

void SoaringStageProblem::dynamics_jacobian_from(int, const StageWorkspace& w, VectorX& z_next,
                                                 MatrixXX& a, MatrixXU& b) const {
  const auto& ws = static_cast<const SoaringStageWorkspace&>(w);
  GliderState6 xn;
  Eigen::Matrix<double, 6, 6> ax;
  Eigen::Matrix<double, 6, 2> bx;
  from_forward(ws.forward, 0, xn, ax, bx);
  augment_first_order(xn, ax, bx, ws.u, z_next, a, b);
}

#if defined(UPDRAFT_HAVE_GLIDER_LANES)
namespace {
using lanes::D;
using lanes::kLanes;
struct SoaringBatchWorkspace : StageWorkspace {
  StepKernelForward<D> forward;
};
}  // namespace

int SoaringStageProblem::batch_width() const {
  return model_.substeps() <= GliderStepModel::kMaxAnalyticSubsteps ? kLanes : 1;
}

std::unique_ptr<StageWorkspace> SoaringStageProblem::make_batch_workspace() const {
  if (batch_width() == 1) return nullptr;
  // The part a step of substeps() sub-steps uses (a quarter of the 280 KB for one) is zeroed, the
  // room for kMaxSubsteps left untouched: the pages in use are faulted in here, on the thread that
  // makes the workspace (the Riccati SQP's worker makes its groups' at its start, off the solver's
  // thread), not at the first forward sweep inside a timed iteration.
  auto w = std::make_unique_for_overwrite<SoaringBatchWorkspace>();
  StepKernelForward<D>& f = w->forward;
  static_assert(std::is_trivially_copyable_v<StepKernelForward<D>>);
  const std::size_t points = 4 * static_cast<std::size_t>(model_.substeps());
  std::memset(static_cast<void*>(f.points), 0, points * sizeof(f.points[0]));
  std::memset(static_cast<void*>(f.point_sensitivity), 0, points * sizeof(f.point_sensitivity[0]));
  std::memset(static_cast<void*>(f.x_next), 0, sizeof(f.x_next));
  std::memset(static_cast<void*>(f.step_jacobian), 0, sizeof(f.step_jacobian));
  return w;
}

void SoaringStageProblem::dynamics_forward_batch(int, int count, const VectorX* x, const VectorU* u,
                                                 StageWorkspace& w, MatrixXX* const* a,
                                                 MatrixXU* const* b) const {
  auto& ws = static_cast<SoaringBatchWorkspace&>(w);
  // Lanes past count repeat the last stage (finite values, results unused).
  D xl[6], ul[2];
  for (int l = 0; l < kLanes; ++l) {
    const int k = std::min(l, count - 1);
    for (int r = 0; r < 6; ++r) xl[r][l] = x[k](r);
    for (int r = 0; r < 2; ++r) ul[r][l] = u[k](r);
  }
  step_kernel_forward(model_.glider(), model_.wind(), model_.dt(), model_.substeps(), xl, ul,
                      ws.forward);
  for (int k = 0; k < count; ++k) {
    GliderState6 xn;
    Eigen::Matrix<double, 6, 6> ax;
    Eigen::Matrix<double, 6, 2> bx;
    from_forward(ws.forward, k, xn, ax, bx);
    VectorX zn;
    augment_first_order(xn, ax, bx, u[k], zn, *a[k], *b[k]);
  }
}

void SoaringStageProblem::dynamics_hessian_batch(int, int count, const StageWorkspace& w,
                                                 const VectorX* lambda, MatrixXX* hxx,
                                                 MatrixUX* hux, MatrixUU* huu) const {
  const auto& ws = static_cast<const SoaringBatchWorkspace&>(w);
  D lam[6], h[8][8];
  for (int l = 0; l < kLanes; ++l) {
    const int k = std::min(l, count - 1);
    for (int r = 0; r < 6; ++r) lam[r][l] = lambda[k](r);
  }
  step_kernel_hessian(model_.dt(), model_.substeps(), ws.forward, lam, h);
  for (int k = 0; k < count; ++k) augment_hessian(hessian_lane(h, k), hxx[k], hux[k], huu[k]);
}
#else
int SoaringStageProblem::batch_width() const { return 1; }
std::unique_ptr<StageWorkspace> SoaringStageProblem::make_batch_workspace() const {
  return nullptr;
}
void SoaringStageProblem::dynamics_forward_batch(int, int, const VectorX*, const VectorU*,
                                                 StageWorkspace&, MatrixXX* const*,
                                                 MatrixXU* const*) const {}
void SoaringStageProblem::dynamics_hessian_batch(int, int, const StageWorkspace&, const VectorX*,
                                                 MatrixXX*, MatrixUX*, MatrixUU*) const {}
#endif

void SoaringStageProblem::dynamics_hessian_from(int, const StageWorkspace& w, const VectorX& lambda,
                                                VectorX& z_next, MatrixXX& a, MatrixXU& b,
                                                MatrixXX& hxx, MatrixUX& hux, MatrixUU& huu) const {
  const auto& ws = static_cast<const SoaringStageWorkspace&>(w);
  GliderState6 xn;
  Eigen::Matrix<double, 6, 6> ax;
  Eigen::Matrix<double, 6, 2> bx;
  Eigen::Matrix<double, 8, 8> h;
  model_.step_hessian_from(ws.forward, lambda.head<6>(), xn, ax, bx, h);
  augment(xn, ax, bx, h, ws.u, z_next, a, b, hxx, hux, huu);
}

bool SoaringStageProblem::add_rate_terms(const VectorU& du, double& l, Eigen::Vector2d* g,
                                         Eigen::Vector2d* h) const {
  const double dt = model_.dt();
  const bool inverse = cost_.barrier_form == BarrierForm::kInverse;
  for (int j = 0; j < 2; ++j) {
    const double rmax = cost_.rate_max(j);
    if (!std::isfinite(rmax)) continue;
    // R on s = r / r_max: c_r / (1 + s) = (c_r r_max) / (r + r_max) for kInverse; for kLog
    // -c_r log(1 + s) = -c_r log(r + r_max) + c_r log(r_max). The domain test is on r itself, so
    // that a finite R means |fl(du) / dt| < r_max exactly.
    const double c = inverse ? cost_.rate_barrier_weight * rmax : cost_.rate_barrier_weight;
    const double r = du(j) / dt;
    double f, d1 = 0.0, d2 = 0.0;
    if (!boundary_function(cost_.barrier_form, c, -rmax, rmax, r, f, g ? &d1 : nullptr, &d2))
      return false;
    if (!inverse) f += 2.0 * c * std::log(rmax);
    l += f;
    if (g) {
      (*g)(j) += d1 / dt;
      (*h)(j) += d2 / (dt * dt);
    }
  }
  return true;
}

double SoaringStageProblem::control_cost(const VectorX& z, const VectorU& u, VectorX* lx,
                                         VectorU* lu, MatrixXX* lxx, MatrixUX* lux,
                                         MatrixUU* luu) const {
  const VectorU du = u - z.tail<2>();
  const Eigen::Vector2d& d = cost_.rate_weight;
  double l = 0.5 * du.dot(d.cwiseProduct(du));
  if (!lu) return add_rate_terms(du, l, nullptr, nullptr) ? l : kInf;
  // With respect to u: gradient g and diagonal Hessian h of 0.5 du' D du + R.
  Eigen::Vector2d g = d.cwiseProduct(du), h = d;
  if (!add_rate_terms(du, l, &g, &h)) return kInf;
  // Functions of du = u - C z: d/du = g, d/dz = -C' g; second: diag(h), C' diag(h) C, -diag(h) C.
  *lu = g;
  lx->tail<2>() -= g;
  (*lxx)(6, 6) += h(0);
  (*lxx)(7, 7) += h(1);
  luu->setZero();
  (*luu)(0, 0) = h(0);
  (*luu)(1, 1) = h(1);
  lux->setZero();
  (*lux)(0, 6) = -h(0);
  (*lux)(1, 7) = -h(1);
  return l;
}

double SoaringStageProblem::rate_cost(const VectorU& u, const VectorU& u_prev) const {
  double l = 0.0;
  return add_rate_terms(u - u_prev, l, nullptr, nullptr) ? l : kInf;
}

SoaringStageProblem::VectorU SoaringStageProblem::rate_limited(const VectorU& u,
                                                               const VectorU& u_prev) const {
  VectorU out = u;
  const double dt = model_.dt();
  for (int j = 0; j < 2; ++j) {
    const double rmax = cost_.rate_max(j);
    if (std::isfinite(rmax)) {
      const double r = (u(j) - u_prev(j)) / dt;
      // The domain test of boundary_function.
      if (!(r - (-rmax) > 0.0) || !(rmax - r > 0.0)) {
        const double step = (1.0 - kRateMargin) * rmax * dt;
        out(j) = r > 0.0 ? u_prev(j) + step : u_prev(j) - step;
      }
    }
    out(j) = std::clamp(out(j), u_lower_(j), u_upper_(j));
  }
  return out;
}

double SoaringStageProblem::stage_cost(int i, const VectorX& z, const VectorU& u) const {
  double l = control_cost(z, u, nullptr, nullptr, nullptr, nullptr, nullptr);
  if (i >= 1 && std::isfinite(l)) l += state_cost(z, nullptr, nullptr);
  return l;
}

double SoaringStageProblem::stage_cost_derivatives(int i, const VectorX& z, const VectorU& u,
                                                   VectorX& lx, VectorU& lu, MatrixXX& lxx,
                                                   MatrixUX& lux, MatrixUU& luu) const {
  double e = 0.0;
  if (i >= 1) {
    e = state_cost(z, &lx, &lxx);
  } else {
    lx.setZero();
    lxx.setZero();
  }
  const double l = control_cost(z, u, &lx, &lu, &lxx, &lux, &luu);
  return l + e;
}

double SoaringStageProblem::terminal_cost(const VectorX& z) const {
  return state_cost(z, nullptr, nullptr);
}

double SoaringStageProblem::terminal_cost_derivatives(const VectorX& z, VectorX& lx,
                                                      MatrixXX& lxx) const {
  return state_cost(z, &lx, &lxx);
}

SoaringCostOptions soaring_cost_options(const Scenario& s) {
  if (s.kind != ScenarioKind::kRecedingHorizon) {
    throw ScenarioError(s.source + ": kind: must be receding_horizon, got " + to_string(s.kind));
  }
  const RecedingHorizonSpec& rh = s.receding_horizon;
  SoaringCostOptions c;
  c.potential_weight = rh.potential_weight;
  c.kinetic_weight = rh.kinetic_weight;
  c.core_distance_weight_per_m2 = rh.core_distance_weight_per_m2;
  c.rate_weight = rh.rate_weight;
  c.barrier_weight = rh.barrier_weight;
  c.airspeed_min_mps = s.airspeed_min_mps;
  c.airspeed_max_mps = s.airspeed_max_mps;
  // [bounds] gives symmetric rate bounds (lower = -upper); hold the tighter side if not.
  c.rate_max =
      s.control_rate_bounds.upper.head<2>().cwiseMin(-s.control_rate_bounds.lower.head<2>());
  c.rate_barrier_weight = rh.rate_barrier_weight;
  // The thermal core: the first thermal component's centre (origin if there is none).
  for (const WindComponent& w : s.wind.components()) {
    if (const auto* ct = std::get_if<CosineThermal>(&w)) {
      c.core_x_m = ct->x_center_m;
      c.core_y_m = ct->y_center_m;
      break;
    }
    if (const auto* at = std::get_if<AllenThermal>(&w)) {
      c.core_x_m = at->x_center_m;
      c.core_y_m = at->y_center_m;
      break;
    }
  }
  return c;
}

std::unique_ptr<SoaringStageProblem> make_soaring_problem(const Scenario& s) {
  const SoaringCostOptions cost = soaring_cost_options(s);
  const RecedingHorizonSpec& rh = s.receding_horizon;
  const WindField wind =
      rh.model_wind_smoothing_m > 0.0 ? with_smoothing(s.wind, rh.model_wind_smoothing_m) : s.wind;
  GliderStepModel model(s.glider, wind, rh.update_interval_s, 1);
  const Eigen::Vector2d lo = s.control_bounds.lower.head<2>();
  const Eigen::Vector2d hi = s.control_bounds.upper.head<2>();
  auto p = std::make_unique<SoaringStageProblem>(std::move(model), cost, rh.steps, lo, hi);
  p->set_initial_state(rh.start_state.head<6>(), rh.guess_controls);
  return p;
}

}  // namespace updraft
