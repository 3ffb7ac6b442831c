#include "updraft/studies/trade_study.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace updraft::studies {

using namespace updraft::control;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

// Runs fly(row, scenario) on each of the seed's rows in turn with a copy of `base` flown for
// `duration_s` and sampled every 0.5 s, reporting each row done to on_row.
template <class Row, class Fly>
std::vector<Row> run_seed_rows(std::vector<Row> rows, const StaticSoarScenario& base,
                               double duration_s, const TradeProgress& on_row, Fly fly) {
  int done = 0;
  for (Row& row : rows) {
    StaticSoarScenario sc = base;
    sc.duration_s = duration_s;
    sc.output_interval_s = 0.5;
    fly(row, sc);
    if (on_row) on_row(++done, static_cast<int>(rows.size()));
  }
  return rows;
}
}  // namespace

const std::vector<BankTradeRow>& seed_bank_trade() {
  static const std::vector<BankTradeRow> rows = {
      {10, -7, 28.6, 0.06783},  {15, -7, 28.6, 0.34458}, {20, -7, 28.6, 0.37809},
      {25, -7, 28.6, 0.31413},  {15, -7, 25, 0.34069},   {15, -7, 22, 0.31777},
      {15, -7, 33, 0.32600},    {15, -7, 40, 0.28118},   {10, -5, 28.6, 0.08516},
      {15, -5, 28.6, 0.17000},  {20, -5, 28.6, 0.11213}, {25, -5, 28.6, -0.00837},
      {15, -5, 25, 0.10694},    {15, -5, 22, 0.03236},   {15, -5, 33, 0.21902},
      {15, -5, 40, 0.25142},    {5, -5, 67, 0.25507},    {15, -5, 100, 0.22027},
      {10, -9, 28.6, -0.22117}, {15, -9, 28.6, 0.27955}, {20, -9, 28.6, 0.42190},
      {25, -9, 28.6, 0.42545},  {15, -9, 25, 0.34337},   {15, -9, 22, 0.37935},
      {15, -9, 33, 0.18301},    {15, -9, 40, 0.0481}};
  return rows;
}

const std::vector<MassTradeRow>& seed_mass_trade() {
  static const std::vector<MassTradeRow> rows = {
      {0.9515148, 0.4044, 568}, {1.1339809, 0.4044, 240}, {1.3607771, 0.4044, -397},
      {0.6803886, 0.4044, 767}, {0.2267962, 0.4044, 398}, {0.9515148, 0.5055, 928},
      {0.9515148, 0.38, 472}};
  return rows;
}

std::vector<BankTradeRow> run_bank_trade(const StaticSoarScenario& base,
                                         const TradeProgress& on_row) {
  // "directed into the thermal for a duration of 6 minutes"
  return run_seed_rows(seed_bank_trade(), base, 360.0, on_row,
                       [](BankTradeRow& row, StaticSoarScenario& sc) {
                         sc.guidance.bank_max_rad = row.bank_deg * kDeg;
                         sc.guidance.pitch_rad = row.pitch_deg * kDeg;
                         sc.guidance.circle_radius_m = row.radius_m;
                         const StaticSoarResult r = run_static_soar(sc, /*single_thermal=*/true);
                         row.climb_mps = fitted_climb_rate(r.samples, 240.0, 360.0);
                       });
}

std::vector<MassTradeRow> run_mass_trade(const StaticSoarScenario& base,
                                         const TradeProgress& on_row) {
  // "a simulation of 2 minutes"
  return run_seed_rows(
      seed_mass_trade(), base, 120.0, on_row, [&base](MassTradeRow& row, StaticSoarScenario& sc) {
        const double ms = row.mass_kg / base.glider.mass_kg;
        sc.glider.mass_kg = row.mass_kg;
        sc.glider.ixx_kgm2 *= ms;
        sc.glider.iyy_kgm2 *= ms;
        sc.glider.izz_kgm2 *= ms;
        sc.glider.wing_area_m2 = row.wing_area_m2;
        sc.glider.chord_m = row.wing_area_m2 / sc.glider.span_m;
        const StaticSoarResult r = run_static_soar(sc, /*single_thermal=*/true);
        row.final_altitude_m = r.final_altitude_m;
        row.final_pe_j = row.mass_kg * sc.glider.gravity_mps2 * r.final_altitude_m;
        row.pe_gain_j = row.mass_kg * sc.glider.gravity_mps2 *
                        (r.final_altitude_m - sc.initial_state(sixdof::kH));
        const double v = r.samples.back().airspeed_mps;
        row.final_specific_energy_m = r.final_altitude_m + v * v / (2.0 * sc.glider.gravity_mps2);
      });
}

std::vector<DragTradeRow> run_drag_trade(const StaticSoarScenario& base,
                                         const TradeProgress& on_row) {
  const SixDofParameters& g0 = base.glider;
  const double aspect_ratio = g0.span_m * g0.span_m / g0.wing_area_m2;
  const double base_e = 1.0 / (std::numbers::pi * aspect_ratio * g0.aero.drag_induced);
  auto with_base = [](std::vector<double> v, double b) {
    v.push_back(b);
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end(),
                        [](double a, double c) { return std::abs(a - c) <= 1e-12 * std::abs(c); }),
            v.end());
    return v;
  };
  const std::vector<double> drags =
      with_base({0.015, 0.022, 0.026, 0.030, 0.034, 0.040}, g0.aero.drag_0);
  std::vector<double> efficiencies = with_base({0.70, 0.80, 0.95}, base_e);
  std::reverse(efficiencies.begin(), efficiencies.end());

  TrimOptions trim_options;
  trim_options.airspeed_mps = base.initial_state.segment<3>(sixdof::kU).norm();
  std::vector<DragTradeRow> rows;
  for (double e : efficiencies) {
    for (double cd0 : drags) {
      DragTradeRow row;
      row.drag_0 = cd0;
      row.oswald_efficiency = e;
      row.is_base =
          std::abs(cd0 - g0.aero.drag_0) <= 1e-12 * cd0 && std::abs(e - base_e) <= 1e-12 * base_e;
      row.drag_induced =
          row.is_base ? g0.aero.drag_induced : 1.0 / (std::numbers::pi * aspect_ratio * e);
      row.max_lift_to_drag = 0.5 / std::sqrt(cd0 * row.drag_induced);
      StaticSoarScenario sc = base;
      sc.glider.aero.force_model = SixDofForceModel::kDragPolar;
      sc.glider.aero.drag_0 = cd0;
      sc.glider.aero.drag_induced = row.drag_induced;
      if (base.glider.aero.force_model == SixDofForceModel::kBodyAxisLinear) {
        sc.glider = with_body_axis_forces(sc.glider, trim_options);  // re-linearized per polar
      }
      const TrimResult trim = trim_sixdof(sc.glider, trim_options);
      row.trim_lift_to_drag = trim.lift_to_drag;
      row.trim_sink_mps = trim.sink_rate_mps;
      const StaticSoarResult r = run_static_soar(sc);
      row.climb_rate_thermal1_mps = r.climb_rate_thermal1_mps;
      row.climb_rate_thermal2_mps = r.climb_rate_thermal2_mps;
      row.time_to_target_s = r.time_to_target_s;
      row.circles_to_target = r.circles_to_target;
      rows.push_back(row);
      if (on_row) {
        on_row(static_cast<int>(rows.size()), static_cast<int>(drags.size() * efficiencies.size()));
      }
    }
  }
  return rows;
}

}  // namespace updraft::studies
