#include "trajectory_output.hpp"

#include <fmt/format.h>

#include <cmath>

#include "command.hpp"
#include "output.hpp"

namespace updraft::cli {

void check_trajectory_finite(const Trajectory& tr) {
  for (int k = 0; k < tr.t.size(); ++k) {
    if (!std::isfinite(tr.t(k)) || !tr.x.row(k).allFinite() || !tr.u.row(k).allFinite()) {
      throw NumericalError(fmt::format(
          "the simulation produced a non-finite state or control at step {} (t = {:.6g} s)", k,
          tr.t(k)));
    }
  }
}

std::string trajectory_csv(const Trajectory& tr, const WindField& wind) {
  CsvWriter csv({"t", "x", "y", "h", "V", "gamma", "psi", "phi", "CL", "Wx", "Wy", "Wz"});
  std::vector<double> row(12);
  for (int k = 0; k < tr.t.size(); ++k) {
    const Eigen::Vector3d r = tr.x.row(k).head<3>().transpose();
    const WindSample<double> w = wind.evaluate<double>(r, tr.t(k));
    row[0] = tr.t(k);
    for (int i = 0; i < 6; ++i) row[1 + i] = tr.x(k, i);
    row[7] = tr.u(k, kPhi);
    row[8] = tr.u(k, kCL);
    for (int i = 0; i < 3; ++i) row[9 + i] = w.velocity(i);
    csv.row(row);
  }
  return csv.text();
}

nlohmann::ordered_json trajectory_summary(const Scenario& s, const Trajectory& tr) {
  const int n = static_cast<int>(tr.t.size()) - 1;
  const Eigen::VectorXd x0 = tr.x.row(0).transpose();
  const Eigen::VectorXd xf = tr.x.row(n).transpose();
  const double dpsi =
      s.kind == ScenarioKind::kClosedCycle ? s.closed_cycle.heading_change_rad : 0.0;
  nlohmann::ordered_json j;
  j["scenario"] = s.id;
  j["source"] = s.source;
  j["kind"] = to_string(s.kind);
  j["steps"] = n;
  j["tf_s"] = tr.tf;
  j["altitude_gain_m"] = xf(kH) - x0(kH);
  j["heading_change_rad"] = dpsi;
  j["closure_residuals"] = {{"x_m", xf(kX) - x0(kX)},
                            {"y_m", xf(kY) - x0(kY)},
                            {"V_mps", xf(kV) - x0(kV)},
                            {"gamma_rad", xf(kGamma) - x0(kGamma)},
                            {"psi_rad", xf(kPsi) - x0(kPsi) - dpsi}};
  j["min_airspeed_mps"] = tr.x.col(kV).minCoeff();
  j["max_airspeed_mps"] = tr.x.col(kV).maxCoeff();
  j["max_bank_rad"] = tr.u.col(kPhi).cwiseAbs().maxCoeff();
  j["initial_state"] = {{"x_m", x0(kX)},   {"y_m", x0(kY)},           {"h_m", x0(kH)},
                        {"V_mps", x0(kV)}, {"gamma_rad", x0(kGamma)}, {"psi_rad", x0(kPsi)}};
  j["final_state"] = {{"x_m", xf(kX)},   {"y_m", xf(kY)},           {"h_m", xf(kH)},
                      {"V_mps", xf(kV)}, {"gamma_rad", xf(kGamma)}, {"psi_rad", xf(kPsi)}};
  return j;
}

}  // namespace updraft::cli
