#pragma once
// The seed's sensitivity study (paper 3, Tables 3-9 to 3-12) on M3: the receding-horizon
// controller keeps the nominal model while the simulated plant gets one perturbed parameter per
// case; every case is flown in closed loop (control/mpc.hpp), once as the seed flew it (the
// controller told the nominal wind) and, optionally, once with the thermal estimated online
// (MpcOptions::estimate_thermal with the defaults of `updraft mpc --estimate`: 4000 particles,
// 0.1 m/s sensor noise). `updraft sensitivity` runs it.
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
//
// The airspeed bound: the study's 4.0 m/s (the seed raised M3's 2.5 m/s for it). The controller's
// barrier holds it on its plans; the plant, mispredicted, can fly below it. Each flight's lowest
// airspeed is the plant's at the updates (every 0.05 s), and a case whose flight goes below the
// bound is flagged (SensitivityResult::breached).

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "updraft/control/mpc.hpp"

namespace updraft::studies {

struct SensitivityCase {
  std::string table;               // "nominal", "3-9", ..., "3-12"
  std::string parameter;           // as the seed names it
  double seed_perturbation = 0.0;  // as the seed lists it
  std::string key;                 // the plant setting ("" = nominal)
  double value = 0.0;              // its value
  double seed_gain_m = 0.0;        // the seed's altitude gain (m in 60 s)
  // Where the seed's value stands: "Table 3-9: Thermal Location column; row 4" (rows counted
  // from the first below the header), or the study's text for the nominal case. No commas.
  std::string seed_source;
};

// The cases of Tables 3-9 to 3-12 for scenario `s` (M3), the nominal case first (44 in all).
std::vector<SensitivityCase> sensitivity_cases(const Scenario& s);

struct SensitivityOptions {
  double duration_s = 60.0;       // > 0, simulated seconds per case (the seed: 60)
  int jobs = 1;                   // >= 1: flights side by side (the results do not depend on it)
  bool with_estimation = true;    // also fly every case with the thermal estimated online
  double airspeed_min_mps = 4.0;  // finite, > 0: the study's lower airspeed bound (the seed's)
  control::MpcOptions mpc;        // the controller (estimate_thermal is set per flight)
  // Throws std::invalid_argument "SensitivityOptions.<field> must be ..., got <value>".
  void validate() const;
};

struct SensitivityResult {
  Scenario scenario;  // M3 with the study's airspeed bound
  double duration_s = 0.0;
  bool with_estimation = false;
  std::vector<SensitivityCase> cases;
  std::vector<control::ClosedLoopResult> flights;            // one per case, the seed's way
  std::vector<control::ClosedLoopResult> estimated_flights;  // one per case, or none
  double wall_time_s = 0.0;                                  // the whole study

  // The flight of case i (estimated: with estimation) flew below the study's airspeed bound at an
  // update (or its airspeed became non-finite: a diverged plant).
  // Precondition: i < cases.size() (and estimated only with with_estimation).
  bool breached(std::size_t i, bool estimated = false) const;
  // The cases whose flight (either column) breached the bound.
  int breaches() const;
};

// Flies every case (and with estimation, every case again) for options.duration_s on
// options.jobs threads. `on_flight(done, total)` is called after each flight (from the worker
// threads, serialized). Throws std::invalid_argument on bad options.
SensitivityResult run_sensitivity(const SensitivityOptions& options,
                                  const std::function<void(int, int)>& on_flight = {});

// sensitivity.csv: table, parameter, key, seed's perturbation, plant value, seed's source, seed's
// gain, ours and our lowest airspeed and breach flag (0/1), the same with estimation (empty
// without), all digits.
std::string sensitivity_csv(const SensitivityResult& r);
// sensitivity.json: the study's settings and one object per case (the CSV's columns plus the
// flights' SQP and estimation figures).
nlohmann::ordered_json sensitivity_json(const SensitivityResult& r);
// sensitivity.md: the table seed / ours / ours with estimation, one row per case, a flag column
// naming each breach of the airspeed bound.
std::string sensitivity_markdown(const SensitivityResult& r);

}  // namespace updraft::studies
