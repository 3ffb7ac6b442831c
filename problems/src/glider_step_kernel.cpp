#include "updraft/problems/glider_step_kernel.hpp"

#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <variant>

#include "glider_lanes.hpp"
#include "updraft/core/fast_math.hpp"
#include "updraft/core/hyper_dual.hpp"

#if defined(UPDRAFT_HAVE_GLIDER_LANES)
extern "C" __m512d _ZGVeN8v_sin(__m512d);
extern "C" __m512d _ZGVeN8v_cos(__m512d);
#endif

namespace updraft {

namespace {

// Where the lanes are built every rounding is the one written: this file is then compiled with
// -ffp-contract=off (no product is fused into a sum unless fma() says so; problems/
// CMakeLists.txt), so the double and the lane instantiations perform the same operations. fma()
// stands where GliderPointDerivatives' Eigen products fuse (the small products below keep their
// order of summation).

inline double mul(double a, double b) { return a * b; }
inline double fma(double a, double b, double c) {
#if defined(__FMA__)
  return std::fma(a, b, c);
#else
  return a * b + c;  // no fused instruction: the lane path is not built either
#endif
}
inline double splat(double x, double) { return x; }
inline double exp_each(double x) { return std::exp(x); }
inline double cos_each(double x) { return std::cos(x); }
inline double sin_each(double x) { return std::sin(x); }
// The sines and cosines of gamma, psi and (up to) two thermal phases: sincos4 (fast_math.hpp).
inline void sincos_angles(const double (&angle)[4], double (&s)[4], double (&c)[4]) {
  sincos4(angle, s, c);
}

#if defined(UPDRAFT_HAVE_GLIDER_LANES)
using lanes::D;
inline D mul(D a, D b) { return a * b; }
inline D fma(D a, D b, D c) { return _mm512_fmadd_pd(a, b, c); }
inline D splat(double x, D) { return _mm512_set1_pd(x); }
inline D exp_each(D x) {
  for (int l = 0; l < lanes::kLanes; ++l) x[l] = std::exp(x[l]);
  return x;
}
inline D cos_each(D x) {
  for (int l = 0; l < lanes::kLanes; ++l) x[l] = std::cos(x[l]);
  return x;
}
inline D sin_each(D x) {
  for (int l = 0; l < lanes::kLanes; ++l) x[l] = std::sin(x[l]);
  return x;
}
// libmvec's 8-lane sin and cos, which give its 4-lane functions' results (sincos4; sampled:
// identical on 3.2e7 angles).
inline void sincos_angles(const D (&angle)[4], D (&s)[4], D (&c)[4]) {
  for (int k = 0; k < 4; ++k) {
    s[k] = _ZGVeN8v_sin(angle[k]);
    c[k] = _ZGVeN8v_cos(angle[k]);
  }
}
#endif

template <class T>
T bc(double x) {
  return splat(x, T{});
}
template <class T>
T zero() {
  return bc<T>(0.0);
}
// A dot product of 3-vectors in Eigen's order: fma(a2, b2, a0 b0 + a1 b1). Also each coefficient
// of a 1 x 3 times 3 x 3 product and of a 3 x 3 transposed times a 3-vector.
template <class T>
T dot3(T a0, T a1, T a2, T b0, T b1, T b2) {
  return fma(a2, b2, mul(a0, b0) + mul(a1, b1));
}
template <class T>
T dot3(const T (&a)[3], const T (&b)[3]) {
  return dot3(a[0], a[1], a[2], b[0], b[1], b[2]);
}
// Coefficient (i, j) of a 3 x 3 product in Eigen's order for Matrix3d (rows 0 and 1 by its packet
// path, row 2 by its scalar path).
template <class T>
T product3(int i, const T (&a)[3][3], const T (&b)[3][3], int j) {
  if (i < 2) return fma(a[i][2], b[2][j], fma(a[i][1], b[1][j], mul(a[i][0], b[0][j])));
  return fma(a[i][0], b[0][j], fma(a[i][2], b[2][j], mul(a[i][1], b[1][j])));
}

// smooth_positive_part_derivatives of glider.cpp, lane by lane.
template <class T>
struct BlendLanes {
  T h0, h1, h2, h3;
};
template <class T>
BlendLanes<T> blend(T a, double w) {
  const T s = a / w, sp1 = s + 1.0;
  BlendLanes<T> in{(w / 16.0) * sp1 * sp1 * sp1 * (3.0 - s), 0.25 * sp1 * sp1 * (2.0 - s),
                   0.75 * (1.0 - s * s) / w, -1.5 * s / (w * w)};
  const auto above = a >= w, below = a <= -w;
  const T z = zero<T>(), one = bc<T>(1.0);
  return {above ? a : (below ? z : in.h0), above ? one : (below ? z : in.h1),
          above ? z : (below ? z : in.h2), above ? z : (below ? z : in.h3)};
}

template <class T>
struct WindLanes {
  T (&w)[3];
  T (&wg)[3][3];
  T (&w2)[3][6];
  T (&jw)[3][3];
  T (&j1)[3][3][3];
  T (&j2)[3][3][6];
};

constexpr int kPack3[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};

// accumulate_cosine of glider.cpp.
template <class T>
void accumulate_cosine(const CosineThermal& c, const T (&x)[3], T cq, T sq, WindLanes<T>& d) {
  const double e = c.ellipticity, rt2 = c.radius_m * c.radius_m;
  const double kq = std::numbers::pi / (2.0 * rt2);
  const T ex = e * (x[0] - c.x_center_m), ey = (x[1] - c.y_center_m) / e;
  const T q = ex * ex + ey * ey;
  const T z = zero<T>();
  const T c1 = -kq * sq, c2 = -kq * kq * cq, c3 = kq * kq * kq * sq;
  const auto inside = q < 4.0 * rt2;
  auto core = q < 2.0 * rt2;
  if (c.smoothing_m == 0.0) core = core || (-cq > 0.0);
  T g0 = inside && core ? cq : z, g1 = inside && core ? c1 : z, g2 = inside && core ? c2 : z,
    g3 = inside && core ? c3 : z;
  if (c.smoothing_m > 0.0) {
    const double band = c.smoothing_m * std::numbers::pi * std::sqrt(3.0) / c.radius_m;
    const BlendLanes<T> h = blend(T(-cq), band);
    const auto ring = inside && !core;
    g0 = ring ? -h.h0 : g0;
    g1 = ring ? h.h1 * c1 : g1;
    g2 = ring ? h.h1 * c2 - h.h2 * c1 * c1 : g2;
    g3 = ring ? h.h1 * c3 - 3.0 * h.h2 * c1 * c2 + h.h3 * c1 * c1 * c1 : g3;
  }
  const double f = c.decay;
  const T dd = exp_each(T(f * q));
  const double wt = c.strength_mps;
  const T p0 = wt * g0 * dd;
  const T p1 = wt * dd * (g1 + f * g0);
  const T p2 = wt * dd * (g2 + 2.0 * f * g1 + f * f * g0);
  const T p3 = wt * dd * (g3 + 3.0 * f * g2 + 3.0 * f * f * g1 + f * f * f * g0);
  const T qi[2] = {2.0 * e * ex, (2.0 / e) * ey};
  const double qii[2] = {2.0 * e * e, 2.0 / (e * e)};
  d.w[2] += p0 + c.surrounding_sink_mps;
  T d2[2][2], d3[2][2][2];
  for (int i = 0; i < 2; ++i) {
    d.wg[2][i] += p1 * qi[i];
    d.jw[2][i] += p1 * qi[i];
    for (int j = 0; j < 2; ++j) {
      d2[i][j] = p2 * qi[i] * qi[j] + (i == j ? p1 * qii[i] : z);
      for (int k = 0; k < 2; ++k) {
        T s = p3 * qi[i] * qi[j] * qi[k];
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

// accumulate_gradient of glider.cpp.
template <class T>
void accumulate_gradient(const WindGradient& c, const std::array<double, 2>& dir, const T (&x)[3],
                         WindLanes<T>& d) {
  const double span = c.h_max_m - c.h_min_m, wg = (c.w_max_mps - c.w_min_mps) / span;
  const T s = x[2] - c.h_min_m;
  const double a = c.shape;
  const T z = zero<T>();
  T sc, ds1, ds2, ds3;
  if (c.smoothing_m > 0.0) {
    const BlendLanes<T> lo = blend(s, c.smoothing_m);
    const BlendLanes<T> hi = blend(T(s - span), c.smoothing_m);
    sc = lo.h0 - hi.h0;
    ds1 = lo.h1 - hi.h1;
    ds2 = lo.h2 - hi.h2;
    ds3 = lo.h3 - hi.h3;
  } else {
    const auto above = s >= span, between = s > 0.0;
    sc = above ? bc<T>(span) : (between ? s : z);
    ds1 = above ? z : (between ? bc<T>(1.0) : z);
    ds2 = z;
    ds3 = z;
  }
  const T p1 = wg * (a + (2.0 * (1.0 - a) / span) * sc);
  const double p2 = wg * (2.0 * (1.0 - a) / span);
  const T speed = wg * (a * sc + ((1.0 - a) / span) * sc * sc) + c.w_min_mps;
  const T s1 = p1 * ds1;
  const T s2 = p1 * ds2 + p2 * ds1 * ds1;
  const T s3 = p1 * ds3 + 3.0 * p2 * ds1 * ds2;
  for (int k = 0; k < 2; ++k) {
    d.w[k] += dir[k] * speed;
    d.wg[k][2] += dir[k] * s1;
    d.jw[k][2] += dir[k] * s1;
    d.w2[k][5] += dir[k] * s2;
    d.j1[k][2][2] += dir[k] * s2;
    d.j2[k][2][5] += dir[k] * s3;
  }
}

using lanes::get;
using lanes::lanes_of;
using lanes::set;

// Any other component, at each lane's point by one HyperDual<3> pass of its own accumulate()
// (GliderPointDerivatives' general path): the pass's values are added to the accumulators.
template <class T>
void accumulate_hyperdual(const WindComponent& component, const T (&x)[3], WindLanes<T>& d) {
  using H3 = HyperDual<3>;
  for (int l = 0; l < lanes_of(x[0]); ++l) {
    const Eigen::Matrix<H3, 3, 1> r(H3::variable(get(x[0], l), 0), H3::variable(get(x[1], l), 1),
                                    H3::variable(get(x[2], l), 2));
    WindSample<H3> ws;
    ws.velocity.setConstant(H3(0.0));
    ws.jacobian.setConstant(H3(0.0));
    ws.time_derivative.setConstant(H3(0.0));
    std::visit([&](const auto& m) { m.template accumulate<H3>(r, H3(0.0), ws); }, component);
    auto add = [l](T& acc, double v) { set(acc, l, get(acc, l) + v); };
    for (int k = 0; k < 3; ++k) {
      const H3& wk = ws.velocity(k);
      add(d.w[k], wk.v);
      for (int q = 0; q < 3; ++q) add(d.wg[k][q], wk.g[q]);
      for (int q = 0; q < 6; ++q) add(d.w2[k][q], wk.h[q]);
      for (int j = 0; j < 3; ++j) {
        const H3& jkj = ws.jacobian(k, j);
        add(d.jw[k][j], jkj.v);
        for (int q = 0; q < 3; ++q) add(d.j1[k][j][q], jkj.g[q]);
        for (int q = 0; q < 6; ++q) add(d.j2[k][j][q], jkj.h[q]);
      }
    }
  }
}

template <class T, std::size_t N>
void set_zero(T (&a)[N]) {
  for (T& v : a) v = zero<T>();
}

}  // namespace

template <class T>
void GliderPointKernel<T>::evaluate(const GliderParameters& g, const WindField& wind,
                                    const T (&x)[6], const T (&u)[2], T cos_bank, T sin_bank) {
  T w[3] = {zero<T>(), zero<T>(), zero<T>()};
  for (auto& row : wg_) set_zero(row);
  for (auto& row : jw_) set_zero(row);
  for (auto& row : w2_) set_zero(row);
  for (auto& a : j1_)
    for (auto& row : a) set_zero(row);
  for (auto& a : j2_)
    for (auto& row : a) set_zero(row);
  WindLanes<T> wd{w, wg_, w2_, jw_, j1_, j2_};
  const T r[3] = {x[kX], x[kY], x[kH]};
  // CosineThermal::phase of the first two thermals with exp(f rg^2) decay, then one sincos for
  // them with gamma and psi, as GliderPointDerivatives::evaluate does.
  auto phase = [&r](const CosineThermal& ct) {
    const double kq = std::numbers::pi / (2.0 * ct.radius_m * ct.radius_m);
    const T ex = ct.ellipticity * (r[0] - ct.x_center_m);
    const T ey = (r[1] - ct.y_center_m) / ct.ellipticity;
    return T(kq * (ex * ex + ey * ey));
  };
  T angle[4] = {x[kGamma], x[kPsi], zero<T>(), zero<T>()};
  const CosineThermal* fast[2] = {nullptr, nullptr};
  int thermals = 0;
  for (const WindComponent& c : wind.components()) {
    const auto* ct = std::get_if<CosineThermal>(&c);
    if (thermals < 2 && ct && ct->decay_form == CosineDecay::kDistanceSquared) {
      angle[2 + thermals] = phase(*ct);
      fast[thermals++] = ct;
    }
  }
  T sines[4], cosines[4];
  sincos_angles(angle, sines, cosines);
  for (std::size_t i = 0; i < wind.components().size(); ++i) {
    const WindComponent& c = wind.components()[i];
    if (const auto* ct = std::get_if<CosineThermal>(&c)) {
      if (ct == fast[0] || ct == fast[1]) {
        const int n = ct == fast[0] ? 2 : 3;
        accumulate_cosine(*ct, r, cosines[n], sines[n], wd);
        continue;
      }
      if (ct->decay_form == CosineDecay::kDistanceSquared) {
        const T p = phase(*ct);
        accumulate_cosine(*ct, r, cos_each(p), sin_each(p), wd);
        continue;
      }
    } else if (const auto* gw = std::get_if<WindGradient>(&c)) {
      accumulate_gradient(*gw, wind.direction(i), r, wd);
      continue;
    } else if (const auto* uw = std::get_if<UniformWind>(&c)) {
      wd.w[0] += uw->speed_mps * wind.direction(i)[0];
      wd.w[1] += uw->speed_mps * wind.direction(i)[1];
      continue;
    }
    accumulate_hyperdual(c, r, wd);
  }

  v_ = x[kV];
  cg_ = cosines[0];
  sg_ = sines[0];
  cp_ = cosines[1];
  sp_ = sines[1];
  cphi_ = cos_bank;
  sphi_ = sin_bank;
  cl_ = u[kCL];
  c0_ = 0.5 * g.air_density_kgpm3 * g.wing_area_m2 / g.mass_kg;
  k_ = g.induced_drag_factor();
  cd0_ = g.cd0;
  gr_ = g.gravity_mps2;
  const T V = v_, z = zero<T>();
  e_[0] = cg_ * cp_, e_[1] = cg_ * sp_, e_[2] = sg_;
  e_g_[0] = -sg_ * cp_, e_g_[1] = -sg_ * sp_, e_g_[2] = cg_;
  e_p_[0] = -cg_ * sp_, e_p_[1] = cg_ * cp_, e_p_[2] = z;
  b_[0] = -sp_, b_[1] = cp_, b_[2] = z;
  for (int k = 0; k < 3; ++k) rdot_[k] = V * e_[k] + w[k];
  auto times_jw = [this](const T(&v)[3], T(&r)[3]) {
    for (int k = 0; k < 3; ++k) r[k] = jw_[k][0] * v[0] + jw_[k][1] * v[1] + jw_[k][2] * v[2];
  };
  times_jw(rdot_, m_);
  for (int k = 0; k < 3; ++k) {
    for (int l = 0; l < 3; ++l) {
      dm_r_[k][l] = j1_[k][0][l] * rdot_[0] + j1_[k][1][l] * rdot_[1] + j1_[k][2][l] * rdot_[2];
    }
  }
  for (int k = 0; k < 3; ++k) {
    for (int l = 0; l < 3; ++l) dm_r_[k][l] = dm_r_[k][l] + product3(k, jw_, wg_, l);
  }
  times_jw(e_, je_);
  times_jw(e_g_, jeg_);
  times_jw(e_p_, jep_);

  const T qsm = c0_ * V * V;
  const T lift = qsm * cl_, drag = qsm * (cd0_ + k_ * cl_ * cl_);
  const T n_gamma = lift * cphi_ - gr_ * cg_ - dot3(m_, e_g_);
  const T n_psi = lift * sphi_ - dot3(m_, b_);
  const T vc = V * cg_;
  for (int k = 0; k < 3; ++k) xdot_[k] = rdot_[k];
  xdot_[kV] = -drag - gr_ * sg_ - dot3(m_, e_);
  xdot_[kGamma] = n_gamma / V;
  xdot_[kPsi] = n_psi / vc;

  constexpr int cV = 4, cg = 5, cp = 6, cf = 7, ccl = 8;
  const T dl_dv = 2.0 * lift / V, dl_dcl = qsm;
  const T dd_dv = 2.0 * drag / V, dd_dcl = 2.0 * qsm * k_ * cl_;
  // e' dm_r as Eigen's 1 x 3 times 3 x 3 product (each coefficient a dot product).
  auto row_times_dmr = [this](const T(&v)[3], int j) {
    return dot3(v[0], v[1], v[2], dm_r_[0][j], dm_r_[1][j], dm_r_[2][j]);
  };
  for (int k = 0; k < 3; ++k) {
    jac_[k][0] = z;
    for (int l = 0; l < 3; ++l) jac_[k][1 + l] = wg_[k][l];
    jac_[k][cV] = e_[k];
    jac_[k][cg] = V * e_g_[k];
    jac_[k][cp] = V * e_p_[k];
    jac_[k][cf] = z;
    jac_[k][ccl] = z;
  }
  for (int k = 3; k < 6; ++k) jac_[k][0] = z;
  for (int l = 0; l < 3; ++l) jac_[3][1 + l] = -row_times_dmr(e_, l);
  jac_[3][cV] = -dd_dv - dot3(e_, je_);
  jac_[3][cg] = -gr_ * cg_ - V * dot3(e_, jeg_) - dot3(m_, e_g_);
  jac_[3][cp] = -V * dot3(e_, jep_) - dot3(m_, e_p_);
  jac_[3][cf] = z;
  jac_[3][ccl] = -dd_dcl;
  for (int l = 0; l < 3; ++l) jac_[4][1 + l] = -row_times_dmr(e_g_, l) / V;
  jac_[4][cV] = (dl_dv * cphi_ - dot3(e_g_, je_)) / V - n_gamma / (V * V);
  jac_[4][cg] = (gr_ * sg_ - V * dot3(e_g_, jeg_) + dot3(m_, e_)) / V;
  jac_[4][cp] = (-V * dot3(e_g_, jep_) + sg_ * dot3(m_, b_)) / V;
  jac_[4][cf] = -lift * sphi_ / V;
  jac_[4][ccl] = dl_dcl * cphi_ / V;
  const T b_p[3] = {-cp_, -sp_, z};
  for (int l = 0; l < 3; ++l) jac_[5][1 + l] = -row_times_dmr(b_, l) / vc;
  jac_[5][cV] = (dl_dv * sphi_ - dot3(b_, je_)) / vc - n_psi / (V * vc);
  jac_[5][cg] = -V * dot3(b_, jeg_) / vc + n_psi * sg_ / (vc * cg_);
  jac_[5][cp] = (-V * dot3(b_, jep_) - dot3(m_, b_p)) / vc;
  jac_[5][cf] = lift * cphi_ / vc;
  jac_[5][ccl] = dl_dcl * sphi_ / vc;
}

template <class T>
void GliderPointKernel<T>::hessian_xu(const T (&mu)[6], T (&hm)[8][8]) const {
  constexpr int cV = 3, cg = 4, cf = 6, ccl = 7;
  const T V = v_, iv = 1.0 / V, iv2 = iv * iv, iv3 = iv2 * iv;
  const T sec = 1.0 / cg_, tn = sg_ * sec;
  const T m4 = mu[3], m5 = mu[4], m6 = mu[5];
  const T z = zero<T>();
  const T b_p[3] = {-cp_, -sp_, z};
  const T e_pp[3] = {-cg_ * cp_, -cg_ * sp_, z};

  T a[3], da[3][3];
  for (int k = 0; k < 3; ++k) {
    a[k] = m4 * e_[k] + (m5 * iv) * e_g_[k] + (m6 * iv * sec) * b_[k];
    da[k][0] = -(m5 * iv2) * e_g_[k] - (m6 * iv2 * sec) * b_[k];
    da[k][1] = m4 * e_g_[k] - (m5 * iv) * e_[k] + (m6 * iv * sec * tn) * b_[k];
    da[k][2] = m4 * e_p_[k] - (m5 * iv * sg_) * b_[k] + (m6 * iv * sec) * b_p[k];
  }
  const T mb = dot3(m_, b_), me = dot3(m_, e_), meg = dot3(m_, e_g_), mbp = dot3(m_, b_p);
  const T a_vv = 2.0 * iv3 * (m5 * meg + m6 * sec * mb);
  const T a_vg = iv2 * (m5 * me - m6 * sec * tn * mb);
  const T a_vp = iv2 * (m5 * sg_ * mb - m6 * sec * mbp);
  const T a_gg = -m4 * me - m5 * iv * meg + m6 * iv * sec * (tn * tn + sec * sec) * mb;
  const T a_gp = -m4 * sg_ * mb - m5 * iv * cg_ * mb + m6 * iv * sec * tn * mbp;
  const T a_pp = m4 * dot3(m_, e_pp) - m5 * iv * sg_ * mbp - m6 * iv * sec * mb;

  T wa[3], om[3];
  for (int j = 0; j < 3; ++j) {
    wa[j] = dot3(jw_[0][j], jw_[1][j], jw_[2][j], a[0], a[1], a[2]);
    om[j] = mu[j] - wa[j];
  }

  T gmat[3][3];
  T hw[6], hs[6];
  for (int q = 0; q < 6; ++q) {
    hw[q] = om[0] * w2_[0][q] + om[1] * w2_[1][q] + om[2] * w2_[2][q];
    T s = z;
    for (int j = 0; j < 3; ++j) {
      s += rdot_[j] * (a[0] * j2_[0][j][q] + a[1] * j2_[1][j][q] + a[2] * j2_[2][j][q]);
    }
    hs[q] = s;
  }
  for (int l = 0; l < 3; ++l) {
    for (int j = 0; j < 3; ++j) {
      gmat[l][j] = a[0] * j1_[0][j][l] + a[1] * j1_[1][j][l] + a[2] * j1_[2][j][l];
    }
  }
  T gw[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) gw[i][j] = product3(i, gmat, wg_, j);
  for (auto& row : hm) set_zero(row);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      hm[i][j] = hw[kPack3[i][j]] - hs[kPack3[i][j]] - gw[i][j] - gw[j][i];
    }
  }

  T emat[3][3];
  for (int k = 0; k < 3; ++k) {
    emat[k][0] = e_[k];
    emat[k][1] = V * e_g_[k];
    emat[k][2] = V * e_p_[k];
  }
  T ry[3][3];
  for (int q = 0; q < 3; ++q)
    for (int c = 0; c < 3; ++c) ry[q][c] = product3(q, gmat, emat, c);
  for (int c = 0; c < 3; ++c) {
    for (int q = 0; q < 3; ++q) {
      ry[q][c] += dm_r_[0][q] * da[0][c] + dm_r_[1][q] * da[1][c] + dm_r_[2][q] * da[2][c];
    }
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      hm[i][cV + j] = -ry[i][j];
      hm[cV + j][i] = -ry[i][j];
    }
  }

  T jemat[3][3];
  for (int k = 0; k < 3; ++k) {
    jemat[k][0] = je_[k];
    jemat[k][1] = V * jeg_[k];
    jemat[k][2] = V * jep_[k];
  }
  T cross[3][3];
  for (int c = 0; c < 3; ++c) {
    for (int q = 0; q < 3; ++q) {
      cross[q][c] = da[0][q] * jemat[0][c] + da[1][q] * jemat[1][c] + da[2][q] * jemat[2][c];
    }
  }
  T yy[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) yy[i][j] = -(cross[i][j] + cross[j][i]);
  yy[0][1] += dot3(om, e_g_);
  yy[0][2] += dot3(om, e_p_);
  yy[1][1] += -V * dot3(om, e_);
  yy[1][2] += -V * sg_ * dot3(om, b_);
  yy[2][2] += V * dot3(om, e_pp);
  yy[0][0] -= a_vv;
  yy[0][1] -= a_vg;
  yy[0][2] -= a_vp;
  yy[1][1] -= a_gg;
  yy[1][2] -= a_gp;
  yy[2][2] -= a_pp;
  yy[1][0] = yy[0][1];
  yy[2][0] = yy[0][2];
  yy[2][1] = yy[1][2];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) hm[cV + i][cV + j] = yy[i][j];

  auto add = [&hm](int i, int j, T v) {
    hm[i][j] += v;
    if (i != j) hm[j][i] += v;
  };
  const double c0 = c0_;
  const T cl = cl_;
  add(cV, cV, -2.0 * m4 * c0 * (cd0_ + k_ * cl * cl));
  add(cV, ccl, -4.0 * m4 * c0 * k_ * V * cl);
  add(ccl, ccl, -2.0 * m4 * c0 * k_ * V * V);
  add(cg, cg, m4 * gr_ * sg_);
  add(cV, cV, -2.0 * m5 * gr_ * cg_ * iv3);
  add(cV, ccl, m5 * c0 * cphi_);
  add(cV, cf, -m5 * c0 * cl * sphi_);
  add(cV, cg, -m5 * gr_ * sg_ * iv2);
  add(ccl, cf, -m5 * c0 * V * sphi_);
  add(cf, cf, -m5 * c0 * V * cl * cphi_);
  add(cg, cg, m5 * gr_ * cg_ * iv);
  const T kk = m6 * c0;
  add(cV, ccl, kk * sphi_ * sec);
  add(cV, cf, kk * cl * cphi_ * sec);
  add(cV, cg, kk * cl * sphi_ * sec * tn);
  add(ccl, cf, kk * V * cphi_ * sec);
  add(ccl, cg, kk * V * sphi_ * sec * tn);
  add(cf, cf, -kk * V * cl * sphi_ * sec);
  add(cf, cg, kk * V * cl * cphi_ * sec * tn);
  add(cg, cg, kk * V * cl * sphi_ * sec * (tn * tn + sec * sec));
}

namespace {
constexpr double kC[4] = {0.0, 0.5, 0.5, 1.0};
constexpr double kB[4] = {1.0 / 6.0, 2.0 / 6.0, 2.0 / 6.0, 1.0 / 6.0};
}  // namespace

template <class T>
void step_kernel_forward(const GliderParameters& g, const WindField& wind, double dt, int substeps,
                         const T (&x)[6], const T (&u)[2], StepKernelForward<T>& f) {
  const double h = dt / substeps;
  const T cos_bank = cos_each(u[kPhi]), sin_bank = sin_each(u[kPhi]);
  const T z = zero<T>();
  T xs[6], xst[6], ksum[6];
  T(&dxn)[6][8] = f.step_jacobian;
  for (int r = 0; r < 6; ++r) {
    xs[r] = x[r];
    for (int c = 0; c < 8; ++c) dxn[r][c] = r == c ? bc<T>(1.0) : z;
  }
  T dx_stage[6][8], dk[6][8], dksum[6][8];
  for (int n = 0; n < substeps; ++n) {
    for (int r = 0; r < 6; ++r) {
      xst[r] = xs[r];
      ksum[r] = z;
    }
    for (int s = 0; s < 4; ++s) {
      GliderPointKernel<T>& p = f.points[4 * n + s];
      p.evaluate(g, wind, xst, u, cos_bank, sin_bank);
      for (int r = 0; r < 6; ++r) ksum[r] = fma(bc<T>(kB[s]), p.xdot()[r], ksum[r]);
      if (s < 3) {
        for (int r = 0; r < 6; ++r) xst[r] = fma(bc<T>(h * kC[s + 1]), p.xdot()[r], xs[r]);
      }
    }
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 8; ++c) {
        dx_stage[r][c] = dxn[r][c];
        dksum[r][c] = z;
      }
    }
    for (int s = 0; s < 4; ++s) {
      const int idx = 4 * n + s;
      auto& dz = f.point_sensitivity[idx];
      for (int r = 0; r < 6; ++r)
        for (int c = 0; c < 8; ++c) dz[r][c] = dx_stage[r][c];
      const auto& j = f.points[idx].jacobian();
      for (int r = 0; r < 6; ++r) {
        for (int c = 0; c < 8; ++c) {
          if (idx == 0) {
            dk[r][c] = j[r][1 + c];
            continue;
          }
          // Eigen's lazy 6 x 6 times 6 x 8 product: fused multiply-adds in k order.
          T acc = mul(j[r][1], dx_stage[0][c]);
          for (int k = 1; k < 6; ++k) acc = fma(j[r][1 + k], dx_stage[k][c], acc);
          if (c >= 6) acc += j[r][1 + c];
          dk[r][c] = acc;
        }
      }
      for (int r = 0; r < 6; ++r) {
        for (int c = 0; c < 8; ++c) {
          dksum[r][c] = fma(bc<T>(kB[s]), dk[r][c], dksum[r][c]);
          if (s < 3) dx_stage[r][c] = fma(bc<T>(h * kC[s + 1]), dk[r][c], dxn[r][c]);
        }
      }
    }
    for (int r = 0; r < 6; ++r) {
      xs[r] = fma(bc<T>(h), ksum[r], xs[r]);
      for (int c = 0; c < 8; ++c) dxn[r][c] = fma(bc<T>(h), dksum[r][c], dxn[r][c]);
    }
  }
  for (int r = 0; r < 6; ++r) f.x_next[r] = xs[r];
}

template <class T>
void step_kernel_hessian(double dt, int substeps, const StepKernelForward<T>& f,
                         const T (&lambda)[6], T (&hessian)[8][8]) {
  const double h = dt / substeps;
  T lam[6], nu[6], xi[6], lam_prev[6];
  for (int r = 0; r < 6; ++r) lam[r] = lambda[r];
  T h88[4][8][8], t88[8][8], acc[8][8];
  for (auto& row : acc) set_zero(row);
  for (int n = substeps - 1; n >= 0; --n) {
    for (int r = 0; r < 6; ++r) {
      lam_prev[r] = lam[r];
      xi[r] = zero<T>();
    }
    for (int s = 3; s >= 0; --s) {
      for (int r = 0; r < 6; ++r) {
        nu[r] = mul(bc<T>(h * kB[s]), lam[r]);
        if (s < 3) nu[r] = fma(bc<T>(h * kC[s + 1]), xi[r], nu[r]);
      }
      const GliderPointKernel<T>& p = f.points[4 * n + s];
      p.hessian_xu(nu, h88[s]);
      // Eigen's 6 x 6 transposed times 6-vector: three packets of two, (0 + (2 + 4)) and
      // (1 + (3 + 5)) fused in that order, then added horizontally.
      const auto& j = p.jacobian();
      for (int c = 0; c < 6; ++c) {
        const T even = fma(j[0][1 + c], nu[0], fma(j[4][1 + c], nu[4], mul(j[2][1 + c], nu[2])));
        const T odd = fma(j[1][1 + c], nu[1], fma(j[5][1 + c], nu[5], mul(j[3][1 + c], nu[3])));
        xi[c] = even + odd;
      }
      for (int r = 0; r < 6; ++r) lam_prev[r] += xi[r];
    }
    for (int s = 3; s >= 0; --s) {
      const int idx = 4 * n + s;
      const auto& hs = h88[s];
      if (idx == 0) {
        for (int r = 0; r < 8; ++r)
          for (int c = 0; c < 8; ++c) acc[r][c] += hs[r][c];
        continue;
      }
      // dZ = [P Q; 0 I]: Eigen's lazy 8 x 8 products H dZ and dZ' (H dZ), fused in k order; the
      // terms of dZ's zero and unit entries are exact (an added zero, an added factor) and are
      // written so.
      const auto& dz = f.point_sensitivity[idx];
      for (int r = 0; r < 8; ++r) {
        for (int c = 0; c < 8; ++c) {
          T t = mul(hs[r][0], dz[0][c]);
          for (int k = 1; k < 6; ++k) t = fma(hs[r][k], dz[k][c], t);
          if (c >= 6) t += hs[r][c];
          t88[r][c] = t;
        }
      }
      for (int r = 0; r < 8; ++r) {
        for (int c = 0; c < 8; ++c) {
          T t = mul(dz[0][r], t88[0][c]);
          for (int k = 1; k < 6; ++k) t = fma(dz[k][r], t88[k][c], t);
          if (r >= 6) t += t88[r][c];
          acc[r][c] += t;
        }
      }
    }
    for (int r = 0; r < 6; ++r) lam[r] = lam_prev[r];
  }
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 8; ++c) hessian[r][c] = 0.5 * (acc[r][c] + acc[c][r]);
}

template class GliderPointKernel<double>;
template void step_kernel_forward<double>(const GliderParameters&, const WindField&, double, int,
                                          const double (&)[6], const double (&)[2],
                                          StepKernelForward<double>&);
template void step_kernel_hessian<double>(double, int, const StepKernelForward<double>&,
                                          const double (&)[6], double (&)[8][8]);
#if defined(UPDRAFT_HAVE_GLIDER_LANES)
template class GliderPointKernel<lanes::D>;
template void step_kernel_forward<lanes::D>(const GliderParameters&, const WindField&, double, int,
                                            const lanes::D (&)[6], const lanes::D (&)[2],
                                            StepKernelForward<lanes::D>&);
template void step_kernel_hessian<lanes::D>(double, int, const StepKernelForward<lanes::D>&,
                                            const lanes::D (&)[6], lanes::D (&)[8][8]);
#endif

}  // namespace updraft
