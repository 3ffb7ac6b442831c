#include "updraft/problems/glider.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <variant>

#include "updraft/core/hyper_dual.hpp"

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

// ---------------------------------------------------------------------------------------------
// GliderPointDerivatives: the analytic Hessian of mu' f.
//
// Notation: y = (V, gamma, psi), e(gamma, psi) the air-relative unit vector, e_g = de/dgamma,
// e_p = de/dpsi, b = (-sin psi, cos psi, 0) (so e_p = cos(gamma) b), c0 = rho S / (2 m),
// J(r) = dW/dr (the wind model's analytic Jacobian), rdot = V e + W(r), m = J rdot (= Wdot, steady
// wind). Then
//   f_r = rdot,  f_V = -c0 V^2 (CD0 + k CL^2) - g sin(gamma) - m.e,
//   f_gamma = (c0 V^2 CL cos(phi) - g cos(gamma) - m.e_g) / V,
//   f_psi = (c0 V^2 CL sin(phi) - m.b) / (V cos(gamma)),
// and mu' f = A(y, phi, CL) + mu_r.W(r) - a(y).m(r, y) with
//   A = V mu_r.e - mu_V c0 V^2 (CD0 + k CL^2) - mu_V g sin(gamma)
//       + mu_gamma (c0 V CL cos(phi) - g cos(gamma) / V) + mu_psi c0 V CL sin(phi) / cos(gamma),
//   a = mu_V e + (mu_gamma / V) e_g + (mu_psi / (V cos(gamma))) b.
// A and a are differentiated by hand. For the product a.m:
//   H(a.m) = sum_k a_k H(m_k) + sum_k m_k H(a_k) + Da' Dm + Dm' Da,
// where a depends on y only and m_k = sum_j J_kj(r) rdot_j(r, y) is bilinear in (J, rdot), so with
// s_j = sum_k a_k J_kj (a frozen) and G(l, j) = ds_j/dr_l:
//   rr: sum_j rdot_j H_rr(s_j) + G dW/dr + (G dW/dr)' + sum_j (J'a)_j H_rr(W_j)
//   ry: G E + Dm_r' Da_y, E = d rdot / dy = [e, V e_g, V e_p]
//   yy: sum_j (J'a)_j H_yy(V e_j) + H_yy(a).m + Da_y' J E + (J E)' Da_y.
// The derivatives of W and J in r come from one HyperDual<3> pass of the wind model: W's own
// derivatives are used where W enters (rdot) and J's where J enters (m), exactly as nested
// automatic differentiation of f does.

namespace {

// Every wind component must be steady for the analytic path (t does not enter f). A new
// component type fails this check until it is classified here (and, if unsteady, the t
// derivatives are added to GliderPointDerivatives).
template <class T>
struct IsSteadyWind : std::false_type {};
template <>
struct IsSteadyWind<AllenThermal> : std::true_type {};
template <>
struct IsSteadyWind<CosineThermal> : std::true_type {};
template <>
struct IsSteadyWind<WindGradient> : std::true_type {};
template <>
struct IsSteadyWind<UniformWind> : std::true_type {};
template <class V>
struct AllSteady;
template <class... Ts>
struct AllSteady<std::variant<Ts...>> : std::bool_constant<(IsSteadyWind<Ts>::value && ...)> {};
static_assert(AllSteady<WindComponent>::value,
              "GliderPointDerivatives assumes steady wind components (see glider.cpp)");

// Packed upper-triangle index of a symmetric 3 x 3 (HyperDual<3> layout).
constexpr int kPack3[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};

}  // namespace

namespace {

// Wind value and derivatives in r accumulated by the analytic fast paths or the HyperDual pass:
// w = W, wg = dW/dr, w2[k] = d2 W_k (packed), jw = the model's J, j1 = dJ/dr, j2 = d2 J (packed).
struct WindDerivatives {
  Eigen::Vector3d& w;
  Eigen::Matrix3d& wg;
  double (&w2)[3][6];
  Eigen::Matrix3d& jw;
  double (&j1)[3][3][3];
  double (&j2)[3][3][6];
};

// Any component, by one HyperDual<3> pass of its own accumulate().
template <class C>
void accumulate_hyperdual(const C& c, const Eigen::Vector3d& x, WindDerivatives& d) {
  using H3 = HyperDual<3>;
  const Eigen::Matrix<H3, 3, 1> r(H3::variable(x(0), 0), H3::variable(x(1), 1),
                                  H3::variable(x(2), 2));
  WindSample<H3> ws;
  ws.velocity.setConstant(H3(0.0));
  ws.jacobian.setConstant(H3(0.0));
  ws.time_derivative.setConstant(H3(0.0));
  c.template accumulate<H3>(r, H3(0.0), ws);
  for (int k = 0; k < 3; ++k) {
    const H3& wk = ws.velocity(k);
    d.w(k) += wk.v;
    for (int l = 0; l < 3; ++l) d.wg(k, l) += wk.g[l];
    for (int q = 0; q < 6; ++q) d.w2[k][q] += wk.h[q];
    for (int j = 0; j < 3; ++j) {
      const H3& jkj = ws.jacobian(k, j);
      d.jw(k, j) += jkj.v;
      for (int l = 0; l < 3; ++l) d.j1[k][j][l] += jkj.g[l];
      for (int q = 0; q < 6; ++q) d.j2[k][j][q] += jkj.h[q];
    }
  }
}

// smooth_positive_part(a, w) of autodiff.hpp and its first three derivatives in a (w > 0):
// h = (w/16)(s+1)^3 (3-s), h1 = (s+1)^2 (2-s)/4, h2 = 3 (1-s^2)/(4w), h3 = -3s/(2w^2), s = a/w.
struct BlendDerivatives {
  double h0, h1, h2, h3;
};
BlendDerivatives smooth_positive_part_derivatives(double a, double w) {
  if (a >= w) return {a, 1.0, 0.0, 0.0};
  if (a <= -w) return {0.0, 0.0, 0.0, 0.0};
  const double s = a / w, sp1 = s + 1.0;
  return {(w / 16.0) * sp1 * sp1 * sp1 * (3.0 - s), 0.25 * sp1 * sp1 * (2.0 - s),
          0.75 * (1.0 - s * s) / w, -1.5 * s / (w * w)};
}

// The cosine thermal with exp(f rg^2) decay, analytically: Wz = p(q) with q = rg^2 quadratic in
// (x, y), so d_i Wz = p1 q_i, d_ij Wz = p2 q_i q_j + p1 q_ij and
// d_ijk Wz = p3 q_i q_j q_k + p2 (q_ij q_k + q_ik q_j + q_jk q_i), pn the n-th derivative of p.
// The branches are those of CosineThermal::accumulate (cos up to q = 2 rT^2, min(cos, 0) up to
// 4 rT^2, 0 beyond); with smoothing, min(cos, 0) = -h(-cos) with h the blend above, whose chain
// rule gives g1 = h1 c1, g2 = h1 c2 - h2 c1^2, g3 = h1 c3 - 3 h2 c1 c2 + h3 c1^3 (cn the
// derivatives of cos(kq q) in q). cq, sq = cos and sin of c.phase(x).
void accumulate_cosine(const CosineThermal& c, const Eigen::Vector3d& x, double cq, double sq,
                       WindDerivatives& d) {
  const double e = c.ellipticity, rt2 = c.radius_m * c.radius_m;
  const double kq = std::numbers::pi / (2.0 * rt2);
  const double ex = e * (x(0) - c.x_center_m), ey = (x(1) - c.y_center_m) / e;
  const double q = ex * ex + ey * ey;
  double g0 = 0.0, g1 = 0.0, g2 = 0.0, g3 = 0.0;
  if (q < 4.0 * rt2) {
    const double c1 = -kq * sq, c2 = -kq * kq * cq, c3 = kq * kq * kq * sq;
    if (q < 2.0 * rt2 || (c.smoothing_m == 0.0 && -cq > 0.0)) {
      g0 = cq;
      g1 = c1;
      g2 = c2;
      g3 = c3;
    } else if (c.smoothing_m > 0.0) {
      const double band = c.smoothing_m * std::numbers::pi * std::sqrt(3.0) / c.radius_m;
      const BlendDerivatives h = smooth_positive_part_derivatives(-cq, band);
      g0 = -h.h0;
      g1 = h.h1 * c1;
      g2 = h.h1 * c2 - h.h2 * c1 * c1;
      g3 = h.h1 * c3 - 3.0 * h.h2 * c1 * c2 + h.h3 * c1 * c1 * c1;
    }
  }
  const double f = c.decay, dd = std::exp(f * q);
  const double wt = c.strength_mps;
  const double p0 = wt * g0 * dd;
  const double p1 = wt * dd * (g1 + f * g0);
  const double p2 = wt * dd * (g2 + 2.0 * f * g1 + f * f * g0);
  const double p3 = wt * dd * (g3 + 3.0 * f * g2 + 3.0 * f * f * g1 + f * f * f * g0);
  const double qi[2] = {2.0 * e * ex, (2.0 / e) * ey};
  const double qii[2] = {2.0 * e * e, 2.0 / (e * e)};  // q_xy = 0
  d.w(2) += p0 + c.surrounding_sink_mps;
  double d2[2][2], d3[2][2][2];
  for (int i = 0; i < 2; ++i) {
    d.wg(2, i) += p1 * qi[i];
    d.jw(2, i) += p1 * qi[i];
    for (int j = 0; j < 2; ++j) {
      d2[i][j] = p2 * qi[i] * qi[j] + (i == j ? p1 * qii[i] : 0.0);
      for (int k = 0; k < 2; ++k) {
        double s = p3 * qi[i] * qi[j] * qi[k];
        if (i == j) s += p2 * qii[i] * qi[k];
        if (i == k) s += p2 * qii[i] * qi[j];
        if (j == k) s += p2 * qii[j] * qi[i];
        d3[i][j][k] = s;
      }
    }
  }
  for (int i = 0; i < 2; ++i) {
    for (int j = i; j < 2; ++j) d.w2[2][kPack3[i][j]] += d2[i][j];
    for (int l = 0; l < 2; ++l) {
      d.j1[2][i][l] += d2[i][l];
      for (int m = l; m < 2; ++m) d.j2[2][i][kPack3[l][m]] += d3[i][l][m];
    }
  }
}

// The wind gradient, analytically: W = w(h) (cos chi, sin chi, 0) with w = P(sc) + w_min, P the
// quadratic profile and sc = h - h_min clamped to [0, span] (the branches of
// WindGradient::accumulate), or with smoothing sc = h(s) - h(s - span), h the blend above. Then
// w1 = P1 sc1, w2 = P1 sc2 + P2 sc1^2, w3 = P1 sc3 + 3 P2 sc1 sc2 (P3 = 0).
void accumulate_gradient(const WindGradient& c, const std::array<double, 2>& dir,
                         const Eigen::Vector3d& x, WindDerivatives& d) {
  const double span = c.h_max_m - c.h_min_m, wg = (c.w_max_mps - c.w_min_mps) / span;
  const double s = x(2) - c.h_min_m, a = c.shape;
  double sc = 0.0, ds1 = 0.0, ds2 = 0.0, ds3 = 0.0;
  if (c.smoothing_m > 0.0) {
    const BlendDerivatives lo = smooth_positive_part_derivatives(s, c.smoothing_m);
    const BlendDerivatives hi = smooth_positive_part_derivatives(s - span, c.smoothing_m);
    sc = lo.h0 - hi.h0;
    ds1 = lo.h1 - hi.h1;
    ds2 = lo.h2 - hi.h2;
    ds3 = lo.h3 - hi.h3;
  } else if (s >= span) {
    sc = span;
  } else if (s > 0.0) {
    sc = s;
    ds1 = 1.0;
  }
  const double p1 = wg * (a + (2.0 * (1.0 - a) / span) * sc), p2 = wg * (2.0 * (1.0 - a) / span);
  const double speed = wg * (a * sc + ((1.0 - a) / span) * sc * sc) + c.w_min_mps;
  const double s1 = p1 * ds1;
  const double s2 = p1 * ds2 + p2 * ds1 * ds1;
  const double s3 = p1 * ds3 + 3.0 * p2 * ds1 * ds2;
  for (int k = 0; k < 2; ++k) {
    d.w(k) += dir[k] * speed;
    d.wg(k, 2) += dir[k] * s1;
    d.jw(k, 2) += dir[k] * s1;
    d.w2[k][5] += dir[k] * s2;
    d.j1[k][2][2] += dir[k] * s2;
    d.j2[k][2][5] += dir[k] * s3;
  }
}

}  // namespace

void GliderPointDerivatives::evaluate(const GliderParameters& g, const WindField& wind,
                                      const Eigen::Matrix<double, 6, 1>& x,
                                      const Eigen::Matrix<double, 2, 1>& u) {
  evaluate(g, wind, x, u, std::cos(u(kPhi)), std::sin(u(kPhi)));
}

void GliderPointDerivatives::evaluate(const GliderParameters& g, const WindField& wind,
                                      const Eigen::Matrix<double, 6, 1>& x,
                                      const Eigen::Matrix<double, 2, 1>& u, double cos_bank,
                                      double sin_bank) {
  Vec3 w = Vec3::Zero();
  wg_.setZero();
  jw_.setZero();
  std::fill(&w2_[0][0], &w2_[0][0] + 18, 0.0);
  std::fill(&j1_[0][0][0], &j1_[0][0][0] + 27, 0.0);
  std::fill(&j2_[0][0][0], &j2_[0][0][0] + 54, 0.0);
  WindDerivatives wd{w, wg_, w2_, jw_, j1_, j2_};
  const Vec3 r = x.head<3>();
  // One sincos4 for the flight-path angle, the heading and the first two cosine thermals' phases.
  const CosineThermal* fast[2];
  double phase[2];
  wind.cosine_phases(r, fast, phase);
  const double angle[4] = {x(kGamma), x(kPsi), phase[0], phase[1]};
  double sines[4], cosines[4];
  sincos4(angle, sines, cosines);
  for (std::size_t i = 0; i < wind.components().size(); ++i) {
    const WindComponent& c = wind.components()[i];
    if (const auto* ct = std::get_if<CosineThermal>(&c)) {
      if (ct == fast[0] || ct == fast[1]) {
        const int n = ct == fast[0] ? 2 : 3;
        accumulate_cosine(*ct, r, cosines[n], sines[n], wd);
        continue;
      }
      if (ct->decay_form == CosineDecay::kDistanceSquared) {
        const double p = ct->phase(r);
        accumulate_cosine(*ct, r, std::cos(p), std::sin(p), wd);
        continue;
      }
    } else if (const auto* gw = std::get_if<WindGradient>(&c)) {
      accumulate_gradient(*gw, wind.direction(i), r, wd);
      continue;
    } else if (const auto* uw = std::get_if<UniformWind>(&c)) {
      w(0) += uw->speed_mps * wind.direction(i)[0];
      w(1) += uw->speed_mps * wind.direction(i)[1];
      continue;
    }
    std::visit([&](const auto& m) { accumulate_hyperdual(m, r, wd); }, c);
  }

  v_ = x(kV);
  cg_ = cosines[0];
  sg_ = sines[0];
  cp_ = cosines[1];
  sp_ = sines[1];
  cphi_ = cos_bank;
  sphi_ = sin_bank;
  cl_ = u(kCL);
  c0_ = 0.5 * g.air_density_kgpm3 * g.wing_area_m2 / g.mass_kg;
  k_ = g.induced_drag_factor();
  cd0_ = g.cd0;
  gr_ = g.gravity_mps2;
  const double V = v_;
  e_ = Vec3(cg_ * cp_, cg_ * sp_, sg_);
  e_g_ = Vec3(-sg_ * cp_, -sg_ * sp_, cg_);
  e_p_ = Vec3(-cg_ * sp_, cg_ * cp_, 0.0);
  b_ = Vec3(-sp_, cp_, 0.0);
  rdot_ = V * e_ + w;
  // The products with J spelled out (as Eigen orders them: column by column, each a fused
  // multiply-add onto the previous): Eigen ran them as out-of-line kernels here.
  auto times_jw = [this](const Vec3& v) {
    Vec3 r;
    for (int k = 0; k < 3; ++k) r(k) = jw_(k, 0) * v(0) + jw_(k, 1) * v(1) + jw_(k, 2) * v(2);
    return r;
  };
  m_ = times_jw(rdot_);
  for (int k = 0; k < 3; ++k) {
    for (int l = 0; l < 3; ++l) {
      dm_r_(k, l) = j1_[k][0][l] * rdot_(0) + j1_[k][1][l] * rdot_(1) + j1_[k][2][l] * rdot_(2);
    }
  }
  dm_r_.noalias() += jw_ * wg_;
  je_ = times_jw(e_);
  jeg_ = times_jw(e_g_);
  jep_ = times_jw(e_p_);

  const double qsm = c0_ * V * V;
  const double lift = qsm * cl_, drag = qsm * (cd0_ + k_ * cl_ * cl_);
  const double n_gamma = lift * cphi_ - gr_ * cg_ - m_.dot(e_g_);
  const double n_psi = lift * sphi_ - m_.dot(b_);
  const double vc = V * cg_;
  xdot_.head<3>() = rdot_;
  xdot_(kV) = -drag - gr_ * sg_ - m_.dot(e_);
  xdot_(kGamma) = n_gamma / V;
  xdot_(kPsi) = n_psi / vc;

  // Columns of z = [t, x, y, h, V, gamma, psi, phi, CL].
  constexpr int cV = 4, cg = 5, cp = 6, cf = 7, ccl = 8;
  const double dl_dv = 2.0 * lift / V, dl_dcl = qsm;
  const double dd_dv = 2.0 * drag / V, dd_dcl = 2.0 * qsm * k_ * cl_;
  jac_.col(0).setZero();
  jac_.block<3, 3>(0, 1) = wg_;
  jac_.block<3, 1>(0, cV) = e_;
  jac_.block<3, 1>(0, cg) = V * e_g_;
  jac_.block<3, 1>(0, cp) = V * e_p_;
  jac_.block<3, 2>(0, cf).setZero();
  // f_V
  jac_.block<1, 3>(3, 1) = -(e_.transpose() * dm_r_);
  jac_(3, cV) = -dd_dv - e_.dot(je_);
  jac_(3, cg) = -gr_ * cg_ - V * e_.dot(jeg_) - m_.dot(e_g_);
  jac_(3, cp) = -V * e_.dot(jep_) - m_.dot(e_p_);
  jac_(3, cf) = 0.0;
  jac_(3, ccl) = -dd_dcl;
  // f_gamma = n_gamma / V; d e_g / d gamma = -e, d e_g / d psi = -sin(gamma) b.
  jac_.block<1, 3>(4, 1) = -(e_g_.transpose() * dm_r_) / V;
  jac_(4, cV) = (dl_dv * cphi_ - e_g_.dot(je_)) / V - n_gamma / (V * V);
  jac_(4, cg) = (gr_ * sg_ - V * e_g_.dot(jeg_) + m_.dot(e_)) / V;
  jac_(4, cp) = (-V * e_g_.dot(jep_) + sg_ * m_.dot(b_)) / V;
  jac_(4, cf) = -lift * sphi_ / V;
  jac_(4, ccl) = dl_dcl * cphi_ / V;
  // f_psi = n_psi / (V cos(gamma)); d b / d psi = (-cos psi, -sin psi, 0).
  const Vec3 b_p(-cp_, -sp_, 0.0);
  jac_.block<1, 3>(5, 1) = -(b_.transpose() * dm_r_) / vc;
  jac_(5, cV) = (dl_dv * sphi_ - b_.dot(je_)) / vc - n_psi / (V * vc);
  jac_(5, cg) = -V * b_.dot(jeg_) / vc + n_psi * sg_ / (vc * cg_);
  jac_(5, cp) = (-V * b_.dot(jep_) - m_.dot(b_p)) / vc;
  jac_(5, cf) = lift * cphi_ / vc;
  jac_(5, ccl) = dl_dcl * sphi_ / vc;
}

template <int kT>
void GliderPointDerivatives::hessian_impl(const Vec6& mu,
                                          Eigen::Matrix<double, 8 + kT, 8 + kT>& hm) const {
  // kT = 1: the columns of z = [t, x, u]; kT = 0: those of [x, u] (t dropped).
  constexpr int cV = 3 + kT, cg = 4 + kT, cf = 6 + kT, ccl = 7 + kT;
  const double V = v_, iv = 1.0 / V, iv2 = iv * iv, iv3 = iv2 * iv;
  const double sec = 1.0 / cg_, tn = sg_ * sec;
  const double m4 = mu(3), m5 = mu(4), m6 = mu(5);
  const Vec3 mur = mu.head<3>();
  const Vec3 b_p(-cp_, -sp_, 0.0);
  const Vec3 e_pp(-cg_ * cp_, -cg_ * sp_, 0.0);

  // a(y) and its first derivatives (columns V, gamma, psi); second derivatives contracted with m.
  const Vec3 a = m4 * e_ + (m5 * iv) * e_g_ + (m6 * iv * sec) * b_;
  Eigen::Matrix3d da;
  da.col(0) = -(m5 * iv2) * e_g_ - (m6 * iv2 * sec) * b_;
  da.col(1) = m4 * e_g_ - (m5 * iv) * e_ + (m6 * iv * sec * tn) * b_;
  da.col(2) = m4 * e_p_ - (m5 * iv * sg_) * b_ + (m6 * iv * sec) * b_p;
  const double mb = m_.dot(b_), me = m_.dot(e_), meg = m_.dot(e_g_), mbp = m_.dot(b_p);
  const double a_vv = 2.0 * iv3 * (m5 * meg + m6 * sec * mb);
  const double a_vg = iv2 * (m5 * me - m6 * sec * tn * mb);
  const double a_vp = iv2 * (m5 * sg_ * mb - m6 * sec * mbp);
  const double a_gg = -m4 * me - m5 * iv * meg + m6 * iv * sec * (tn * tn + sec * sec) * mb;
  const double a_gp = -m4 * sg_ * mb - m5 * iv * cg_ * mb + m6 * iv * sec * tn * mbp;
  const double a_pp = m4 * m_.dot(e_pp) - m5 * iv * sg_ * mbp - m6 * iv * sec * mb;

  const Vec3 wa = jw_.transpose() * a;  // (J'a)_j
  const Vec3 om = mur - wa;             // weights of the kinematic terms V e and W

  // rr block: H(mu_r.W) - [sum_j rdot_j H(s_j) + G W_r + (G W_r)' + sum_j (J'a)_j H(W_j)].
  Eigen::Matrix3d gmat;  // G(l, j) = sum_k a_k dJ_kj / dr_l
  double hw[6], hs[6];
  for (int q = 0; q < 6; ++q) {
    hw[q] = om(0) * w2_[0][q] + om(1) * w2_[1][q] + om(2) * w2_[2][q];
    double s = 0.0;
    for (int j = 0; j < 3; ++j) {
      s += rdot_(j) * (a(0) * j2_[0][j][q] + a(1) * j2_[1][j][q] + a(2) * j2_[2][j][q]);
    }
    hs[q] = s;
  }
  for (int l = 0; l < 3; ++l) {
    for (int j = 0; j < 3; ++j) {
      gmat(l, j) = a(0) * j1_[0][j][l] + a(1) * j1_[1][j][l] + a(2) * j1_[2][j][l];
    }
  }
  const Eigen::Matrix3d gw = gmat * wg_;
  hm.setZero();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      hm(kT + i, kT + j) = hw[kPack3[i][j]] - hs[kPack3[i][j]] - gw(i, j) - gw(j, i);
    }
  }

  // ry block: -(G E + Dm_r' Da).
  Eigen::Matrix3d emat;
  emat.col(0) = e_;
  emat.col(1) = V * e_g_;
  emat.col(2) = V * e_p_;
  Eigen::Matrix3d ry = gmat * emat;
  // (Eigen's lazy products with a transposed 3 x 3 factor ran as out-of-line per-coefficient
  // kernels here; spelled out they are a few fused multiply-adds.)
  for (int c = 0; c < 3; ++c) {
    for (int q = 0; q < 3; ++q) {
      ry(q, c) += dm_r_(0, q) * da(0, c) + dm_r_(1, q) * da(1, c) + dm_r_(2, q) * da(2, c);
    }
  }
  hm.template block<3, 3>(kT, cV) = -ry;
  hm.template block<3, 3>(cV, kT) = -ry.transpose();

  // yy block.
  Eigen::Matrix3d jemat;  // Dm_y = J E
  jemat.col(0) = je_;
  jemat.col(1) = V * jeg_;
  jemat.col(2) = V * jep_;
  Eigen::Matrix3d cross;
  for (int c = 0; c < 3; ++c) {
    for (int q = 0; q < 3; ++q) {
      cross(q, c) = da(0, q) * jemat(0, c) + da(1, q) * jemat(1, c) + da(2, q) * jemat(2, c);
    }
  }
  Eigen::Matrix3d yy = -(cross + cross.transpose());
  // Kinematic terms sum_j om_j H_yy(V e_j).
  yy(0, 1) += om.dot(e_g_);
  yy(0, 2) += om.dot(e_p_);
  yy(1, 1) += -V * om.dot(e_);
  yy(1, 2) += -V * sg_ * om.dot(b_);
  yy(2, 2) += V * om.dot(e_pp);
  // -H_yy(a).m
  yy(0, 0) -= a_vv;
  yy(0, 1) -= a_vg;
  yy(0, 2) -= a_vp;
  yy(1, 1) -= a_gg;
  yy(1, 2) -= a_gp;
  yy(2, 2) -= a_pp;
  // Only the upper triangle of the symmetric terms above was added; mirror them.
  yy(1, 0) = yy(0, 1);
  yy(2, 0) = yy(0, 2);
  yy(2, 1) = yy(1, 2);
  hm.template block<3, 3>(cV, cV) = yy;

  // Aerodynamic and gravity terms of A (V, gamma, phi, CL), upper triangle then mirrored.
  auto add = [&hm](int i, int j, double v) {
    hm(i, j) += v;
    if (i != j) hm(j, i) += v;
  };
  const double c0 = c0_, cl = cl_;
  // -mu_V c0 V^2 (CD0 + k CL^2) - mu_V g sin(gamma)
  add(cV, cV, -2.0 * m4 * c0 * (cd0_ + k_ * cl * cl));
  add(cV, ccl, -4.0 * m4 * c0 * k_ * V * cl);
  add(ccl, ccl, -2.0 * m4 * c0 * k_ * V * V);
  add(cg, cg, m4 * gr_ * sg_);
  // mu_gamma (c0 V CL cos(phi) - g cos(gamma) / V)
  add(cV, cV, -2.0 * m5 * gr_ * cg_ * iv3);
  add(cV, ccl, m5 * c0 * cphi_);
  add(cV, cf, -m5 * c0 * cl * sphi_);
  add(cV, cg, -m5 * gr_ * sg_ * iv2);
  add(ccl, cf, -m5 * c0 * V * sphi_);
  add(cf, cf, -m5 * c0 * V * cl * cphi_);
  add(cg, cg, m5 * gr_ * cg_ * iv);
  // mu_psi c0 V CL sin(phi) / cos(gamma)
  const double kk = m6 * c0;
  add(cV, ccl, kk * sphi_ * sec);
  add(cV, cf, kk * cl * cphi_ * sec);
  add(cV, cg, kk * cl * sphi_ * sec * tn);
  add(ccl, cf, kk * V * cphi_ * sec);
  add(ccl, cg, kk * V * sphi_ * sec * tn);
  add(cf, cf, -kk * V * cl * sphi_ * sec);
  add(cf, cg, kk * V * cl * cphi_ * sec * tn);
  add(cg, cg, kk * V * cl * sphi_ * sec * (tn * tn + sec * sec));
}

void GliderPointDerivatives::hessian(const Vec6& mu, Mat99& h) const { hessian_impl<1>(mu, h); }

void GliderPointDerivatives::hessian_xu(const Vec6& mu, Mat88& h) const {
  hessian_impl<0>(mu, h);
}

void glider_dynamics_hessian(const GliderParameters& g, const WindField& wind, double /*t*/,
                             const Eigen::Matrix<double, 6, 1>& x,
                             const Eigen::Matrix<double, 2, 1>& u,
                             const Eigen::Matrix<double, 6, 1>& mu,
                             Eigen::Ref<Eigen::Matrix<double, 6, 1>> xdot,
                             Eigen::Ref<Eigen::Matrix<double, 6, 9>> jacobian,
                             Eigen::Ref<Eigen::Matrix<double, 9, 9>> hessian) {
  GliderPointDerivatives d;
  d.evaluate(g, wind, x, u);
  xdot = d.xdot();
  jacobian = d.jacobian();
  GliderPointDerivatives::Mat99 h;
  d.hessian(mu, h);
  hessian = h;
}

void ClosedCycleOcp::dynamics_hessian(double /*t*/, const ConstVectorRef& x,
                                      const ConstVectorRef& u, const ConstVectorRef& /*p*/,
                                      const ConstVectorRef& mu, MatrixRef hessian) const {
  GliderPointDerivatives d;
  d.evaluate(model().glider, model().wind, x, u);
  GliderPointDerivatives::Mat99 h;
  d.hessian(mu, h);
  hessian = h;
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
