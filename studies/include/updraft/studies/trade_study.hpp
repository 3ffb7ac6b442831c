#pragma once
// The trade studies of the seed's paper 1 on the 6DOF glider's static-soaring mission
// (control/static_soar.hpp): Table 1-5 (prescribed bank, pitch and tracked radius against the
// steady climb rate in the first thermal), Table 1-6 (mass and wing area against the final
// potential energy after 2 minutes), and the climb rates of the whole mission against the drag
// polar. `updraft trade-study` renders them.

#include <functional>
#include <vector>

#include "updraft/control/static_soar.hpp"

namespace updraft::studies {

using control::StaticSoarScenario;

// Called after each row of a trade study with (rows done, rows in all), on the calling thread.
using TradeProgress = std::function<void(int done, int total)>;

// Trade studies (Tables 1-5 and 1-6), each row with the seed's value beside ours.
struct BankTradeRow {
  double bank_deg, pitch_deg, radius_m, seed_climb_mps;
  double climb_mps = 0.0;  // ours: fitted over the last 120 s of a 360 s single-thermal run
};
struct MassTradeRow {
  double mass_kg, wing_area_m2, seed_final_pe;
  double final_pe_j = 0.0;  // ours: m g h after 120 s (J, h from the ground datum)
  // ours: m g (h(120 s) - h(0)) (J), the potential energy gained; the seed's conclusions read its
  // Final PE so ("decreased potential energy gain")
  double pe_gain_j = 0.0;
  double final_altitude_m = 0.0;
  double final_specific_energy_m = 0.0;  // h + V^2 / (2 g) after 120 s (m)
};
// Drag trade study (not in the seed): the whole two-thermal mission with the zero-lift drag CD0
// and the Oswald efficiency e (drag_induced = 1 / (pi e AR), AR = b^2 / S) varied about the
// scenario's polar, every other coefficient kept (lift_0 and pitch_0 too, so the trim moves
// slightly with the drag). With the body-axis force model, eqs 6-7's coefficients are
// re-linearized from each polar about its trim at the start's airspeed. Shows how the climb rates
// follow the drag polar (docs/static_soar.md).
struct DragTradeRow {
  double drag_0 = 0.0;             // CD0
  double oswald_efficiency = 0.0;  // e
  double drag_induced = 0.0;       // k = 1 / (pi e AR)
  bool is_base = false;            // the scenario's own (CD0, e)
  double max_lift_to_drag = 0.0;   // of the polar, 1 / (2 sqrt(CD0 k))
  // Steady wings-level glide in still air at the start's airspeed |(u, v, w)|.
  double trim_lift_to_drag = 0.0;
  double trim_sink_mps = 0.0;
  double climb_rate_thermal1_mps = 0.0;  // as StaticSoarResult
  double climb_rate_thermal2_mps = 0.0;
  double time_to_target_s = -1.0;
  double circles_to_target = 0.0;
};
// The grid: CD0 in {0.015, 0.022, 0.026, 0.030, 0.034, 0.040} and e in {0.95, 0.80, 0.70}, each
// with the scenario's own value added; rows ordered by e (falling), then CD0 (rising).
std::vector<DragTradeRow> run_drag_trade(const StaticSoarScenario& base,
                                         const TradeProgress& on_row = {});

const std::vector<BankTradeRow>& seed_bank_trade();  // Table 1-5 (26 rows)
const std::vector<MassTradeRow>& seed_mass_trade();  // Table 1-6 (7 rows)
std::vector<BankTradeRow> run_bank_trade(const StaticSoarScenario& base,
                                         const TradeProgress& on_row = {});
// Mass and wing area scaled from the base airframe: inertias scale with mass, the chord with the
// area at fixed span; the non-dimensional coefficients are kept (eqs 6-7's body-axis ones too:
// they are the airframe's, not re-linearized at each mass's trim).
std::vector<MassTradeRow> run_mass_trade(const StaticSoarScenario& base,
                                         const TradeProgress& on_row = {});

}  // namespace updraft::studies
