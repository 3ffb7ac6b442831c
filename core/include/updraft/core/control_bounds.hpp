#pragma once
// Bounds on the continuous control history u(t), t in [0, tf], of a ControlParameterization: the
// value and rate bounds hold at every instant, not only at the parameterization's nodes.
//
// A cubic Hermite segment whose node values and node rates are inside their bounds can overshoot
// them between the nodes. On segment j of a Hermite channel (duration h = tf / segments, local time
// s = (t - t_j) / h in [0, 1]) the value u(s) is a cubic and the rate du/dt(s) a quadratic. Two
// forms of rows keep them within their bounds on the whole segment:
//
// kBezierHull (the transcriptions' default): a sufficient condition, smooth. A polynomial lies in
// the convex hull of its Bezier control points, so the segment is split into `subdivisions`
// equal pieces and every control point of every piece (value: P0 = u_j, P1 = u_j + h r_j / 3,
// P2 = u_j+1 - h r_j+1 / 3, P3 = u_j+1; rate: 3 (P1 - P0) / h, ...) that is not a node value or
// node rate (those are box-bounded parameters) gets one row bounded by [lo, hi]. Each row is
// h^p (c0 u_j + c2 u_j+1) + h^(p+1) (c1 r_j + c3 r_j+1) with constants c (p = 0 value, -1 rate):
// bilinear in (theta, tf) for the value, smooth everywhere, exact derivatives. It is conservative
// where an extreme lies inside a piece: the hull of a piece exceeds the polynomial by at most a
// quarter of the piece's second difference of control points, so the excess falls as
// 1 / subdivisions^2; where a control sits on its bound along a whole piece (flat at the bound)
// it is exact.
//
// kExactExtremes (the feasibility verdict's form): each finite bound gives one row
//     value_max_j = max_s u(s)       <= u_hi      value_min_j = min_s u(s)       >= u_lo
//     rate_max_j  = max_s du/dt(s)   <= r_hi      rate_min_j  = min_s du/dt(s)   >= r_lo
// the extreme taken over the endpoints and the interior critical points (roots of du/ds = 0 for
// the value, of d2u/ds2 = 0 for the rate): a segment satisfies them iff it keeps its bounds on
// all of [0, 1]. Each row is a continuous function of w = [u_j, r_j, u_j+1, r_j+1, tf]; its
// gradient is that of u (or du/dt) at the maximizer s* (envelope theorem) and, where s* is
// interior, its Hessian is f_ww - f_sw f_sw' / f_ss (s* moves with w). They are not
// differentiable where two candidates tie, e.g. on a segment flat at its extreme (every point a
// maximizer): there the gradient is that of the first candidate (s = 0, then 1, then interior
// points) and the Hessian leaves out the correction once |f_ss| falls below 1e-9 of its terms.
// Solvers converge poorly to such points (an optimum often sits on them), hence the hull for
// solving and the exact form for checking.
//
// Piecewise-constant channels hold their value on each interval, so their rate is the jump
// between consecutive intervals taken over one transcription step of duration tf / steps (how a
// trajectory sampled at the steps shows it): jump_j = (u_j+1 - u_j) steps / tf in [r_lo, r_hi]
// (the same row in both forms). Constant channels have rate zero and need no row. Rows whose
// bound is infinite on both sides are omitted.
//
// Thread safety: immutable; evaluation allocates nothing.

#include <algorithm>
#include <string>
#include <vector>

#include "updraft/core/control_parameterization.hpp"

namespace updraft {

class ControlBoundConstraints {
 public:
  enum class Kind { kValueMax, kValueMin, kRateMax, kRateMin, kValueHull, kRateHull, kJump };
  enum class Form { kBezierHull, kExactExtremes };

  // One row: its kind, channel and segment, and the distinct indices in theta of the parameters it
  // reads (Hermite: u_j, r_j, u_j+1, r_j+1, fewer when a periodic channel has one segment; jump:
  // u_j, u_j+1). Every row also reads tf, its last local unknown.
  struct Row {
    Kind kind = Kind::kValueMax;
    int channel = 0;
    int segment = 0;
    int num_theta = 0;
    int theta[4] = {0, 0, 0, 0};
    int slot[4] = {0, 1, 2, 3};     // Hermite: position in theta[] of u_j, r_j, u_j+1, r_j+1
    int point = 0;                  // hull rows: the control point's index within the segment
    double coef[4] = {0, 0, 0, 0};  // hull rows: c of the row's formula
  };

  // The first and second derivatives of one row with respect to its local unknowns
  // [theta[0..num_theta), tf] (gradient: num_theta + 1 entries; hessian: (num_theta + 1)^2, row
  // major, symmetric).
  static constexpr int kMaxLocal = 5;
  struct RowDerivatives {
    double value = 0.0;
    double gradient[kMaxLocal] = {};
    double hessian[kMaxLocal * kMaxLocal] = {};
  };

  ControlBoundConstraints() = default;
  // steps >= 1: the transcription's steps (the duration over which a piecewise-constant jump is
  // taken); subdivisions >= 1 (kBezierHull only). The bounds are those the parameterization was
  // built with.
  static constexpr int kDefaultSubdivisions = 2;
  ControlBoundConstraints(const ControlParameterization& controls, int steps,
                          Form form = Form::kBezierHull, int subdivisions = kDefaultSubdivisions);
  Form form() const { return form_; }

  int size() const { return static_cast<int>(rows_.size()); }
  const std::vector<Row>& rows() const { return rows_; }
  // Row bounds: [-inf, u_hi] for kValueMax, [u_lo, inf] for kValueMin, and so on.
  const Bounds& bounds() const { return bounds_; }
  // "phi.value_max[3]", "CL.rate_min[0]", "phi.rate_hull[3.1]" (segment 3, point 1),
  // "u2.jump[4]" given the control names.
  std::string row_name(int row, const std::vector<std::string>& control_names) const;

  // All row values at (theta, tf > 0).
  void values(const ConstVectorRef& theta, double tf, VectorRef c) const;
  // One row's value, gradient and (if with_hessian) Hessian at (theta, tf > 0).
  void derivatives(int row, const ConstVectorRef& theta, double tf, bool with_hessian,
                   RowDerivatives& out) const;

  // The signed excess of c over its row bounds (> 0: violated), row by row.
  static double excess(double c, double lower, double upper) {
    return std::max(c - upper, lower - c);
  }

 private:
  std::vector<Row> rows_;
  std::vector<int> segments_;  // per channel (Hermite: the channel's segments)
  Bounds bounds_;
  int steps_ = 1;
  Form form_ = Form::kBezierHull;
};

}  // namespace updraft
