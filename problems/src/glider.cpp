#include "updraft/problems/glider.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace updraft {

void GliderParameters::validate() const {
  auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || !(v > 0.0)) {
      std::ostringstream os;
      os << "GliderParameters." << name << " must be finite and > 0, got " << v;
      throw std::invalid_argument(os.str());
    }
  };
  positive(mass_kg, "mass_kg");
  positive(wing_area_m2, "wing_area_m2");
  positive(cd0, "cd0");
  positive(lift_to_drag_max, "lift_to_drag_max");
  positive(air_density_kgpm3, "air_density_kgpm3");
  positive(gravity_mps2, "gravity_mps2");
}

GliderEnergy glider_energy(const GliderParameters& g, const WindField& wind, double t,
                           const Eigen::Matrix<double, 6, 1>& x,
                           const Eigen::Matrix<double, 2, 1>& u) {
  const double V = x(kV);
  const double cg = std::cos(x(kGamma)), sg = std::sin(x(kGamma));
  const Eigen::Vector3d e(cg * std::cos(x(kPsi)), cg * std::sin(x(kPsi)), sg);
  const WindSample<double> w = wind.evaluate<double>(x.head<3>(), t);
  const Eigen::Vector3d rdot = V * e + w.velocity;
  const Eigen::Vector3d wdot = w.jacobian * rdot + w.time_derivative;
  const double drag = 0.5 * g.air_density_kgpm3 * V * V * g.wing_area_m2 *
                      (g.cd0 + g.induced_drag_factor() * u(kCL) * u(kCL));
  GliderEnergy out;
  out.energy = g.gravity_mps2 * x(kH) + 0.5 * V * V;
  out.rate_by_identity =
      -drag * V / g.mass_kg + g.gravity_mps2 * w.velocity(2) - V * wdot.dot(e);
  return out;
}

const std::vector<std::string>& glider_state_names() {
  static const std::vector<std::string> names{"x", "y", "h", "V", "gamma", "psi"};
  return names;
}

const std::vector<std::string>& glider_control_names() {
  static const std::vector<std::string> names{"phi", "CL"};
  return names;
}

}  // namespace updraft

namespace updraft {

void glider_dynamics_jacobian(const GliderParameters& g, const WindField& wind, double t,
                              const Eigen::Matrix<double, 6, 1>& x,
                              const Eigen::Matrix<double, 2, 1>& u,
                              Eigen::Ref<Eigen::Matrix<double, 6, 1>> xdot,
                              Eigen::Ref<Eigen::Matrix<double, 6, 9>> jac) {
  using J4 = Jet<4>;
  using Vec3 = Eigen::Vector3d;
  // Wind, its Jacobian and time derivative, each with derivatives in (x, y, h, t).
  const Eigen::Matrix<J4, 3, 1> rj(make_variable<4>(x(0), 0), make_variable<4>(x(1), 1),
                                   make_variable<4>(x(2), 2));
  const WindSample<J4> ws = wind.evaluate<J4>(rj, make_variable<4>(t, 3));
  Vec3 w, wt;
  Eigen::Matrix3d jw;
  for (int i = 0; i < 3; ++i) {
    w(i) = ws.velocity(i).value();
    wt(i) = ws.time_derivative(i).value();
    for (int j = 0; j < 3; ++j) jw(i, j) = ws.jacobian(i, j).value();
  }

  const double V = x(kV), cg = std::cos(x(kGamma)), sg = std::sin(x(kGamma));
  const double cp = std::cos(x(kPsi)), sp = std::sin(x(kPsi));
  const double cphi = std::cos(u(kPhi)), sphi = std::sin(u(kPhi)), cl = u(kCL);
  const Vec3 e(cg * cp, cg * sp, sg);
  const Vec3 e_gamma(-sg * cp, -sg * sp, cg);
  const Vec3 e_psi(-cg * sp, cg * cp, 0.0);
  const Vec3 bvec(-sp, cp, 0.0);
  const Vec3 rdot = V * e + w;
  const Vec3 wdot = jw * rdot + wt;

  // d(rdot)/d(r, t) and d(wdot)/d(r, t) (3 x 4).
  Eigen::Matrix<double, 3, 4> drdot;
  drdot.leftCols<3>() = jw;
  drdot.col(3) = wt;
  Eigen::Matrix<double, 3, 4> dwdot = jw * drdot;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) dwdot.row(i) += rdot(j) * ws.jacobian(i, j).derivatives().transpose();
    dwdot.row(i) += ws.time_derivative(i).derivatives().transpose();
  }

  const double k = g.induced_drag_factor(), gr = g.gravity_mps2;
  const double qs_m = 0.5 * g.air_density_kgpm3 * g.wing_area_m2 * V * V / g.mass_kg;
  const double lift = qs_m * cl, drag = qs_m * (g.cd0 + k * cl * cl);
  const double n_gamma = lift * cphi - gr * cg - wdot.dot(e_gamma);
  const double n_psi = lift * sphi - wdot.dot(bvec);

  xdot.head<3>() = rdot;
  xdot(kV) = -drag - gr * sg - wdot.dot(e);
  xdot(kGamma) = n_gamma / V;
  xdot(kPsi) = n_psi / (V * cg);

  // Columns of z = [t, x, y, h, V, gamma, psi, phi, CL].
  constexpr int ct = 0, cx = 1, cV = 4, cgam = 5, cpsi = 6, cphi_col = 7, ccl = 8;
  jac.setZero();
  // Position rows.
  jac.block<3, 3>(0, cx) = jw;
  jac.block<3, 1>(0, ct) = wt;
  jac.block<3, 1>(0, cV) = e;
  jac.block<3, 1>(0, cgam) = V * e_gamma;
  jac.block<3, 1>(0, cpsi) = V * e_psi;

  // d(wdot)/ds for every column s.
  Eigen::Matrix<double, 3, 9> dw = Eigen::Matrix<double, 3, 9>::Zero();
  dw.col(ct) = dwdot.col(3);
  dw.block<3, 3>(0, cx) = dwdot.leftCols<3>();
  dw.col(cV) = jw * e;
  dw.col(cgam) = V * (jw * e_gamma);
  dw.col(cpsi) = V * (jw * e_psi);

  Eigen::Matrix<double, 1, 9> dlift = Eigen::Matrix<double, 1, 9>::Zero();
  Eigen::Matrix<double, 1, 9> ddrag = Eigen::Matrix<double, 1, 9>::Zero();
  dlift(cV) = 2.0 * lift / V;
  dlift(ccl) = qs_m;
  ddrag(cV) = 2.0 * drag / V;
  ddrag(ccl) = 2.0 * qs_m * k * cl;

  // V row: -D/m - g sin(gamma) - wdot . e
  jac.row(kV) = -ddrag - e.transpose() * dw;
  jac(kV, cgam) += -gr * cg - wdot.dot(e_gamma);
  jac(kV, cpsi) += -wdot.dot(e_psi);

  // gamma row: N_gamma / V
  Eigen::Matrix<double, 1, 9> dn_gamma = cphi * dlift - e_gamma.transpose() * dw;
  dn_gamma(cphi_col) += -lift * sphi;
  dn_gamma(cgam) += gr * sg + wdot.dot(e);  // d(e_gamma)/d(gamma) = -e
  dn_gamma(cpsi) += -wdot.dot(Vec3(sg * sp, -sg * cp, 0.0));
  jac.row(kGamma) = dn_gamma / V;
  jac(kGamma, cV) += -n_gamma / (V * V);

  // psi row: N_psi / (V cos(gamma))
  Eigen::Matrix<double, 1, 9> dn_psi = sphi * dlift - bvec.transpose() * dw;
  dn_psi(cphi_col) += lift * cphi;
  dn_psi(cpsi) += -wdot.dot(Vec3(-cp, -sp, 0.0));
  const double vc = V * cg;
  jac.row(kPsi) = dn_psi / vc;
  jac(kPsi, cV) += -n_psi / (V * vc);
  jac(kPsi, cgam) += n_psi * sg / (vc * cg);
}

void ClosedCycleOcp::dynamics_jacobian(double t, const ConstVectorRef& x, const ConstVectorRef& u,
                                       const ConstVectorRef& p, VectorRef xdot,
                                       MatrixRef jacobian) const {
  Eigen::Matrix<double, 6, 1> xd;
  Eigen::Matrix<double, 6, 9> j;
  glider_dynamics_jacobian(model().glider, model().wind, t, x, u, xd, j);
  xdot = xd;
  jacobian = j;
}

}  // namespace updraft
