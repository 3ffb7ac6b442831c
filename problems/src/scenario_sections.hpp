#pragma once
// The sections of a scenario file, read and validated (private to updraft_problems; the format is
// documented at the top of scenario.cpp). Each reads its table into the Scenario, checks every
// value (a value out of range, of the wrong type or inconsistent with another throws ScenarioError
// naming the file, the key path and the value) and finishes the table: a key it does not know is an
// error. parse_bounds runs before the sections whose guesses must lie within the bounds.

#include <string>

#include "scenario_toml.hpp"

namespace updraft::scenario_detail {

GliderParameters parse_glider(TableReader t);             // [glider]
void parse_wind(TableReader wind, Scenario& s);           // [wind], s.wind and s.smoothing_m
void parse_bounds(TableReader t, Scenario& s);            // [bounds]
void parse_closed_cycle(TableReader t, Scenario& s);      // [closed_cycle]
void parse_receding_horizon(TableReader t, Scenario& s);  // [receding_horizon]

// "\"text\"": a string value as error messages show it.
std::string quote_text(const std::string& s);

}  // namespace updraft::scenario_detail
