// 6DOF glider: validation, the OCP factory and the steady-glide trim.

// AutoDiffOcp<SixDofModel> is instantiated here once. Its boundary-point Hessians seed
// Jet2<31> vectors (2 nx + 2 nu + 1 = 31 variables), larger than Eigen's default 128 KB limit
// for one fixed-size object on the stack; they are only built when a solver asks for them.
#define EIGEN_STACK_ALLOCATION_LIMIT 0

#include "updraft/problems/sixdof.hpp"

#include <Eigen/LU>
#include <cmath>
#include <stdexcept>
#include <string>

namespace updraft {

namespace {

[[noreturn]] void fail(const char* field, const std::string& requirement, double value) {
  throw std::invalid_argument(std::string("sixdof: ") + field + " must be " + requirement +
                              ", got " + wind_detail::format_value(value));
}
void require_finite(const char* field, double v) {
  if (!std::isfinite(v)) fail(field, "finite", v);
}
void require_positive(const char* field, double v) {
  require_finite(field, v);
  if (!(v > 0.0)) fail(field, "> 0", v);
}
void require_negative(const char* field, double v) {
  require_finite(field, v);
  if (!(v < 0.0)) fail(field, "< 0 (stability)", v);
}

}  // namespace

const std::array<SixDofCoefficient, 24>& sixdof_aero_coefficients() {
  using A = SixDofAerodynamics;
  static const std::array<SixDofCoefficient, 24> all = {{
      {"lift_0", &A::lift_0},
      {"lift_alpha", &A::lift_alpha},
      {"lift_q", &A::lift_q},
      {"lift_flap", &A::lift_flap},
      {"lift_elevator", &A::lift_elevator},
      {"drag_0", &A::drag_0},
      {"drag_induced", &A::drag_induced},
      {"drag_flap2", &A::drag_flap2},
      {"side_beta", &A::side_beta},
      {"side_p", &A::side_p},
      {"side_r", &A::side_r},
      {"roll_beta", &A::roll_beta},
      {"roll_p", &A::roll_p},
      {"roll_r", &A::roll_r},
      {"roll_aileron", &A::roll_aileron},
      {"pitch_0", &A::pitch_0},
      {"pitch_alpha", &A::pitch_alpha},
      {"pitch_q", &A::pitch_q},
      {"pitch_flap", &A::pitch_flap},
      {"pitch_elevator", &A::pitch_elevator},
      {"yaw_beta", &A::yaw_beta},
      {"yaw_p", &A::yaw_p},
      {"yaw_r", &A::yaw_r},
      {"yaw_aileron", &A::yaw_aileron},
  }};
  return all;
}

const std::array<SixDofBodyAxisCoefficient, 10>& sixdof_body_axis_coefficients() {
  using B = SixDofBodyAxisForces;
  static const std::array<SixDofBodyAxisCoefficient, 10> all = {{
      {"x_0", &B::x_0},
      {"x_alpha", &B::x_alpha},
      {"x_q", &B::x_q},
      {"x_flap", &B::x_flap},
      {"x_elevator", &B::x_elevator},
      {"z_0", &B::z_0},
      {"z_alpha", &B::z_alpha},
      {"z_q", &B::z_q},
      {"z_flap", &B::z_flap},
      {"z_elevator", &B::z_elevator},
  }};
  return all;
}

void SixDofAerodynamics::validate() const {
  for (const SixDofCoefficient& c : sixdof_aero_coefficients()) {
    require_finite(("aero." + std::string(c.name)).c_str(), this->*c.member);
  }
  require_positive("aero.drag_0", drag_0);
  require_positive("aero.drag_induced", drag_induced);
  require_negative("aero.pitch_alpha", pitch_alpha);
  require_negative("aero.pitch_q", pitch_q);
  require_negative("aero.roll_p", roll_p);
  require_negative("aero.yaw_r", yaw_r);
  require_positive("aero.yaw_beta", yaw_beta);
  if (force_model == SixDofForceModel::kBodyAxisLinear) {
    for (const SixDofBodyAxisCoefficient& c : sixdof_body_axis_coefficients()) {
      require_finite(("aero.body_axis." + std::string(c.name)).c_str(), body_axis.*c.member);
    }
    require_negative("aero.body_axis.z_alpha", body_axis.z_alpha);
  }
}

void SixDofParameters::validate() const {
  require_positive("mass_kg", mass_kg);
  require_positive("ixx_kgm2", ixx_kgm2);
  require_positive("iyy_kgm2", iyy_kgm2);
  require_positive("izz_kgm2", izz_kgm2);
  require_positive("span_m", span_m);
  require_positive("wing_area_m2", wing_area_m2);
  require_positive("chord_m", chord_m);
  require_positive("air_density_kgpm3", air_density_kgpm3);
  require_positive("gravity_mps2", gravity_mps2);
  require_positive("deflection_max_rad", deflection_max_rad);
  aero.validate();
}

void TrimOptions::validate() const {
  require_positive("trim.airspeed_mps", airspeed_mps);
  require_finite("trim.flap_rad", flap_rad);
  require_positive("trim.tolerance", tolerance);
  if (max_iterations <= 0) fail("trim.max_iterations", "> 0", max_iterations);
}

const std::vector<std::string>& sixdof_state_names() {
  static const std::vector<std::string> names = {"x", "y", "h", "psi", "theta", "phi",
                                                 "u", "v", "w", "p",   "q",     "r"};
  return names;
}

const std::vector<std::string>& sixdof_control_names() {
  static const std::vector<std::string> names = {"aileron", "flap", "elevator"};
  return names;
}

template class AutoDiffOcp<SixDofModel>;

std::unique_ptr<Ocp> make_sixdof_ocp(const SixDofParameters& glider, const WindField& wind,
                                     const SixDofState& x0, double tf) {
  glider.validate();
  wind.validate();
  if (!x0.allFinite()) throw std::invalid_argument("sixdof: initial state must be finite");
  if (!(std::isfinite(tf) && tf > 0.0)) fail("tf", "> 0", tf);
  OcpInfo info;
  info.name = "sixdof glider";
  info.state_names = sixdof_state_names();
  info.control_names = sixdof_control_names();
  info.state_bounds = Bounds::unbounded(12);
  info.initial_state_bounds = Bounds::fixed(x0);
  info.control_bounds.lower = Vector::Constant(3, -glider.deflection_max_rad);
  info.control_bounds.upper = Vector::Constant(3, glider.deflection_max_rad);
  info.control_rate_bounds = Bounds::unbounded(3);
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = Bounds::unbounded(0);
  info.path_bounds = Bounds::unbounded(0);
  info.tf_lower = info.tf_upper = tf;
  return std::make_unique<SixDofOcp>(SixDofModel{glider, wind}, std::move(info));
}

namespace {

// The steady-glide residual (udot, wdot, qdot) for z = (alpha, gamma, elevator) in still air.
template <class T>
Eigen::Matrix<T, 3, 1> trim_residual(const SixDofParameters& g, const WindField& still,
                                     double airspeed, double flap,
                                     const Eigen::Matrix<T, 3, 1>& z) {
  using std::cos;
  using std::sin;
  Eigen::Matrix<T, 12, 1> x;
  for (int i = 0; i < 12; ++i) x(i) = z(0) * 0.0;
  x(sixdof::kTheta) = z(0) + z(1);
  x(sixdof::kU) = airspeed * cos(z(0));
  x(sixdof::kW) = airspeed * sin(z(0));
  Eigen::Matrix<T, 3, 1> d;
  d << z(0) * 0.0, z(0) * 0.0 + flap, z(2);
  Eigen::Matrix<T, 12, 1> f;
  sixdof_dynamics<T>(g, still, z(0) * 0.0, x, d, f);
  Eigen::Matrix<T, 3, 1> r;
  r << f(sixdof::kU), f(sixdof::kW), f(sixdof::kQ);
  return r;
}

}  // namespace

TrimResult trim_sixdof(const SixDofParameters& glider, const TrimOptions& options) {
  glider.validate();
  options.validate();
  const WindField still;
  using J = Jet<3>;
  // Start from the lift needed for level flight and a small glide angle.
  const double qs = 0.5 * glider.air_density_kgpm3 * options.airspeed_mps * options.airspeed_mps *
                    glider.wing_area_m2;
  const double cl_level = glider.mass_kg * glider.gravity_mps2 / qs;
  Eigen::Vector3d z((cl_level - glider.aero.lift_0) / glider.aero.lift_alpha, -0.1, 0.0);
  TrimResult out;
  for (int it = 0; it <= options.max_iterations; ++it) {
    Eigen::Matrix<J, 3, 1> zj;
    for (int i = 0; i < 3; ++i) zj(i) = make_variable<3>(z(i), i);
    const Eigen::Matrix<J, 3, 1> rj =
        trim_residual<J>(glider, still, options.airspeed_mps, options.flap_rad, zj);
    Eigen::Vector3d r;
    Eigen::Matrix3d jac;
    for (int i = 0; i < 3; ++i) {
      r(i) = rj(i).value();
      jac.row(i) = rj(i).derivatives().transpose();
    }
    out.residual = r.cwiseAbs().maxCoeff();
    out.iterations = it;
    if (!std::isfinite(out.residual)) break;
    if (out.residual <= options.tolerance) {
      out.alpha_rad = z(0);
      out.gamma_rad = z(1);
      out.state.setZero();
      out.state(sixdof::kTheta) = z(0) + z(1);
      out.state(sixdof::kU) = options.airspeed_mps * std::cos(z(0));
      out.state(sixdof::kW) = options.airspeed_mps * std::sin(z(0));
      out.control << 0.0, options.flap_rad, z(2);
      out.sink_rate_mps = -options.airspeed_mps * std::sin(z(1));
      double cx = 0.0, cz = 0.0;
      sixdof_detail::force_coefficients<double>(glider.aero, z(0), 0.0, options.flap_rad, z(2), cx,
                                                cz);
      out.lift_coefficient = cx * std::sin(z(0)) - cz * std::cos(z(0));
      out.lift_to_drag = 1.0 / std::tan(-z(1));
      return out;
    }
    z -= jac.partialPivLu().solve(r);
  }
  throw std::runtime_error("sixdof trim: Newton did not converge at airspeed " +
                           wind_detail::format_value(options.airspeed_mps) + " m/s (residual " +
                           wind_detail::format_value(out.residual) + ")");
}

const char* sixdof_force_model_name(SixDofForceModel model) {
  return model == SixDofForceModel::kBodyAxisLinear ? "body_axis_linear" : "drag_polar";
}

SixDofBodyAxisForces linearize_body_axis_forces(const SixDofAerodynamics& polar, double alpha_rad,
                                                double flap_rad, double elevator_rad) {
  using J = Jet<4>;
  const J alpha = make_variable<4>(alpha_rad, 0), qh = make_variable<4>(0.0, 1),
          flap = make_variable<4>(flap_rad, 2), elevator = make_variable<4>(elevator_rad, 3);
  J cx, cz;
  sixdof_detail::polar_force_coefficients<J>(polar, alpha, qh, flap, elevator, cx, cz);
  SixDofBodyAxisForces b;
  b.x_alpha = cx.derivatives()(0);
  b.x_q = cx.derivatives()(1);
  b.x_flap = cx.derivatives()(2);
  b.x_elevator = cx.derivatives()(3);
  b.x_0 = cx.value() - b.x_alpha * alpha_rad - b.x_flap * flap_rad - b.x_elevator * elevator_rad;
  b.z_alpha = cz.derivatives()(0);
  b.z_q = cz.derivatives()(1);
  b.z_flap = cz.derivatives()(2);
  b.z_elevator = cz.derivatives()(3);
  b.z_0 = cz.value() - b.z_alpha * alpha_rad - b.z_flap * flap_rad - b.z_elevator * elevator_rad;
  return b;
}

SixDofParameters with_body_axis_forces(const SixDofParameters& glider, const TrimOptions& at) {
  if (glider.aero.force_model != SixDofForceModel::kDragPolar) {
    throw std::invalid_argument(
        "sixdof: with_body_axis_forces needs a glider with the drag-polar force model");
  }
  const TrimResult trim = trim_sixdof(glider, at);
  SixDofParameters out = glider;
  out.aero.body_axis = linearize_body_axis_forces(
      glider.aero, trim.alpha_rad, trim.control(sixdof::kFlap), trim.control(sixdof::kElevator));
  out.aero.force_model = SixDofForceModel::kBodyAxisLinear;
  return out;
}

}  // namespace updraft
