#include "updraft/core/control_bounds.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace updraft {

namespace {

constexpr int kL = ControlBoundConstraints::kMaxLocal;  // Hermite: [u0, r0, u1, r1, tf]

// The k-th derivatives in s of the Hermite basis (H00, H10, H01, H11) at s.
void hermite_basis(int k, double s, double b[4]) {
  const double s2 = s * s, s3 = s2 * s;
  switch (k) {
    case 0:
      b[0] = 2 * s3 - 3 * s2 + 1, b[1] = s3 - 2 * s2 + s, b[2] = -2 * s3 + 3 * s2, b[3] = s3 - s2;
      return;
    case 1:
      b[0] = 6 * s2 - 6 * s, b[1] = 3 * s2 - 4 * s + 1, b[2] = -6 * s2 + 6 * s,
      b[3] = 3 * s2 - 2 * s;
      return;
    case 2:
      b[0] = 12 * s - 6, b[1] = 6 * s - 4, b[2] = -12 * s + 6, b[3] = 6 * s - 2;
      return;
    default:
      b[0] = 12, b[1] = 6, b[2] = -12, b[3] = 6;
      return;
  }
}

// f = h^p (H^(k)_00 u0 + H^(k)_01 u1) + h^(p+1) (H^(k)_10 r0 + H^(k)_11 r1), h = tf / n, with its
// gradient and Hessian in w = [u0, r0, u1, r1, tf]. k = 0, p = 0 is the value u(s); k = 1,
// p = -1 the rate du/dt(s); higher k their s-derivatives.
struct SegmentFunction {
  double f = 0.0;
  double g[kL] = {};
  double h[kL * kL] = {};
};

void segment_function(int k, int p, double s, const double w[kL], int n, bool with_hessian,
                      SegmentFunction& out);

// f = h^p (b0 u0 + b2 u1) + h^(p+1) (b1 r0 + b3 r1) for given coefficients b.
void linear_segment_function(const double b[4], int p, const double w[kL], int n, bool with_hessian,
                             SegmentFunction& out) {
  const double tf = w[4];
  const double hs = tf / n;
  const double P = b[0] * w[0] + b[2] * w[2];
  const double Q = b[1] * w[1] + b[3] * w[3];
  const double hp = std::pow(hs, p), hp1 = hp * hs, hpm1 = hp / hs;
  out.f = hp * P + hp1 * Q;
  out.g[0] = hp * b[0];
  out.g[1] = hp1 * b[1];
  out.g[2] = hp * b[2];
  out.g[3] = hp1 * b[3];
  out.g[4] = (p * hpm1 * P + (p + 1) * hp * Q) / n;
  if (!with_hessian) return;
  for (double& v : out.h) v = 0.0;
  const double cu = p * hpm1 / n, cr = (p + 1) * hp / n;
  auto set = [&](int i, int j, double v) { out.h[i * kL + j] = out.h[j * kL + i] = v; };
  set(0, 4, cu * b[0]);
  set(2, 4, cu * b[2]);
  set(1, 4, cr * b[1]);
  set(3, 4, cr * b[3]);
  set(4, 4, (p * (p - 1) * hpm1 / hs * P + (p + 1) * p * hpm1 * Q) / (double(n) * n));
}

void segment_function(int k, int p, double s, const double w[kL], int n, bool with_hessian,
                      SegmentFunction& out) {
  double b[4];
  hermite_basis(k, s, b);
  linear_segment_function(b, p, w, n, with_hessian, out);
}

// Bezier control points of a Hermite segment as coefficient vectors over (u0, h r0, u1, h r1):
// the value, a cubic, has P0 = u0, P1 = u0 + h r0 / 3, P2 = u1 - h r1 / 3, P3 = u1; the rate
// du/dt = (dP/ds) / h, a quadratic, has 3 (P1 - P0), 3 (P2 - P1), 3 (P3 - P2) (times 1 / h).
using Coef = std::array<double, 4>;
std::vector<Coef> hermite_bezier(bool rate) {
  const Coef p0 = {1, 0, 0, 0}, p1 = {1, 1.0 / 3, 0, 0}, p2 = {0, 0, 1, -1.0 / 3},
             p3 = {0, 0, 1, 0};
  if (!rate) return {p0, p1, p2, p3};
  auto diff3 = [](const Coef& a, const Coef& b) {
    Coef d;
    for (int i = 0; i < 4; ++i) d[i] = 3.0 * (b[i] - a[i]);
    return d;
  };
  return {diff3(p0, p1), diff3(p1, p2), diff3(p2, p3)};
}

// De Casteljau's split of a Bezier curve at t: the control points of [0, t] and of [t, 1], on
// coefficient vectors.
std::pair<std::vector<Coef>, std::vector<Coef>> bezier_split(std::vector<Coef> q, double t) {
  const int deg = static_cast<int>(q.size()) - 1;
  std::vector<Coef> left = {q[0]}, right = {q[deg]};
  for (int r = 1; r <= deg; ++r) {
    for (int i = 0; i + r <= deg; ++i)
      for (int c = 0; c < 4; ++c) q[i][c] = (1 - t) * q[i][c] + t * q[i + 1][c];
    left.push_back(q[0]);
    right.insert(right.begin(), q[deg - r]);
  }
  return {left, right};
}

// The control points of the piece [a, b] of a Bezier curve with control points `pts`.
std::vector<Coef> bezier_piece(std::vector<Coef> pts, double a, double b) {
  if (b < 1.0) pts = bezier_split(pts, b).first;
  if (a > 0.0) pts = bezier_split(pts, a / b).second;
  return pts;
}

// Roots in (0, 1) of a s^2 + b s + c (at most 2; returns how many).
int roots_in_unit_interval(double a, double b, double c, double out[2]) {
  int count = 0;
  auto keep = [&](double s) {
    if (s > 0.0 && s < 1.0 && std::isfinite(s)) out[count++] = s;
  };
  const double scale = std::abs(a) + std::abs(b) + std::abs(c);
  if (scale == 0.0) return 0;
  if (std::abs(a) <= 1e-14 * scale) {
    if (b != 0.0) keep(-c / b);
    return count;
  }
  const double disc = b * b - 4 * a * c;
  if (disc < 0.0) return 0;
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  keep(q / a);
  if (q != 0.0) keep(c / q);
  return count;
}

const char* kind_name(ControlBoundConstraints::Kind kind) {
  switch (kind) {
    case ControlBoundConstraints::Kind::kValueMax:
      return "value_max";
    case ControlBoundConstraints::Kind::kValueMin:
      return "value_min";
    case ControlBoundConstraints::Kind::kRateMax:
      return "rate_max";
    case ControlBoundConstraints::Kind::kRateMin:
      return "rate_min";
    case ControlBoundConstraints::Kind::kValueHull:
      return "value_hull";
    case ControlBoundConstraints::Kind::kRateHull:
      return "rate_hull";
    case ControlBoundConstraints::Kind::kJump:
      return "jump";
  }
  return "?";
}

}  // namespace

ControlBoundConstraints::ControlBoundConstraints(const ControlParameterization& controls, int steps,
                                                 Form form, int subdivisions)
    : steps_(steps), form_(form) {
  if (steps < 1)
    throw std::invalid_argument("ControlBoundConstraints: steps must be >= 1, got " +
                                std::to_string(steps));
  if (subdivisions < 1)
    throw std::invalid_argument("ControlBoundConstraints: subdivisions must be >= 1, got " +
                                std::to_string(subdivisions));
  // The hull rows of one segment: the control points of each piece, those shared by two pieces
  // once, the segment's own endpoints (node values and rates) left out.
  std::vector<std::pair<Kind, Coef>> hull;
  for (bool rate : {false, true}) {
    const std::vector<Coef> whole = hermite_bezier(rate);
    const int deg = static_cast<int>(whole.size()) - 1;
    for (int piece = 0; piece < subdivisions; ++piece) {
      const std::vector<Coef> pts = bezier_piece(whole, static_cast<double>(piece) / subdivisions,
                                                 static_cast<double>(piece + 1) / subdivisions);
      for (int i = 1; i < deg; ++i)
        hull.push_back({rate ? Kind::kRateHull : Kind::kValueHull, pts[i]});
      if (piece + 1 < subdivisions)
        hull.push_back({rate ? Kind::kRateHull : Kind::kValueHull, pts[deg]});
    }
  }
  const double inf = std::numeric_limits<double>::infinity();
  const Bounds& pb = controls.parameter_bounds();
  std::vector<double> lo, hi;
  segments_.assign(controls.num_controls(), 1);
  for (int c = 0; c < controls.num_controls(); ++c) {
    const ControlChannelSpec& ch = controls.channels()[c];
    const int off = controls.offset(c);
    segments_[c] = ch.segments;
    if (ch.kind == ControlKind::kCubicHermite) {
      // Parameter bounds: values at even, rates at odd offsets (the same for every node).
      const double u_lo = pb.lower(off), u_hi = pb.upper(off);
      const double r_lo = pb.lower(off + 1), r_hi = pb.upper(off + 1);
      const int nodes = ch.periodic ? ch.segments : ch.segments + 1;
      for (int j = 0; j < ch.segments; ++j) {
        const int j1 = (j + 1) % nodes;
        Row row;
        row.channel = c;
        row.segment = j;
        const int params[4] = {off + 2 * j, off + 2 * j + 1, off + 2 * j1, off + 2 * j1 + 1};
        row.num_theta = 0;
        for (int i = 0; i < 4; ++i) {
          int at = 0;
          while (at < row.num_theta && row.theta[at] != params[i]) ++at;
          if (at == row.num_theta) row.theta[row.num_theta++] = params[i];
          row.slot[i] = at;
        }
        auto add = [&](Kind kind, double l, double u) {
          row.kind = kind;
          rows_.push_back(row);
          lo.push_back(l);
          hi.push_back(u);
        };
        if (form == Form::kExactExtremes) {
          if (std::isfinite(u_hi)) add(Kind::kValueMax, -inf, u_hi);
          if (std::isfinite(u_lo)) add(Kind::kValueMin, u_lo, inf);
          if (std::isfinite(r_hi)) add(Kind::kRateMax, -inf, r_hi);
          if (std::isfinite(r_lo)) add(Kind::kRateMin, r_lo, inf);
          continue;
        }
        int point = 0;
        for (const auto& [kind, coef] : hull) {
          const bool rate = kind == Kind::kRateHull;
          const double l = rate ? r_lo : u_lo, u = rate ? r_hi : u_hi;
          if (!std::isfinite(l) && !std::isfinite(u)) continue;
          row.point = point++;
          for (int i = 0; i < 4; ++i) row.coef[i] = coef[i];
          add(kind, l, u);
        }
      }
    } else if (ch.kind == ControlKind::kPiecewiseConstant) {
      const Bounds& rb = controls.rate_bounds();
      if (!std::isfinite(rb.lower(c)) && !std::isfinite(rb.upper(c))) continue;
      for (int j = 0; j + 1 < ch.segments; ++j) {
        Row row;
        row.kind = Kind::kJump;
        row.channel = c;
        row.segment = j;
        row.num_theta = 2;
        row.theta[0] = off + j, row.theta[1] = off + j + 1;
        rows_.push_back(row);
        lo.push_back(rb.lower(c));
        hi.push_back(rb.upper(c));
      }
    }
  }
  bounds_.lower = Eigen::Map<const Vector>(lo.data(), static_cast<int>(lo.size()));
  bounds_.upper = Eigen::Map<const Vector>(hi.data(), static_cast<int>(hi.size()));
}

std::string ControlBoundConstraints::row_name(int row,
                                              const std::vector<std::string>& names) const {
  const Row& r = rows_.at(row);
  const std::string base = r.channel < static_cast<int>(names.size())
                               ? names[r.channel]
                               : "u" + std::to_string(r.channel);
  const bool hull = r.kind == Kind::kValueHull || r.kind == Kind::kRateHull;
  return base + "." + kind_name(r.kind) + "[" + std::to_string(r.segment) +
         (hull ? "." + std::to_string(r.point) : "") + "]";
}

void ControlBoundConstraints::values(const ConstVectorRef& theta, double tf, VectorRef c) const {
  RowDerivatives d;
  for (int i = 0; i < size(); ++i) {
    derivatives(i, theta, tf, false, d);
    c(i) = d.value;
  }
}

void ControlBoundConstraints::derivatives(int row, const ConstVectorRef& theta, double tf,
                                          bool with_hessian, RowDerivatives& out) const {
  const Row& r = rows_[row];
  if (!(tf > 0.0))
    throw std::invalid_argument("ControlBoundConstraints: tf must be > 0, got " +
                                std::to_string(tf));
  if (with_hessian)
    for (double& v : out.hessian) v = 0.0;
  if (r.kind == Kind::kJump) {
    const double k = steps_ / tf;
    const double jump = theta(r.theta[1]) - theta(r.theta[0]);
    out.value = jump * k;
    out.gradient[0] = -k;
    out.gradient[1] = k;
    out.gradient[2] = -jump * k / tf;
    if (with_hessian) {
      const int m = 3;
      const double k2 = k / tf;
      out.hessian[0 * m + 2] = out.hessian[2 * m + 0] = k2;
      out.hessian[1 * m + 2] = out.hessian[2 * m + 1] = -k2;
      out.hessian[2 * m + 2] = 2.0 * jump * k2 / tf;
    }
    return;
  }

  const int n = segments_[r.channel];
  const double w[kL] = {theta(r.theta[r.slot[0]]), theta(r.theta[r.slot[1]]),
                        theta(r.theta[r.slot[2]]), theta(r.theta[r.slot[3]]), tf};
  const int nl = r.num_theta + 1;
  const int local[kL] = {r.slot[0], r.slot[1], r.slot[2], r.slot[3], r.num_theta};
  SegmentFunction f;
  auto fold = [&]() {  // the five slots of w onto the row's local unknowns
    out.value = f.f;
    for (int i = 0; i < nl; ++i) out.gradient[i] = 0.0;
    for (int i = 0; i < kL; ++i) out.gradient[local[i]] += f.g[i];
    if (!with_hessian) return;
    for (int i = 0; i < kL; ++i)
      for (int j = 0; j < kL; ++j) out.hessian[local[i] * nl + local[j]] += f.h[i * kL + j];
  };
  if (r.kind == Kind::kValueHull || r.kind == Kind::kRateHull) {
    linear_segment_function(r.coef, r.kind == Kind::kRateHull ? -1 : 0, w, n, with_hessian, f);
    fold();
    return;
  }
  const bool is_rate = r.kind == Kind::kRateMax || r.kind == Kind::kRateMin;
  const bool is_max = r.kind == Kind::kValueMax || r.kind == Kind::kRateMax;
  const int k = is_rate ? 1 : 0, p = is_rate ? -1 : 0;
  const double sign = is_max ? 1.0 : -1.0;

  // du/ds = qa s^2 + qb s + qc (a quadratic; d2u/ds2 = 2 qa s + qb).
  const double hs = tf / n;
  const double qa = 6 * (w[0] - w[2]) + 3 * hs * (w[1] + w[3]);
  const double qb = 6 * (w[2] - w[0]) - hs * (4 * w[1] + 2 * w[3]);
  const double qc = hs * w[1];
  double candidates[4] = {0.0, 1.0, 0.0, 0.0};
  int count = 2;
  if (is_rate) {
    if (qa != 0.0) {
      const double s = -qb / (2 * qa);
      if (s > 0.0 && s < 1.0) candidates[count++] = s;
    }
  } else {
    count += roots_in_unit_interval(qa, qb, qc, candidates + 2);
  }
  double best_s = 0.0, best = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < count; ++i) {
    segment_function(k, p, candidates[i], w, n, false, f);
    if (sign * f.f > best) best = sign * f.f, best_s = candidates[i];
  }
  segment_function(k, p, best_s, w, n, with_hessian, f);
  if (with_hessian && best_s > 0.0 && best_s < 1.0) {
    // s* moves with w: add -f_sw f_sw' / f_ss.
    SegmentFunction fs, fss;
    segment_function(k + 1, p, best_s, w, n, false, fs);
    segment_function(k + 2, p, best_s, w, n, false, fss);
    // A maximizer about to merge with another critical point (f_ss -> 0, e.g. a segment that is
    // flat at its extreme) has an unbounded exact Hessian; there the row is not twice
    // differentiable and the correction is left out.
    double magnitude = 0.0;
    for (int i = 0; i < 4; ++i) magnitude += std::abs(fss.g[i] * w[i]);
    if (std::abs(fss.f) > 1e-9 * magnitude) {
      for (int i = 0; i < kL; ++i)
        for (int j = 0; j < kL; ++j) f.h[i * kL + j] -= fs.g[i] * fs.g[j] / fss.f;
    }
  }
  fold();
}

}  // namespace updraft
