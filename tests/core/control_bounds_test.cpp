// ControlBoundConstraints: the exact extremes of Hermite segments and piecewise-constant jumps,
// against dense sampling, and their first and second derivatives against central differences.

#include "updraft/core/control_bounds.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace updraft {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Bounds bounds1(double lo, double hi) {
  return Bounds{Vector::Constant(1, lo), Vector::Constant(1, hi)};
}

// One channel: 3 Hermite segments (periodic or not), |u| <= 1, |du/dt| <= 2.
ControlParameterization hermite(bool periodic) {
  return ControlParameterization({{ControlKind::kCubicHermite, 3, periodic}}, bounds1(-1, 1),
                                 bounds1(-2, 2));
}

// The value and rate extremes of every segment by dense sampling.
struct Sampled {
  std::vector<double> u_max, u_min, r_max, r_min;
};
Sampled sample(const ControlParameterization& c, const Vector& theta, double tf) {
  const int n = c.channels()[0].segments;
  Sampled out;
  Vector u(1), r(1);
  for (int j = 0; j < n; ++j) {
    double a = -kInf, b = kInf, ra = -kInf, rb = kInf;
    for (int i = 0; i <= 20000; ++i) {
      // Stay inside segment j (tau = 1 belongs to the last segment).
      const double tau = std::min((j + i / 20000.0) / n, (j + 1) / double(n) - 1e-12);
      c.evaluate(theta, tf, tau, -1.0, u);
      c.evaluate_rate(theta, tf, tau, r);
      a = std::max(a, u(0)), b = std::min(b, u(0));
      ra = std::max(ra, r(0)), rb = std::min(rb, r(0));
    }
    out.u_max.push_back(a), out.u_min.push_back(b);
    out.r_max.push_back(ra), out.r_min.push_back(rb);
  }
  return out;
}

TEST(ControlBounds, HermiteSegmentInsideAtItsNodesButOutsideBetweenIsCaught) {
  // Node values 0.9 and rates +-2 (all inside their bounds): on segment 0 the cubic is
  // 0.9 + 2 s (1 - s), 1.4 at its middle, 0.4 above the bound; the rows see it.
  const ControlParameterization c = hermite(false);
  const double tf = 3.0;  // segments of 1 s
  Vector theta(8);
  theta << 0.9, 2.0, 0.9, -2.0, 0.9, 0.0, 0.9, 0.0;
  EXPECT_TRUE((theta.array() >= c.parameter_bounds().lower.array()).all());
  EXPECT_TRUE((theta.array() <= c.parameter_bounds().upper.array()).all());
  const ControlBoundConstraints rows(c, 30, ControlBoundConstraints::Form::kExactExtremes);
  ASSERT_EQ(rows.size(), 12);  // 3 segments x (value max, value min, rate max, rate min)
  Vector v(rows.size());
  rows.values(theta, tf, v);
  const Sampled s = sample(c, theta, tf);
  int violated = 0;
  for (int r = 0; r < rows.size(); ++r) {
    const auto& row = rows.rows()[r];
    const int j = row.segment;
    double sampled = 0.0;
    switch (row.kind) {
      case ControlBoundConstraints::Kind::kValueMax:
        sampled = s.u_max[j];
        break;
      case ControlBoundConstraints::Kind::kValueMin:
        sampled = s.u_min[j];
        break;
      case ControlBoundConstraints::Kind::kRateMax:
        sampled = s.r_max[j];
        break;
      case ControlBoundConstraints::Kind::kRateMin:
        sampled = s.r_min[j];
        break;
      default:
        FAIL();
    }
    EXPECT_NEAR(v(r), sampled, 1e-6) << rows.row_name(r, {"u"});
    if (ControlBoundConstraints::excess(v(r), rows.bounds().lower(r), rows.bounds().upper(r)) >
        1e-9)
      ++violated;
  }
  EXPECT_NEAR(v(0), 1.4, 1e-12);  // segment 0's value maximum
  EXPECT_EQ(violated, 1);         // segments 1 and 2 stay within [-1, 1] (their dips reach 0.60)
  EXPECT_EQ(rows.row_name(0, {"phi"}), "phi.value_max[0]");
}

TEST(ControlBounds, ExtremesMatchDenseSamplingOnRandomSegments) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> value(-1.0, 1.0), rate(-2.0, 2.0), time(0.5, 6.0);
  for (bool periodic : {false, true}) {
    const ControlParameterization c = hermite(periodic);
    const ControlBoundConstraints rows(c, 10, ControlBoundConstraints::Form::kExactExtremes);
    for (int trial = 0; trial < 20; ++trial) {
      Vector theta(c.num_parameters());
      for (int i = 0; i < theta.size(); ++i) theta(i) = i % 2 == 0 ? value(rng) : rate(rng);
      const double tf = time(rng);
      Vector v(rows.size());
      rows.values(theta, tf, v);
      const Sampled s = sample(c, theta, tf);
      for (int r = 0; r < rows.size(); ++r) {
        const auto& row = rows.rows()[r];
        const int j = row.segment;
        const double expected = row.kind == ControlBoundConstraints::Kind::kValueMax   ? s.u_max[j]
                                : row.kind == ControlBoundConstraints::Kind::kValueMin ? s.u_min[j]
                                : row.kind == ControlBoundConstraints::Kind::kRateMax  ? s.r_max[j]
                                                                                       : s.r_min[j];
        // Sampling misses the true extreme by O(step^2): at most ~1e-7 here.
        EXPECT_NEAR(v(r), expected, 1e-6)
            << "periodic " << periodic << " trial " << trial << " " << rows.row_name(r, {"u"});
      }
    }
  }
}

// Gradient and Hessian of every row against central differences of its value / gradient.
void check_derivatives(const ControlBoundConstraints& rows, const Vector& theta, double tf) {
  const double eps = 1e-6;
  for (int r = 0; r < rows.size(); ++r) {
    const auto& row = rows.rows()[r];
    const int nl = row.num_theta + 1;
    ControlBoundConstraints::RowDerivatives d, dp, dm;
    rows.derivatives(r, theta, tf, true, d);
    for (int i = 0; i < nl; ++i) {
      Vector tp = theta, tm = theta;
      double tfp = tf, tfm = tf;
      if (i < row.num_theta) {
        tp(row.theta[i]) += eps, tm(row.theta[i]) -= eps;
      } else {
        tfp += eps, tfm -= eps;
      }
      rows.derivatives(r, tp, tfp, false, dp);
      rows.derivatives(r, tm, tfm, false, dm);
      const double fd = (dp.value - dm.value) / (2 * eps);
      EXPECT_NEAR(d.gradient[i], fd, 1e-6 * std::max(1.0, std::abs(fd)))
          << rows.row_name(r, {"u"}) << " d/d[" << i << "]";
      for (int k = 0; k < nl; ++k) {
        const double fdh = (dp.gradient[k] - dm.gradient[k]) / (2 * eps);
        EXPECT_NEAR(d.hessian[k * nl + i], fdh, 1e-5 * std::max(1.0, std::abs(fdh)))
            << rows.row_name(r, {"u"}) << " H[" << k << "," << i << "]";
      }
    }
  }
}

TEST(ControlBounds, HermiteRowDerivativesMatchCentralDifferences) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> value(-1.0, 1.0), rate(-2.0, 2.0), time(0.5, 6.0);
  for (bool periodic : {false, true}) {
    const ControlParameterization c = hermite(periodic);
    for (auto form : {ControlBoundConstraints::Form::kExactExtremes,
                      ControlBoundConstraints::Form::kBezierHull}) {
      const ControlBoundConstraints rows(c, 10, form);
      for (int trial = 0; trial < 10; ++trial) {
        Vector theta(c.num_parameters());
        for (int i = 0; i < theta.size(); ++i) theta(i) = i % 2 == 0 ? value(rng) : rate(rng);
        check_derivatives(rows, theta, time(rng));
      }
    }
  }
}

TEST(ControlBounds, PeriodicSingleSegmentReadsEachParameterOnce) {
  const ControlParameterization c({{ControlKind::kCubicHermite, 1, true}}, bounds1(-1, 1),
                                  bounds1(-2, 2));
  Vector theta(2);
  theta << 0.3, 0.7;
  const ControlBoundConstraints rows(c, 10, ControlBoundConstraints::Form::kExactExtremes);
  ASSERT_EQ(rows.size(), 4);
  EXPECT_EQ(rows.rows()[0].num_theta, 2);
  check_derivatives(rows, theta, 2.0);
  check_derivatives(ControlBoundConstraints(c, 10), theta, 2.0);
}

TEST(ControlBounds, PiecewiseConstantJumpsAreRatesOverOneStep) {
  const ControlParameterization c({{ControlKind::kPiecewiseConstant, 4, false}}, bounds1(-1, 1),
                                  bounds1(-0.5, 0.5));
  const ControlBoundConstraints rows(c, 8);  // 8 steps: a jump is taken over tf / 8
  ASSERT_EQ(rows.size(), 3);
  Vector theta(4);
  theta << 0.0, 0.1, -0.2, -0.2;
  Vector v(3);
  rows.values(theta, 4.0, v);  // steps of 0.5 s
  EXPECT_NEAR(v(0), 0.2, 1e-15);
  EXPECT_NEAR(v(1), -0.6, 1e-15);
  EXPECT_NEAR(v(2), 0.0, 1e-15);
  EXPECT_EQ(rows.bounds().upper(1), 0.5);
  EXPECT_GT(ControlBoundConstraints::excess(v(1), -0.5, 0.5), 0.0);
  check_derivatives(rows, theta, 4.0);
}

// The largest hull excess of each segment (value and rate): max over its hull rows of the signed
// distance to the row's bound.
TEST(ControlBounds, HullIsSufficientAndTightensWithSubdivisions) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> value(-1.0, 1.0), rate(-2.0, 2.0), time(0.5, 6.0);
  const ControlParameterization c = hermite(false);
  const ControlBoundConstraints exact(c, 10, ControlBoundConstraints::Form::kExactExtremes);
  double previous_gap = std::numeric_limits<double>::infinity();
  for (int k : {1, 2, 4, 8}) {
    const ControlBoundConstraints hull(c, 10, ControlBoundConstraints::Form::kBezierHull, k);
    // Rows per segment: value points 3k - 1, rate points 2k - 1.
    EXPECT_EQ(hull.size(), 3 * (3 * k - 1 + 2 * k - 1));
    std::mt19937 draws(5);
    double worst_gap = 0.0;
    for (int trial = 0; trial < 50; ++trial) {
      Vector theta(c.num_parameters());
      for (int i = 0; i < theta.size(); ++i) theta(i) = i % 2 == 0 ? value(draws) : rate(draws);
      const double tf = time(draws);
      Vector ve(exact.size()), vh(hull.size());
      exact.values(theta, tf, ve);
      hull.values(theta, tf, vh);
      for (int j = 0; j < 3; ++j) {
        // Exact extremes of segment j: value max / min, rate max / min (rows 4j .. 4j + 3).
        double hull_umax = -kInf, hull_umin = kInf, hull_rmax = -kInf, hull_rmin = kInf;
        for (int r = 0; r < hull.size(); ++r) {
          if (hull.rows()[r].segment != j) continue;
          const bool is_rate = hull.rows()[r].kind == ControlBoundConstraints::Kind::kRateHull;
          (is_rate ? hull_rmax : hull_umax) = std::max(is_rate ? hull_rmax : hull_umax, vh(r));
          (is_rate ? hull_rmin : hull_umin) = std::min(is_rate ? hull_rmin : hull_umin, vh(r));
        }
        // With the node values and rates (box-bounded), the hull encloses the polynomial.
        const double u0 = theta(2 * j), u1 = theta(2 * j + 2);
        const double r0 = theta(2 * j + 1), r1 = theta(2 * j + 3);
        hull_umax = std::max({hull_umax, u0, u1}), hull_umin = std::min({hull_umin, u0, u1});
        hull_rmax = std::max({hull_rmax, r0, r1}), hull_rmin = std::min({hull_rmin, r0, r1});
        EXPECT_GE(hull_umax, ve(4 * j) - 1e-12);
        EXPECT_LE(hull_umin, ve(4 * j + 1) + 1e-12);
        EXPECT_GE(hull_rmax, ve(4 * j + 2) - 1e-12);
        EXPECT_LE(hull_rmin, ve(4 * j + 3) + 1e-12);
        worst_gap = std::max({worst_gap, hull_umax - ve(4 * j), ve(4 * j + 1) - hull_umin});
      }
    }
    EXPECT_LT(worst_gap, previous_gap) << k;
    previous_gap = worst_gap;
  }
}

TEST(ControlBounds, HullIsExactOnASegmentFlatAtItsBound) {
  // u = 1 (the bound) with zero rates: every hull point is 1, no conservatism; a constant rate at
  // its bound likewise.
  const ControlParameterization c = hermite(false);
  const ControlBoundConstraints hull(c, 10);
  Vector theta(8);
  theta << 1, 0, 1, 0, 1, 0, 1, 0;
  Vector v(hull.size());
  hull.values(theta, 3.0, v);
  for (int r = 0; r < hull.size(); ++r) {
    const bool is_rate = hull.rows()[r].kind == ControlBoundConstraints::Kind::kRateHull;
    EXPECT_NEAR(v(r), is_rate ? 0.0 : 1.0, 1e-14) << hull.row_name(r, {"u"});
  }
  theta << -1, 2, 1, 2, 3, 2, 5, 2;  // du/dt = 2 throughout (values beyond their bound here)
  hull.values(theta, 3.0, v);
  for (int r = 0; r < hull.size(); ++r)
    if (hull.rows()[r].kind == ControlBoundConstraints::Kind::kRateHull)
      EXPECT_NEAR(v(r), 2.0, 1e-13) << hull.row_name(r, {"u"});
}

TEST(ControlBounds, InfiniteBoundsAndConstantChannelsGiveNoRows) {
  const ControlParameterization c(
      {{ControlKind::kCubicHermite, 3, false}, {ControlKind::kConstant, 1, false}},
      Bounds{Vector::Constant(2, -kInf), Vector::Constant(2, kInf)},
      Bounds{Vector::Constant(2, -kInf), Vector::Constant(2, kInf)});
  EXPECT_EQ(ControlBoundConstraints(c, 10).size(), 0);
}

}  // namespace
}  // namespace updraft
