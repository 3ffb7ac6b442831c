// The sensitivity study (studies/sensitivity.hpp): the seed's cases and values, the breach flag of
// the airspeed bound and the writers; a short study flown for real, with and without estimation.
// The command's files: tests/apps/cli_test.cpp (SensitivityCli).

#include "updraft/studies/sensitivity.hpp"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <tuple>

namespace updraft::studies {
namespace {

// (table, seed's setting, seed's gain) of every row of the seed's Tables 3-9 to 3-12 (a second
// transcription, from the seed's text, column by column).
const std::vector<std::tuple<std::string, std::string, double, double>>& seed_rows() {
  static const std::vector<std::tuple<std::string, std::string, double, double>> rows = {
      {"nominal", "none", 0.0, 73.9952},
      {"3-9", "thermal location error (m)", 0.3, 73.8573},
      {"3-9", "thermal location error (m)", 1.5, 72.9379},
      {"3-9", "thermal location error (m)", 7.5, 52.7159},
      {"3-9", "thermal location error (m)", 15.0, 18.6594},
      {"3-9", "thermal location error (m)", 30.0, -34.9270},
      {"3-9", "thermal magnitude ratio", 0.9, 60.1629},
      {"3-9", "thermal magnitude ratio", 0.75, 38.3686},
      {"3-9", "thermal magnitude ratio", 0.5, 6.5348},
      {"3-9", "thermal magnitude ratio", 1.1, 86.3094},
      {"3-9", "thermal magnitude ratio", 1.25, 104.0877},
      {"3-9", "thermal radius ratio", 0.9, 73.0033},
      {"3-9", "thermal radius ratio", 0.75, 70.1632},
      {"3-9", "thermal radius ratio", 0.5, 46.2809},
      {"3-9", "thermal radius ratio", 1.1, 74.6947},
      {"3-9", "thermal radius ratio", 1.25, 75.3775},
      {"3-10", "gradient shape a ratio", 0.0, 58.6699},
      {"3-10", "gradient shape a ratio", 0.5, 65.0532},
      {"3-10", "gradient shape a ratio", 1.5, 77.0420},
      {"3-10", "gradient shape a ratio", 2.0, 73.3062},
      {"3-10", "gradient w_min delta (m/s)", -10.0, 42.0162},
      {"3-10", "gradient w_min delta (m/s)", -5.0, 69.1021},
      {"3-10", "gradient w_min delta (m/s)", 5.0, 58.6210},
      {"3-10", "gradient w_min delta (m/s)", 10.0, -8.4857},
      {"3-10", "gradient w_max delta (m/s)", -10.0, 56.2243},
      {"3-10", "gradient w_max delta (m/s)", -5.0, 57.2663},
      {"3-10", "gradient w_max delta (m/s)", 5.0, 74.4580},
      {"3-10", "gradient w_max delta (m/s)", 10.0, 61.0661},
      {"3-11", "CD0 ratio", 5.0, 46.6307},
      {"3-11", "CD0 ratio", 2.0, 68.6396},
      {"3-11", "CD0 ratio", 0.5, 76.1627},
      {"3-11", "CD0 ratio", 0.1, 77.8955},
      {"3-11", "k ratio", 2.0, 36.0991},
      {"3-11", "k ratio", 1.5, 52.8589},
      {"3-11", "k ratio", 0.5, 89.3808},
      {"3-11", "k ratio", 0.25, 96.8201},
      {"3-12", "normalized g ratio", 1.25, 58.3549},
      {"3-12", "normalized g ratio", 1.125, 67.2711},
      {"3-12", "normalized g ratio", 0.75, 81.1604},
      {"3-12", "normalized g ratio", 0.5, 78.4131},
      {"3-12", "Dpc~ / Dpc ratio (plant / model)", 1.5, 81.0874},
      {"3-12", "Dpc~ / Dpc ratio (plant / model)", 1.25, 79.1965},
      {"3-12", "Dpc~ / Dpc ratio (plant / model)", 0.8125, 60.2248},
      {"3-12", "Dpc~ / Dpc ratio (plant / model)", 0.75, 57.9424},
  };
  return rows;
}

TEST(Sensitivity, EverySeedCaseHasItsSeedValueAndSource) {
  const Scenario m3 = load_scenario("M3");
  const std::vector<SensitivityCase> cases = sensitivity_cases(m3);
  ASSERT_EQ(cases.size(), seed_rows().size());
  std::set<std::string> sources;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(i);
    const auto& [table, parameter, setting, gain] = seed_rows()[i];
    EXPECT_EQ(cases[i].table, table);
    EXPECT_EQ(cases[i].parameter, parameter);
    EXPECT_EQ(cases[i].seed_perturbation, setting);
    EXPECT_EQ(cases[i].seed_gain_m, gain);
    EXPECT_TRUE(sources.insert(cases[i].seed_source).second) << cases[i].seed_source;
    EXPECT_EQ(cases[i].seed_source.find(','), std::string::npos);
    if (i > 0) EXPECT_EQ(cases[i].seed_source.rfind("Table " + table + ": ", 0), 0u);
  }
  EXPECT_EQ(cases[4].seed_source, "Table 3-9: Thermal Location column; row 4");
  EXPECT_EQ(cases.back().seed_source, "Table 3-12: Normalized Dpc column; row 4");
  // The plant settings: the perturbation applied to M3's values.
  EXPECT_DOUBLE_EQ(cases[5].value, 30.0);                  // centre 30 m off
  EXPECT_DOUBLE_EQ(cases[8].value, 1.0);                   // strength 2.0 x 0.5
  EXPECT_DOUBLE_EQ(cases[23].value, 10.0);                 // w_min 0 + 10
  EXPECT_DOUBLE_EQ(cases[28].value, 5.0 * m3.glider.cd0);  // CD0 x 5
  EXPECT_DOUBLE_EQ(cases.back().value, m3.glider.mass_kg / 0.75);
}

// A flight at constant airspeed v_mps, one sample per 0.05 s for 1 s, climbing `gain_m`, with one
// sample at `dip_mps` if finite.
control::ClosedLoopResult fake_flight(double gain_m, double v_mps, double dip_mps) {
  control::ClosedLoopResult f;
  for (int k = 0; k <= 20; ++k) {
    control::ClosedLoopSample s;
    s.t = 0.05 * k;
    s.x(kH) = gain_m * k / 20.0;
    s.x(kV) = k == 10 && std::isfinite(dip_mps) ? dip_mps : v_mps;
    f.samples.push_back(s);
  }
  return f;
}

TEST(Sensitivity, TheBreachFlagFiresOnACaseBuiltToBreach) {
  SensitivityResult r;
  r.scenario = load_scenario("M3");
  r.scenario.airspeed_min_mps = 4.0;
  r.duration_s = 1.0;
  r.with_estimation = true;
  r.cases = sensitivity_cases(r.scenario);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    r.flights.push_back(fake_flight(10.0 + i, 8.0, i == 3 ? 3.64 : i == 7 ? 4.0 : nan));
    r.estimated_flights.push_back(fake_flight(20.0 + i, 8.0, i == 3 || i == 9 ? 3.99 : nan));
  }
  EXPECT_TRUE(r.breached(3));
  EXPECT_TRUE(r.breached(3, true));
  EXPECT_FALSE(r.breached(7));  // at the bound: kept
  EXPECT_FALSE(r.breached(9));
  EXPECT_TRUE(r.breached(9, true));
  EXPECT_FALSE(r.breached(0));
  EXPECT_FALSE(r.breached(0, true));
  EXPECT_EQ(r.breaches(), 2);
  // A flight that diverged (non-finite airspeed) is flagged too.
  r.flights[12] = fake_flight(1.0, 8.0, nan);
  r.flights[12].samples[5].x(kV) = nan;
  r.flights[12].samples.resize(6);
  EXPECT_TRUE(r.breached(12));
  EXPECT_EQ(r.breaches(), 3);

  const std::string md = sensitivity_markdown(r);
  EXPECT_NE(md.find("| 3-9 | thermal location error (m) | 7.5 | 52.7159 | 13.00 | 3.64 | 23.00 | "
                    "3.99 | V < 4 m/s (both) |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| 3-9 | thermal magnitude ratio | 0.75 | 38.3686 | 17.00 | 4.00 | 27.00 | "
                    "8.00 |  |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("V < 4 m/s (with estimation) |"), std::string::npos);
  EXPECT_NE(md.find("3 of 44 cases breach the airspeed bound."), std::string::npos);

  const std::string csv = sensitivity_csv(r);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "table,parameter,key,seed_perturbation,plant_value,seed_source,seed_gain_m,gain_m,"
            "min_airspeed_mps,breach,estimated_gain_m,estimated_min_airspeed_mps,estimated_breach");
  EXPECT_NE(
      csv.find(
          "Table 3-9: Thermal Location column; row 3,52.715899999999998,13,3.6400000000000001,1,"
          "23,3.9900000000000002,1\n"),
      std::string::npos)
      << csv;
  const nlohmann::ordered_json j = sensitivity_json(r);
  EXPECT_EQ(j["cases_breaching_airspeed_bound"], 3);
  EXPECT_EQ(j["cases"].size(), 44u);
  EXPECT_EQ(j["cases"][3]["ours"]["airspeed_bound_breached"], true);
  EXPECT_EQ(j["cases"][9]["ours"]["airspeed_bound_breached"], false);
  EXPECT_EQ(j["cases"][9]["with_estimation"]["airspeed_bound_breached"], true);
}

TEST(Sensitivity, AShortStudyFliesEveryCaseBothWays) {
  SensitivityOptions o;
  o.duration_s = 0.5;
  o.jobs = 2;
  const SensitivityResult r = run_sensitivity(o);
  ASSERT_EQ(r.flights.size(), 44u);
  ASSERT_EQ(r.estimated_flights.size(), 44u);
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(r.flights[i].updates, 10);
    EXPECT_TRUE(r.flights[i].estimates.empty());
    EXPECT_EQ(r.estimated_flights[i].estimates.size(), 10u);
    EXPECT_TRUE(std::isfinite(r.flights[i].altitude_gain_m()));
    EXPECT_FALSE(r.breached(i));  // 0.5 s from 10 m/s
  }
  // The same flights one at a time, without estimation: the same numbers.
  o.jobs = 1;
  o.with_estimation = false;
  const SensitivityResult one = run_sensitivity(o);
  EXPECT_TRUE(one.estimated_flights.empty());
  for (std::size_t i = 0; i < r.cases.size(); ++i)
    EXPECT_EQ(one.flights[i].altitude_gain_m(), r.flights[i].altitude_gain_m());
  EXPECT_EQ(sensitivity_csv(one).find(",,,\n") != std::string::npos, true);

  o.duration_s = 0.0;
  EXPECT_THROW(run_sensitivity(o), std::invalid_argument);
  o.duration_s = 1.0;
  o.airspeed_min_mps = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(run_sensitivity(o), std::invalid_argument);
}

}  // namespace
}  // namespace updraft::studies
