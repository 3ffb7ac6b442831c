#include "updraft/core/mesh_error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace updraft {

MeshErrorEstimate estimate_shooting_error(const MultipleShooting& ms, const ConstVectorRef& z,
                                          const AdaptiveIntegrationOptions& options) {
  if (z.size() != ms.num_variables())
    throw std::invalid_argument("estimate_shooting_error: z has the wrong size");
  const Ocp& ocp = ms.ocp();
  const int nx = ocp.dimensions().nx, np = ocp.dimensions().np, N = ms.steps();
  const ControlParameterization& controls = ms.controls();
  const Vector theta = z.segment(ms.theta_offset(), controls.num_parameters());
  const Vector p = z.segment(ms.p_offset(), np);
  const double tf = z(ms.tf_index());
  Vector scale = Vector::Ones(nx);
  for (int k = 0; k <= N; ++k)
    for (int i = 0; i < nx; ++i)
      scale(i) = std::max(scale(i), 1.0 + std::abs(z(ms.state_index(k) + i)));
  MeshErrorEstimate est;
  est.interval_error = Vector::Zero(N);
  for (int k = 0; k < N; ++k) {
    const double mid = (k + 0.5) / N;
    const std::vector<double> breaks = {tf * k / N, tf * (k + 1) / N};
    const PieceControl control = [&](double t, int, VectorRef u) {
      controls.evaluate(theta, tf, std::clamp(t / tf, 0.0, 1.0), mid, u);
    };
    const AdaptiveIntegrationResult r = integrate_adaptive_pieces(
        ocp, breaks, control, p, z.segment(ms.state_index(k), nx), options);
    if (!r.ok) {
      est.ok = false;
      est.message = "step " + std::to_string(k) + ": " + r.message;
      est.interval_error(k) = std::numeric_limits<double>::infinity();
      continue;
    }
    double e = 0.0;
    for (int i = 0; i < nx; ++i)
      e = std::max(e, std::abs(r.x_final(i) - z(ms.state_index(k + 1) + i)) / scale(i));
    est.interval_error(k) = e;
  }
  for (int k = 0; k < N; ++k) est.max_error = std::max(est.max_error, est.interval_error(k));
  return est;
}

}  // namespace updraft
