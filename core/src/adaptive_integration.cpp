#include "updraft/core/adaptive_integration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

namespace updraft {

void AdaptiveIntegrationOptions::validate() const {
  auto fail = [](const char* field, const char* rule, double v) {
    std::ostringstream os;
    os << "AdaptiveIntegrationOptions." << field << " must be " << rule << ", got " << v;
    throw std::invalid_argument(os.str());
  };
  if (!(std::isfinite(relative_tolerance) && relative_tolerance > 0.0))
    fail("relative_tolerance", "finite and > 0", relative_tolerance);
  if (!(std::isfinite(absolute_tolerance) && absolute_tolerance > 0.0))
    fail("absolute_tolerance", "finite and > 0", absolute_tolerance);
  if (max_steps < 1) fail("max_steps", ">= 1", max_steps);
}

namespace {

// Dormand & Prince (1980), RK5(4)7M: nodes c, matrix a, 5th-order weights b (FSAL) and the
// difference e = b - b* to the embedded 4th-order weights.
constexpr double kC[7] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0};
constexpr double kA[7][6] = {
    {},
    {1.0 / 5},
    {3.0 / 40, 9.0 / 40},
    {44.0 / 45, -56.0 / 15, 32.0 / 9},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
    {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}};
constexpr double kE[7] = {71.0 / 57600,      0.0,        -71.0 / 16695, 71.0 / 1920,
                          -17253.0 / 339200, 22.0 / 525, -1.0 / 40};

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kMinStepUlps = 16.0;  // the smallest step, in units of eps |t|

std::string format_g(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

}  // namespace

AdaptiveIntegrationResult integrate_adaptive(const Ocp& ocp,
                                             const ControlParameterization& controls,
                                             const Vector& theta, const Vector& p, double tf,
                                             const Vector& x0,
                                             const AdaptiveIntegrationOptions& options) {
  options.validate();
  if (!(std::isfinite(tf) && tf > 0.0))
    throw std::invalid_argument("integrate_adaptive: tf must be finite and > 0");
  const int nx = ocp.dimensions().nx, nu = ocp.dimensions().nu;
  if (x0.size() != nx || theta.size() != controls.num_parameters() ||
      p.size() != ocp.dimensions().np || controls.num_controls() != nu)
    throw std::invalid_argument("integrate_adaptive: sizes do not match the OCP");

  // Break points: every channel's nodes, in normalized time.
  std::set<double> breaks = {0.0, 1.0};
  for (const ControlChannelSpec& ch : controls.channels())
    if (ch.kind != ControlKind::kConstant)
      for (int j = 1; j < ch.segments; ++j) breaks.insert(static_cast<double>(j) / ch.segments);
  std::vector<double> times;
  for (double tau : breaks) times.push_back(tau * tf);
  times.back() = tf;
  const PieceControl control = [&](double t, int piece, VectorRef u) {
    // The control of the piece (its middle), at instant t.
    const double mid = 0.5 * (times[piece] + times[piece + 1]) / tf;
    controls.evaluate(theta, tf, std::clamp(t / tf, 0.0, 1.0), mid, u);
  };
  return integrate_adaptive_pieces(ocp, times, control, p, x0, options);
}

AdaptiveIntegrationResult integrate_adaptive_pieces(const Ocp& ocp,
                                                    const std::vector<double>& breaks,
                                                    const PieceControl& control, const Vector& p,
                                                    const Vector& x0,
                                                    const AdaptiveIntegrationOptions& options) {
  options.validate();
  const int nx = ocp.dimensions().nx, nu = ocp.dimensions().nu;
  if (x0.size() != nx || p.size() != ocp.dimensions().np)
    throw std::invalid_argument("integrate_adaptive_pieces: sizes do not match the OCP");
  if (breaks.size() < 2)
    throw std::invalid_argument("integrate_adaptive_pieces: needs at least two break points");
  for (std::size_t i = 0; i < breaks.size(); ++i)
    if (!std::isfinite(breaks[i]) || (i > 0 && !(breaks[i] > breaks[i - 1])))
      throw std::invalid_argument(
          "integrate_adaptive_pieces: break points must be finite and strictly increasing");
  const double span = breaks.back() - breaks.front();

  AdaptiveIntegrationResult out;
  Vector x = x0, xn(nx), u(nu), err(nx), k[7];
  for (auto& ki : k) ki.resize(nx);
  int steps = 0;
  double h = 0.0;
  for (std::size_t piece = 0; piece + 1 < breaks.size(); ++piece) {
    const double t0 = breaks[piece], t1 = breaks[piece + 1];
    auto f = [&](double t, const Vector& state, Vector& xdot) {
      control(t, static_cast<int>(piece), u);
      ocp.dynamics(t, state, u, p, xdot);
    };
    double t = t0;
    if (h <= 0.0) h = std::min(t1 - t0, 1e-3 * span);
    f(t, x, k[0]);
    while (t < t1) {
      if (++steps > options.max_steps) {
        out.message = "more than " + std::to_string(options.max_steps) + " steps (at t = " +
                      format_g(t) + " s)";
        out.x_final = x;
        return out;
      }
      const bool last = t + h >= t1;
      const double step = last ? t1 - t : h;
      // Below 16 eps |t| a step no longer moves t by itself (t + h rounds to t, or nearly): the
      // error control is asking for a step the arithmetic cannot take, at a singularity or a
      // stiff point of the trajectory. Stop there, as CVODE and MATLAB's ode45 do, instead of
      // spending the step budget in place. (The last step of a piece may be shorter: it ends
      // exactly at the break.)
      const double h_min = kMinStepUlps * kEps * std::max(std::abs(t), std::abs(t1));
      if (!last && step < h_min) {
        out.message = "step size underflow at t = " + format_g(t) + " s (h = " + format_g(step) +
                      " s, below 16 eps |t|): the trajectory is singular or stiff there";
        out.x_final = x;
        return out;
      }
      for (int s = 1; s < 7; ++s) {
        xn = x;
        for (int j = 0; j < s; ++j) xn += (step * kA[s][j]) * k[j];
        f(t + kC[s] * step, xn, k[s]);
      }
      // xn holds the 5th-order solution (stage 7's argument; FSAL: k[6] = f(t + step, xn)).
      err.setZero();
      for (int s = 0; s < 7; ++s) err += (step * kE[s]) * k[s];
      double norm = 0.0;
      for (int i = 0; i < nx; ++i) {
        const double sc = options.absolute_tolerance +
                          options.relative_tolerance * std::max(std::abs(x(i)), std::abs(xn(i)));
        norm = std::max(norm, std::abs(err(i)) / sc);
      }
      if (!std::isfinite(norm) || !xn.allFinite()) {
        if (step < std::max(h_min, 1e-14 * span)) {
          out.message = "non-finite state at t = " + format_g(t) + " s";
          out.x_final = x;
          return out;
        }
        h = 0.25 * step;
        ++out.rejected_steps;
        continue;
      }
      const double factor = norm == 0.0 ? 5.0 : std::clamp(0.9 * std::pow(norm, -0.2), 0.2, 5.0);
      if (norm <= 1.0) {
        t = last ? t1 : t + step;
        x = xn;
        k[0] = k[6];
        ++out.accepted_steps;
        if (!last || factor < 1.0) h = step * factor;
      } else {
        h = step * std::max(factor, 0.1);
        ++out.rejected_steps;
      }
    }
  }
  out.ok = true;
  out.x_final = x;
  return out;
}

}  // namespace updraft
