#pragma once
// The seed's sensitivity study (paper 3, Tables 3-9 to 3-12) on M3: the receding-horizon
// controller keeps the nominal model while the simulated plant gets one perturbed parameter per
// case; every case is flown in closed loop (control/mpc.hpp). `updraft sensitivity` runs it.
//
// Perturbations as plant settings (apply_plant_setting, `mpc --set`): thermal location error =
// thermal.x_center_m (the seed gives no direction; +x, across the glider's approach), magnitude /
// radius ratios scale strength_mps / radius_m, the gradient's shape A is set, its w_min / w_max
// shifted by the seed's delta; CD0 and k are scaled with the other held fixed; normalized g
// scales gravity_mps2; the D_pc column is realized by mass_kg / r (D_pc = rho S V* t_ph / (2 m)),
// reading r as plant over model, D~_pc / D_pc. The seed's header prints D_pc / D~_pc, the only
// column of Tables 3-9 .. 3-12 with the real-world (~) value in the denominator, while its
// numbers mirror the normalized-g column (r = 1.5 gains 81 m, as g ratio 0.75 does: more
// aerodynamic force per unit weight); read literally (mass_kg * r) every one of the four cases
// moves the other way.

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "updraft/control/mpc.hpp"

namespace updraft::studies {

struct SensitivityCase {
  std::string table;      // "nominal", "3-9", ..., "3-12"
  std::string parameter;  // as the seed names it
  double seed_perturbation = 0.0;  // as the seed lists it
  std::string key;                 // the plant setting ("" = nominal)
  double value = 0.0;              // its value
  double seed_gain_m = 0.0;        // the seed's altitude gain
};

// The cases of Tables 3-9 to 3-12 for scenario `s` (M3), the nominal case first.
std::vector<SensitivityCase> sensitivity_cases(const Scenario& s);

struct SensitivityResult {
  Scenario scenario;  // M3 with the study's airspeed bound (4.0 m/s)
  double duration_s = 0.0;
  std::vector<SensitivityCase> cases;
  std::vector<control::ClosedLoopResult> flights;  // one per case
};

// Flies every case for `duration_s` on `jobs` threads (>= 1, at most one per case; the results do
// not depend on it).
// `on_case(done, total)` is called after each case (from the worker threads, serialized).
SensitivityResult run_sensitivity(double duration_s, int jobs,
                                  const std::function<void(int, int)>& on_case = {});

// sensitivity.csv (table, parameter, key, seed's perturbation, plant value, seed's gain, ours,
// our min airspeed; all digits) and summary.json.
std::string sensitivity_csv(const SensitivityResult& r);
nlohmann::ordered_json sensitivity_summary(const SensitivityResult& r);

}  // namespace updraft::studies
