// Tests of the wind models (MODELS.md section 3): values against hand-computed numbers, analytic
// Jacobians against central differences and nested AD, smoothing, validation.

#include "updraft/problems/wind.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <variant>

namespace updraft {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

constexpr double kPi = 3.14159265358979323846;

WindSample<double> eval(const WindField& f, const Vec3& r) { return f.evaluate<double>(r, 0.0); }
WindSample<double> eval(const WindComponent& c, const Vec3& r) {
  return WindField({c}).evaluate<double>(r, 0.0);
}

// Central-difference Jacobian of W with step h (m).
Mat3 fd_jacobian(const WindField& f, const Vec3& r, double h = 1e-5) {
  Mat3 j;
  for (int k = 0; k < 3; ++k) {
    Vec3 rp = r, rm = r;
    rp(k) += h;
    rm(k) -= h;
    j.col(k) = (eval(f, rp).velocity - eval(f, rm).velocity) / (2.0 * h);
  }
  return j;
}

// Entry-wise |a - b| <= rel |b| + abs.
void expect_matrix_near(const Mat3& a, const Mat3& b, double rel, double abs,
                        const std::string& what) {
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(a(i, k), b(i, k), rel * std::abs(b(i, k)) + abs) << what << " entry " << i << k;
}

// ------------------------------------------------------------------------------------------------
// Hand-computed values. All literals below were computed independently with python3 (plain
// floating-point transcription of MODELS.md section 3, math.cos/exp/abs and ** for pow).

// Allen, Table 2-8: ws = max(1/(1+|1.93 r/41.2 - 0.015|^2.63) - 0.05 r/41.2, 0),
// Wz = (1.55 + 0.10) ws - 0.10.
TEST(AllenThermalTest, Table28Values) {
  AllenThermal a;
  a.x_center_m = 5.0;
  a.y_center_m = -3.0;
  const double expected[][2] = {{0.0, 1.5499736611370294},
                                {10.0, 1.3467347703384278},
                                {30.0, 0.32822651031788996},
                                {41.2, 0.07048618890668054},
                                {80.0, -0.1}};
  for (const auto& e : expected) {
    // Same radius in two directions, at two altitudes (no altitude dependence without downdraft).
    const double c = std::cos(0.7), s = std::sin(0.7);
    const Vec3 p1(5.0 + e[0], -3.0, 50.0), p2(5.0 + e[0] * c, -3.0 + e[0] * s, 10.0);
    for (const Vec3& p : {p1, p2}) {
      const WindSample<double> w = eval(a, p);
      EXPECT_NEAR(w.velocity(2), e[1], 1e-12) << "r = " << e[0];
      EXPECT_EQ(w.velocity(0), 0.0);
      EXPECT_EQ(w.velocity(1), 0.0);
      EXPECT_TRUE(w.time_derivative.isZero(0.0));
    }
  }
}

// Downdraft, thermal_height_m = 100, r1 = 0.36 r2 = 14.832 m: w1 = -pi/6 sin(pi r/r2) on
// (r1, r2), wD = 2.5 w1 (h/100 - 0.5) on 0.5 < h/100 < 0.9, then as above (python3).
TEST(AllenThermalTest, DowndraftValues) {
  AllenThermal a;
  a.downdraft = true;
  a.thermal_height_m = 100.0;
  EXPECT_NO_THROW(a.validate());
  const double expected[][3] = {{20, 70, 0.3413280892831737},   // inside both windows
                                {10, 70, 1.3467347703384278},   // r < r1: no downdraft
                                {20, 40, 0.7728450622928523},   // below 0.5 hi
                                {30, 85, -0.1},                 // ws + wD < 0: clipped
                                {20, 95, 0.7728450622928523}};  // above 0.9 hi
  for (const auto& e : expected) {
    EXPECT_NEAR(eval(a, Vec3(0.0, e[0], e[1])).velocity(2), e[2], 1e-12)
        << "r = " << e[0] << " h = " << e[1];
  }
}

// Cosine thermal, T = WT cos(pi rg^2/(2 rT^2)) exp(f rg^2) for rg^2 <= 3 rT^2, Wz = T + wd
// (python3). Table 3-6 round: rT 30, WT 2, wd -0.1, e 1, f -0.0015.
TEST(CosineThermalTest, Table36RoundValues) {
  CosineThermal c;
  const double expected[][3] = {{0, 0, 1.9},
                                {10, 0, 1.5952637765256914},
                                {20, 10, 0.5072627346645351},
                                {0, 35, -0.2710922781691262},    // sink ring
                                {40, 30, -0.11608708561673778},  // rg = 50 < sqrt(3) 30
                                {60, 0, -0.1}};                  // beyond the cut-off
  for (const auto& e : expected) {
    EXPECT_NEAR(eval(c, Vec3(e[0], e[1], 30.0)).velocity(2), e[2], 1e-12) << e[0] << ", " << e[1];
  }
}

// Table 3-7 oval: e = 0.7 (python3).
TEST(CosineThermalTest, Table37OvalValues) {
  CosineThermal c;
  c.ellipticity = 0.7;
  c.x_center_m = 100.0;
  c.y_center_m = 200.0;
  const double expected[][3] = {{10, 0, 1.7514808567606568},
                                {0, 10, 1.2801616652062082},
                                {20, 10, 0.7406247375977505},
                                {30, -5, 0.5247154924610126}};
  for (const auto& e : expected) {
    EXPECT_NEAR(eval(c, Vec3(100.0 + e[0], 200.0 + e[1], 0.0)).velocity(2), e[2], 1e-12)
        << e[0] << ", " << e[1];
  }
}

// Paper 1's decay with distance, exp(f rg), f = -0.005 1/m (python3).
TEST(CosineThermalTest, DistanceDecayValues) {
  CosineThermal c;
  c.decay = -0.005;
  c.decay_form = CosineDecay::kDistance;
  const double expected[][3] = {{0, 0, 1.9},
                                {10, 0, 1.7735562242832879},
                                {15, 20, 0.7149834419052995},
                                {45, 0, -1.5754655817801875}};
  for (const auto& e : expected) {
    EXPECT_NEAR(eval(c, Vec3(e[0], e[1], 5.0)).velocity(2), e[2], 1e-12) << e[0] << ", " << e[1];
  }
}

// Zhao gradient, w(h) = wg [A s + (1-A)/D s^2] + w_min, s = h - h_min (python3).
TEST(WindGradientTest, Table211Values) {
  WindGradient g;  // h 40..70, w 4..9, A = 1, toward -x
  const double expected[][2] = {{30, 4.0}, {40, 4.0}, {55, 6.5}, {70, 9.0}, {80, 9.0}};
  for (const auto& e : expected) {
    const WindSample<double> w = eval(g, Vec3(3.0, 4.0, e[0]));
    EXPECT_NEAR(w.velocity(0), -e[1], 1e-12) << "h = " << e[0];
    EXPECT_NEAR(w.velocity(1), 0.0, 1e-12);
    EXPECT_EQ(w.velocity(2), 0.0);
  }
  EXPECT_NEAR(eval(g, Vec3(0, 0, 55.0)).jacobian(0, 2), -5.0 / 30.0, 1e-12);
}

TEST(WindGradientTest, Table38Values) {
  WindGradient g;
  g.h_min_m = -1.0;
  g.h_max_m = 100.0;
  g.w_min_mps = 0.0;
  g.w_max_mps = 12.0;
  g.direction_rad = 0.5 * kPi;  // toward +y
  const double expected[][2] = {{-5, 0.0},
                                {0, 0.1188118811881188},
                                {50, 6.0594059405940595},
                                {99, 11.881188118811881},
                                {150, 12.0}};
  for (const auto& e : expected) {
    const WindSample<double> w = eval(g, Vec3(0.0, 0.0, e[0]));
    EXPECT_NEAR(w.velocity(1), e[1], 1e-12) << "h = " << e[0];
    EXPECT_NEAR(w.velocity(0), 0.0, 1e-12);
  }
}

// Other shapes: w(h_max) = w_max for every A (the bracket is wg (h_max - h_min) there).
TEST(WindGradientTest, ShapeValuesAndContinuityAtHmax) {
  const double expected[][3] = {{45, 4.486111111111111, 5.319444444444445},
                                {55, 5.875, 7.375},
                                {65, 7.819444444444445, 8.652777777777779}};
  WindGradient g;
  g.direction_rad = 0.0;
  for (const auto& e : expected) {
    g.shape = 0.5;
    EXPECT_NEAR(eval(g, Vec3(0, 0, e[0])).velocity(0), e[1], 1e-12);
    g.shape = 1.7;
    EXPECT_NEAR(eval(g, Vec3(0, 0, e[0])).velocity(0), e[2], 1e-12);
  }
  for (double a : {0.0, 0.3, 1.0, 1.5, 2.0}) {
    g.shape = a;
    EXPECT_NEAR(eval(g, Vec3(0, 0, 70.0 - 1e-9)).velocity(0), 9.0, 1e-8) << "A = " << a;
    EXPECT_NEAR(eval(g, Vec3(0, 0, 40.0 + 1e-9)).velocity(0), 4.0, 1e-8) << "A = " << a;
  }
}

TEST(UniformWindTest, Values) {
  UniformWind u;
  u.speed_mps = 5.0;
  u.direction_rad = kPi / 6.0;
  const WindSample<double> w = eval(u, Vec3(1, 2, 3));
  EXPECT_NEAR(w.velocity(0), 5.0 * std::sqrt(3.0) / 2.0, 1e-12);
  EXPECT_NEAR(w.velocity(1), 2.5, 1e-12);
  EXPECT_EQ(w.velocity(2), 0.0);
  EXPECT_TRUE(w.jacobian.isZero(0.0));
}

// Allen at horizontal distance sqrt(10^2 + 20^2) (python3: 0.6455698117616213) + Table 2-11
// gradient at h = 50 (4 + 10/6 = 5.666666666666666) + uniform 2 m/s toward +y.
TEST(WindFieldTest, SumOfComponents) {
  WindField f;
  EXPECT_TRUE(f.empty());
  EXPECT_TRUE(eval(f, Vec3(1, 2, 3)).velocity.isZero(0.0));
  f.add(AllenThermal{});
  f.add(WindGradient{});
  UniformWind u;
  u.speed_mps = 2.0;
  u.direction_rad = 0.5 * kPi;
  f.add(u);
  EXPECT_FALSE(f.empty());
  EXPECT_EQ(f.components().size(), 3u);
  const Vec3 p(10.0, 20.0, 50.0);
  const WindSample<double> w = eval(f, p);
  EXPECT_NEAR(w.velocity(0), -5.666666666666666, 1e-12);
  EXPECT_NEAR(w.velocity(1), 2.0, 1e-12);
  EXPECT_NEAR(w.velocity(2), 0.6455698117616213, 1e-12);
  Mat3 sum = Mat3::Zero();
  for (const WindComponent& c : f.components()) sum += eval(c, p).jacobian;
  expect_matrix_near(w.jacobian, sum, 0.0, 1e-15, "sum of Jacobians");
  const WindField copy = f;  // copyable
  EXPECT_EQ(eval(copy, p).velocity, w.velocity);
  // The field computes each direction's cosine and sine once, when the component is added, and
  // evaluates exactly as the components do on their own (both constructors).
  EXPECT_EQ(f.direction(0)[0], 1.0);
  EXPECT_EQ(f.direction(0)[1], 0.0);
  EXPECT_EQ(f.direction(1)[0], std::cos(kPi));
  EXPECT_EQ(f.direction(2)[1], std::sin(0.5 * kPi));
  const WindField built(f.components());
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(built.direction(i), f.direction(i));
  Vec3 own = Vec3::Zero();
  for (const WindComponent& c : f.components()) own += eval(c, p).velocity;
  EXPECT_EQ(eval(built, p).velocity, own);
}

// cosine_phases() picks the first two cosine thermals with exp(f rg^2) decay (not the distance
// decay form) and their phases; evaluate_with_phases() given the cosines and sines of those
// phases evaluates as evaluate() does, inside the thermal, in its cut-off band (smoothed and
// exact) and outside.
TEST(WindFieldTest, EvaluateWithPhasesMatchesEvaluate) {
  CosineThermal round, far, distance, third;
  far.x_center_m = 40.0;
  far.smoothing_m = 0.5;
  distance.decay_form = CosineDecay::kDistance;
  distance.decay = -0.005;
  third.y_center_m = -30.0;
  WindField f({distance, round, WindGradient{}, far, third});
  for (const Vec3& r : {Vec3(3.0, -4.0, 20.0), Vec3(35.0, 12.0, 55.0), Vec3(40.0, 45.0, 60.0),
                        Vec3(-47.0, 5.0, 41.0), Vec3(200.0, 0.0, 65.0)}) {
    const CosineThermal* thermal[2];
    double phase[2];
    ASSERT_EQ(f.cosine_phases(r, thermal, phase), 2);
    EXPECT_EQ(thermal[0], &std::get<CosineThermal>(f.components()[1]));
    EXPECT_EQ(thermal[1], &std::get<CosineThermal>(f.components()[3]));
    for (int n = 0; n < 2; ++n) {
      const double ex = r(0) - thermal[n]->x_center_m, ey = r(1) - thermal[n]->y_center_m;
      EXPECT_NEAR(phase[n], kPi * (ex * ex + ey * ey) / (2.0 * 30.0 * 30.0), 1e-12);
    }
    const WindSample<double> w =
        f.evaluate_with_phases(r, 0.0, thermal, {std::cos(phase[0]), std::cos(phase[1])},
                               {std::sin(phase[0]), std::sin(phase[1])});
    const WindSample<double> ref = eval(f, r);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(w.velocity(i), ref.velocity(i), 1e-14) << i;
    expect_matrix_near(w.jacobian, ref.jacobian, 1e-13, 1e-15, "Jacobian");
  }
  WindField none({distance, WindGradient{}});
  const CosineThermal* thermal[2];
  double phase[2];
  EXPECT_EQ(none.cosine_phases(Vec3(1.0, 2.0, 3.0), thermal, phase), 0);
  EXPECT_EQ(thermal[0], nullptr);
  EXPECT_EQ(phase[1], 0.0);
}

// ------------------------------------------------------------------------------------------------
// Jacobians.

struct Case {
  std::string name;
  WindField field;
  Vec3 lo, hi;                                 // sampling box
  std::function<bool(const Vec3&)> near_kink;  // points to skip for the exact model
};

constexpr double kRZero = 57.48079309403737;   // Allen ws = 0 crossing, python3 bisection
constexpr double kRAbs = 0.32020725388601035;  // Allen k1 r/r2 + k3 = 0: r = 0.015 * 41.2 / 1.93

std::vector<Case> cases(double smoothing) {
  std::vector<Case> out;
  const double tol = 1e-3 + 2.0 * smoothing;  // exact: 1e-3 from kinks; smoothed: band edges ok
  auto off_kink = [](double v, double k, double d) { return std::abs(v - k) < d; };
  {
    AllenThermal a;
    a.x_center_m = 3.0;
    a.y_center_m = -2.0;
    a.smoothing_m = smoothing;
    const double sm = smoothing;
    out.push_back(
        {"allen", WindField({a}), Vec3(-80, -80, 0), Vec3(80, 80, 100), [=](const Vec3& p) {
           if (sm > 0) return false;
           const double r = std::hypot(p(0) - 3.0, p(1) + 2.0);
           return r < tol || off_kink(r, kRAbs, tol) || off_kink(r, kRZero, tol);
         }});
    // Near the centre, to exercise the abs band and the centre blend, and around ws = 0.
    const auto allen_kinks = out.back().near_kink;
    out.push_back({"allen_core", WindField({a}), Vec3(2, -3, 0), Vec3(4, -1, 10), allen_kinks});
    out.push_back(
        {"allen_centre", WindField({a}), Vec3(2.88, -2.12, 0), Vec3(3.12, -1.88, 10), allen_kinks});
    out.push_back({"allen_zero", WindField({a}), Vec3(3 + kRZero - 1, -2.5, 0),
                   Vec3(3 + kRZero + 1, -1.5, 10), allen_kinks});
    a.downdraft = true;
    a.thermal_height_m = 100.0;
    out.push_back({"allen_downdraft", WindField({a}), Vec3(-45, -45, 40), Vec3(45, 45, 100),
                   [=](const Vec3& p) {
                     if (sm > 0) return false;
                     const double r = std::hypot(p(0) - 3.0, p(1) + 2.0);
                     const double r1 = 0.36 * 41.2;
                     // ws + wD crossings are not located here: skip by value of the exact model.
                     AllenThermal probe = a;
                     probe.smoothing_m = 0;
                     return r < tol || off_kink(r, kRAbs, tol) || off_kink(r, r1, tol) ||
                            off_kink(r, 41.2, tol) || off_kink(p(2), 50, tol) ||
                            off_kink(p(2), 90, tol) ||
                            std::abs(eval(probe, p).velocity(2) + 0.1) < 1e-3;
                   }});
  }
  for (int k = 0; k < 3; ++k) {
    CosineThermal c;
    c.x_center_m = -4.0;
    c.y_center_m = 6.0;
    c.smoothing_m = smoothing;
    if (k == 1) c.ellipticity = 0.7;
    if (k == 2) {
      c.decay = -0.005;
      c.decay_form = CosineDecay::kDistance;
    }
    const double e = c.ellipticity;
    const double sm = smoothing;
    const bool cone = k == 2;
    auto kinks = [=](const Vec3& p) {
      if (sm > 0) return false;
      const double rg = std::hypot(e * (p(0) + 4.0), (p(1) - 6.0) / e);
      // The cone of exp(f rg) has curvature ~ f / rg: central differences need rg >> h there.
      return off_kink(rg, std::sqrt(3.0) * 30.0, tol) || (cone && rg < 0.02);
    };
    out.push_back(
        {"cosine" + std::to_string(k), WindField({c}), Vec3(-80, -80, 0), Vec3(80, 80, 10), kinks});
    // Thin boxes across the cut-off (along x) and around the centre.
    const double xcut = -4.0 + std::sqrt(3.0) * 30.0 / e;
    out.push_back({"cosine_cut" + std::to_string(k), WindField({c}), Vec3(xcut - 0.2, 5.9, 0),
                   Vec3(xcut + 0.2, 6.1, 1), kinks});
    out.push_back({"cosine_centre" + std::to_string(k), WindField({c}), Vec3(-4.15, 5.85, 0),
                   Vec3(-3.85, 6.15, 1), kinks});
  }
  for (double shape : {1.0, 0.4, 1.8}) {
    WindGradient g;
    g.shape = shape;
    g.direction_rad = 2.0;
    g.smoothing_m = smoothing;
    const double sm = smoothing;
    auto kinks = [=](const Vec3& p) {
      return sm == 0 && (off_kink(p(2), 40, tol) || off_kink(p(2), 70, tol));
    };
    const std::string name = "gradient_A" + std::to_string(shape);
    out.push_back({name, WindField({g}), Vec3(-10, -10, 30), Vec3(10, 10, 80), kinks});
    out.push_back({name + "_lo", WindField({g}), Vec3(-1, -1, 39.8), Vec3(1, 1, 40.2), kinks});
    out.push_back({name + "_hi", WindField({g}), Vec3(-1, -1, 69.8), Vec3(1, 1, 70.2), kinks});
  }
  {
    UniformWind u;
    u.speed_mps = 3.0;
    u.direction_rad = 1.0;
    AllenThermal a;
    a.smoothing_m = smoothing;
    WindGradient g;
    g.smoothing_m = smoothing;
    const double sm = smoothing;
    out.push_back(
        {"sum", WindField({u, a, g}), Vec3(-30, -30, 35), Vec3(30, 30, 75), [=](const Vec3& p) {
           const double r = std::hypot(p(0), p(1));
           return sm == 0 && (r < tol || off_kink(r, kRAbs, tol) || off_kink(p(2), 40, tol) ||
                              off_kink(p(2), 70, tol));
         }});
  }
  return out;
}

Vec3 random_point(std::mt19937& rng, const Vec3& lo, const Vec3& hi) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  return lo + (hi - lo).cwiseProduct(Vec3(u(rng), u(rng), u(rng)));
}

class JacobianTest : public ::testing::TestWithParam<double> {};

// Analytic dW/dr vs central differences (h = 1e-5 m): relative 1e-6 plus absolute 1e-8.
TEST_P(JacobianTest, MatchesCentralDifferences) {
  std::mt19937 rng(42);
  for (const Case& c : cases(GetParam())) {
    ASSERT_NO_THROW(c.field.validate()) << c.name;
    int checked = 0;
    for (int n = 0; n < 400 && checked < 150; ++n) {
      const Vec3 p = random_point(rng, c.lo, c.hi);
      if (c.near_kink(p)) continue;
      ++checked;
      expect_matrix_near(eval(c.field, p).jacobian, fd_jacobian(c.field, p), 1e-6, 1e-8,
                         c.name + " at " + std::to_string(p(0)) + "," + std::to_string(p(1)) + "," +
                             std::to_string(p(2)));
    }
    EXPECT_GE(checked, 100) << c.name;
  }
}

// The Jacobian by forward AD (T = Jet<3>, r seeded) equals the analytic Jacobian; the derivatives
// of the analytic Jacobian (second derivatives of W) are symmetric; Jet2<3> reproduces the
// double values, the Jacobian and the Jet<3> second derivatives.
TEST_P(JacobianTest, NestedAutodiffIsConsistent) {
  std::mt19937 rng(7);
  for (const Case& c : cases(GetParam())) {
    int checked = 0;
    for (int n = 0; n < 200 && checked < 60; ++n) {
      const Vec3 p = random_point(rng, c.lo, c.hi);
      if (c.near_kink(p)) continue;
      ++checked;
      const WindSample<double> wd = eval(c.field, p);

      Eigen::Matrix<Jet<3>, 3, 1> rj;
      for (int k = 0; k < 3; ++k) rj(k) = make_variable<3>(p(k), k);
      const WindSample<Jet<3>> wj = c.field.evaluate<Jet<3>>(rj, Jet<3>(0.0));
      Mat3 ad_jac;
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(wj.velocity(i).value(), wd.velocity(i), 1e-14) << c.name;
        for (int k = 0; k < 3; ++k) {
          ad_jac(i, k) = wj.velocity(i).derivatives()(k);
          EXPECT_NEAR(wj.jacobian(i, k).value(), wd.jacobian(i, k), 1e-14) << c.name;
        }
      }
      expect_matrix_near(ad_jac, wd.jacobian, 1e-10, 1e-13, c.name + " AD vs analytic");
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          for (int k = 0; k < 3; ++k) {
            const double hjk = wj.jacobian(i, j).derivatives()(k);
            const double hkj = wj.jacobian(i, k).derivatives()(j);
            EXPECT_NEAR(hjk, hkj, 1e-9 * std::abs(hjk) + 1e-12) << c.name << " symmetry";
          }

      Eigen::Matrix<Jet2<3>, 3, 1> r2;
      for (int k = 0; k < 3; ++k) r2(k) = make_variable2<3>(p(k), k);
      const WindSample<Jet2<3>> w2 = c.field.evaluate<Jet2<3>>(r2, make_constant2<3>(0.0));
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(value_of(w2.velocity(i)), wd.velocity(i), 1e-14) << c.name;
        for (int j = 0; j < 3; ++j) {
          EXPECT_NEAR(w2.velocity(i).value().derivatives()(j), wd.jacobian(i, j),
                      1e-10 * std::abs(wd.jacobian(i, j)) + 1e-13)
              << c.name;
          EXPECT_NEAR(value_of(w2.jacobian(i, j)), wd.jacobian(i, j), 1e-14) << c.name;
          for (int k = 0; k < 3; ++k) {
            const double h2 = w2.velocity(i).derivatives()(j).derivatives()(k);
            const double h1 = wj.jacobian(i, j).derivatives()(k);
            EXPECT_NEAR(h2, h1, 1e-9 * std::abs(h1) + 1e-12) << c.name << " Hessian";
          }
        }
      }
    }
    EXPECT_GE(checked, 40) << c.name;
  }
}

INSTANTIATE_TEST_SUITE_P(ExactAndSmoothed, JacobianTest, ::testing::Values(0.0, 0.1),
                         [](const auto& info) { return info.param == 0.0 ? "exact" : "smoothed"; });

// ------------------------------------------------------------------------------------------------
// Smoothing (w = 0.1 m).

constexpr double kW = 0.1;

// Compares smoothed and exact models along a line p(s) = origin + s dir for s in [s0, s1]:
// identical outside |s - kink| < band (for every kink), within `bound` inside.
void check_bands(const WindComponent& exact, const WindComponent& smooth, const Vec3& origin,
                 const Vec3& dir, double s0, double s1, const std::vector<double>& kinks,
                 double band, double bound, const std::string& what) {
  int inside = 0, outside = 0;
  for (int n = 0; n <= 4000; ++n) {
    const double s = s0 + (s1 - s0) * n / 4000.0;
    const Vec3 p = origin + s * dir;
    const WindSample<double> we = eval(exact, p), ws = eval(smooth, p);
    bool in_band = false;
    for (double k : kinks) in_band = in_band || std::abs(s - k) <= band;
    if (in_band) {
      ++inside;
      EXPECT_LE((we.velocity - ws.velocity).cwiseAbs().maxCoeff(), bound) << what << " s = " << s;
    } else {
      ++outside;
      EXPECT_LE((we.velocity - ws.velocity).cwiseAbs().maxCoeff(), 1e-12) << what << " s = " << s;
      EXPECT_LE((we.jacobian - ws.jacobian).cwiseAbs().maxCoeff(), 1e-12) << what << " s = " << s;
    }
  }
  EXPECT_GT(inside, 5) << what;
  EXPECT_GT(outside, 100) << what;
}

// One-sided difference quotients of W along dir at p: (W(p + h d) - W(p))/h and (W(p) - W(p - h
// d))/h.
std::pair<Vec3, Vec3> one_sided(const WindComponent& c, const Vec3& p, const Vec3& dir, double h) {
  const Vec3 w0 = eval(c, p).velocity;
  return {(eval(c, p + h * dir).velocity - w0) / h, (w0 - eval(c, p - h * dir).velocity) / h};
}

TEST(SmoothingTest, GradientClamps) {
  WindGradient e, s;
  s.smoothing_m = kW;
  // Documented bound |wg| max(A, 2 - A) 3w/16, for A = 1 and A = 1.6.
  for (double a : {1.0, 1.6}) {
    e.shape = s.shape = a;
    const double bound = (5.0 / 30.0) * std::max(a, 2.0 - a) * 3.0 * kW / 16.0;
    check_bands(e, s, Vec3(0, 0, 0), Vec3(0, 0, 1), 35.0, 75.0, {40.0, 70.0}, kW, bound + 1e-15,
                "gradient A=" + std::to_string(a));
    for (double hk : {40.0, 70.0}) {
      const Vec3 p(0, 0, hk);
      auto [up, down] = one_sided(s, p, Vec3(0, 0, 1), 1e-6);
      EXPECT_NEAR(up(0), down(0), 1e-4) << "smoothed slope continuous at h = " << hk;
      EXPECT_NEAR(eval(s, p + Vec3(0, 0, 1e-9)).jacobian(0, 2),
                  eval(s, p - Vec3(0, 0, 1e-9)).jacobian(0, 2), 1e-6);
      auto [eu, ed] = one_sided(e, p, Vec3(0, 0, 1), 1e-6);
      EXPECT_GT(std::abs(eu(0) - ed(0)), 0.05) << "the exact model has a kink at h = " << hk;
    }
  }
}

TEST(SmoothingTest, AllenKinks) {
  AllenThermal e, s;
  s.smoothing_m = kW;
  const double scale = 1.55 + 0.10, r2 = 41.2, k1 = 1.93, k2 = 2.63;
  const Vec3 dir = Vec3(0.6, 0.8, 0.0);
  // Centre: 0 <= r - rho <= 3w/8, |dws/dr| <= (|k4| + k1 k2)/r2 for |u| <= 1.
  const double centre_bound = scale * (0.05 + k1 * k2) / r2 * 3.0 * kW / 8.0;
  // |u| band (half-width k1 w/r2 in u, w metres in r): |d ws| <= k2 (2 b)^(k2-1) 3b/8.
  const double bu = k1 * kW / r2;
  const double abs_bound = scale * k2 * std::pow(2.0 * bu, k2 - 1.0) * 3.0 * bu / 8.0;
  check_bands(e, s, Vec3(0, 0, 50), dir, 0.0, 3.0, {0.0, kRAbs}, kW,
              std::max(centre_bound, abs_bound), "allen centre and |u|");
  // max(ws, 0): band w/r2 in ws, |dws/dr| = 0.0042/m at the crossing -> +-0.58 m; test +-1 m.
  check_bands(e, s, Vec3(0, 0, 50), dir, 50.0, 65.0, {kRZero}, 1.0, scale * 3.0 * kW / (16.0 * r2),
              "allen max");
  // Smoothed slopes are continuous across the former kinks (in the direction dir and across
  // the centre).
  for (double rk : {kRZero, kRAbs}) {
    auto [up, down] = one_sided(s, Vec3(0, 0, 50) + rk * dir, dir, 1e-7);
    EXPECT_NEAR(up(2), down(2), 1e-4) << "r = " << rk;
  }
  auto [up, down] = one_sided(s, Vec3(0, 0, 50), dir, 1e-7);
  EXPECT_NEAR(up(2), down(2), 1e-6) << "centre";
  EXPECT_NEAR(eval(s, Vec3(0, 0, 50)).jacobian(2, 0), 0.0, 1e-15);
  auto [eu, ed] = one_sided(e, Vec3(0, 0, 50), dir, 1e-7);
  EXPECT_GT(std::abs(eu(2) - ed(2)), 1e-3) << "the exact model has a cone at the centre";
  auto [zu, zd] = one_sided(e, Vec3(0, 0, 50) + kRZero * dir, dir, 1e-7);
  EXPECT_GT(std::abs(zu(2) - zd(2)), 1e-3) << "the exact model has a kink at ws = 0";
}

TEST(SmoothingTest, CosineCutoffAndDistanceCone) {
  CosineThermal e, s;
  s.smoothing_m = kW;
  const double rt = 30.0, rcut = std::sqrt(3.0) * rt;
  const double b = kW * kPi * std::sqrt(3.0) / rt;
  // WT exp(f rg^2) 3b/16 with rg^2 >= (rcut - 2w)^2 in the band.
  const double bound = 2.0 * std::exp(-0.0015 * (rcut - 2 * kW) * (rcut - 2 * kW)) * 3.0 * b / 16.0;
  // The band is w metres in rg to first order; allow 1.5 w for the curvature of cos.
  check_bands(e, s, Vec3(0, 0, 0), Vec3(1, 0, 0), 45.0, 60.0, {rcut}, 1.5 * kW, bound, "cut-off");
  auto [up, down] = one_sided(s, Vec3(rcut, 0, 0), Vec3(1, 0, 0), 1e-7);
  EXPECT_NEAR(up(2), down(2), 1e-4);
  auto [eu, ed] = one_sided(e, Vec3(rcut, 0, 0), Vec3(1, 0, 0), 1e-7);
  // Exact slope just inside: WT pi sqrt(3)/rT exp(3 f rT^2) (python3: 0.0640955...) vs 0 outside.
  EXPECT_NEAR(ed(2), 2.0 * kPi * std::sqrt(3.0) / rt * std::exp(-0.0015 * 3 * rt * rt), 1e-5);
  EXPECT_NEAR(eu(2), 0.0, 1e-8);

  e.decay_form = s.decay_form = CosineDecay::kDistance;
  e.decay = s.decay = -0.005;
  // Centre cone of exp(f rg): |dT/drg| <= WT |f| = 0.01, r shift <= 3w/8.
  check_bands(e, s, Vec3(0, 0, 0), Vec3(0.8, -0.6, 0), 0.0, 5.0, {0.0}, kW,
              2.0 * 0.005 * 3.0 * kW / 8.0 + 1e-15, "distance cone");
  auto [cu, cd] = one_sided(s, Vec3(0, 0, 0), Vec3(0.8, -0.6, 0), 1e-7);
  EXPECT_NEAR(cu(2), cd(2), 1e-6);
}

TEST(SmoothingTest, DowndraftWindows) {
  AllenThermal e, s;
  e.downdraft = s.downdraft = true;
  e.thermal_height_m = s.thermal_height_m = 100.0;
  s.smoothing_m = kW;
  EXPECT_NO_THROW(s.validate());
  // Along h at r = 20 m: windows at h = 50 (kink) and h = 90 (jump of |wD| = |w1|).
  const double w1 = kPi / 6.0 * std::sin(kPi * 20.0 / 41.2);
  check_bands(e, s, Vec3(20, 0, 0), Vec3(0, 0, 1), 45.0, 95.0, {50.0, 90.0}, kW,
              1.65 * w1 * 1.0 + 1e-12, "downdraft h");
  auto [up, down] = one_sided(s, Vec3(20, 0, 90), Vec3(0, 0, 1), 1e-7);
  EXPECT_NEAR(up(2), down(2), 1e-3 * std::abs(up(2)) + 1e-6);
}

// ------------------------------------------------------------------------------------------------
// Validation.

void expect_invalid(const WindComponent& c, const std::string& field, const std::string& value) {
  const std::string type = std::visit([](const auto& m) { return std::string(m.kTypeName); }, c);
  try {
    std::visit([](const auto& m) { m.validate(); }, c);
    ADD_FAILURE() << type << ": no exception for " << field;
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(field), std::string::npos) << what;
    EXPECT_NE(what.find("got " + value), std::string::npos) << what;
  }
  // Through a field, at index 1: "wind component 1 (type): field ...".
  try {
    WindField({UniformWind{}, c}).validate();
    ADD_FAILURE() << type << ": no exception from WindField for " << field;
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("wind component 1 (" + type + "): " + field, 0), 0u) << what;
    EXPECT_NE(what.find("got " + value), std::string::npos) << what;
  }
}

TEST(ValidationTest, DefaultsAreValid) {
  EXPECT_NO_THROW(
      WindField({AllenThermal{}, CosineThermal{}, WindGradient{}, UniformWind{}}).validate());
}

// Issue 34: a thermal radius of 1e-9 m made the box solvers' problem non-finite (INVALID_PROBLEM)
// while Ipopt and the SQP converged on it; every backend now gets it refused at once.
TEST(ValidationTest, ThermalRadiiBelowTheMinimumAreRefused) {
  AllenThermal a;
  a.outer_radius_m = 1e-9;
  expect_invalid(a, "outer_radius_m must be >= 1 m", "1e-09");
  a.outer_radius_m = kMinThermalRadiusM;
  EXPECT_NO_THROW(a.validate());
  CosineThermal c;
  c.radius_m = 0.5;
  expect_invalid(c, "radius_m must be >= 1 m", "0.5");
  c.radius_m = kMinThermalRadiusM;
  EXPECT_NO_THROW(c.validate());
}

TEST(ValidationTest, AllenThermal) {
  AllenThermal a;
  a.outer_radius_m = -3;
  expect_invalid(a, "outer_radius_m", "-3");
  a = {};
  a.peak_mps = 0;
  expect_invalid(a, "peak_mps", "0");
  a = {};
  a.k3 = NAN;
  expect_invalid(a, "k3", "nan");
  a = {};
  a.x_center_m = INFINITY;
  expect_invalid(a, "x_center_m", "inf");
  a = {};
  a.k2 = 0.5;
  expect_invalid(a, "k2", "0.5");
  a = {};
  a.smoothing_m = -0.1;
  expect_invalid(a, "smoothing_m", "-0.1");
  a = {};
  a.environmental_sink_mps = 2.0;
  expect_invalid(a, "environmental_sink_mps", "2");
  a = {};
  a.downdraft = true;  // thermal_height_m = 0
  expect_invalid(a, "thermal_height_m", "0");
  a.thermal_height_m = 100;
  a.downdraft_inner_ratio = 1.2;
  expect_invalid(a, "downdraft_inner_ratio", "1.2");
}

TEST(ValidationTest, CosineThermal) {
  CosineThermal c;
  c.radius_m = 0;
  expect_invalid(c, "radius_m", "0");
  c = {};
  c.strength_mps = -2;
  expect_invalid(c, "strength_mps", "-2");
  c = {};
  c.ellipticity = -0.7;
  expect_invalid(c, "ellipticity", "-0.7");
  c = {};
  c.decay = 0.01;
  expect_invalid(c, "decay", "0.01");
  c = {};
  c.surrounding_sink_mps = NAN;
  expect_invalid(c, "surrounding_sink_mps", "nan");
  c = {};
  c.smoothing_m = 10;  // > rT / (pi sqrt 3) = 5.51 m
  expect_invalid(c, "smoothing_m", "10");
}

TEST(ValidationTest, WindGradient) {
  WindGradient g;
  g.h_max_m = 40;
  expect_invalid(g, "h_max_m", "40");
  g = {};
  g.shape = 2.5;
  expect_invalid(g, "shape", "2.5");
  g = {};
  g.shape = -0.1;
  expect_invalid(g, "shape", "-0.1");
  g = {};
  g.w_max_mps = INFINITY;
  expect_invalid(g, "w_max_mps", "inf");
  g = {};
  g.smoothing_m = -1;
  expect_invalid(g, "smoothing_m", "-1");
  g = {};
  g.smoothing_m = 20;  // > (70 - 40)/2
  expect_invalid(g, "smoothing_m", "20");
}

TEST(ValidationTest, UniformWind) {
  UniformWind u;
  u.speed_mps = -1;
  expect_invalid(u, "speed_mps", "-1");
  u = {};
  u.direction_rad = NAN;
  expect_invalid(u, "direction_rad", "nan");
}

}  // namespace
}  // namespace updraft
