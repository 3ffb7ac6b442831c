#pragma once
// The sections of a scenario file, read and validated (private to updraft_problems; the format is
// documented at the top of scenario.cpp). Each reads its table into the Scenario, checks every
// value (a value out of range, of the wrong type or inconsistent with another throws ScenarioError
// naming the file, the key path and the value) and finishes the table: a key it does not know is an
// error. parse_bounds runs before the sections whose guesses must lie within the bounds.

#include <initializer_list>
#include <string>
#include <utility>

#include "scenario_toml.hpp"

namespace updraft::scenario_detail {

GliderParameters parse_glider(TableReader t);             // [glider]
void parse_wind(TableReader wind, Scenario& s);           // [wind], s.wind and s.smoothing_m
void parse_bounds(TableReader t, Scenario& s);            // [bounds]
void parse_closed_cycle(TableReader t, Scenario& s);      // [closed_cycle]
void parse_receding_horizon(TableReader t, Scenario& s);  // [receding_horizon]

// "\"text\"": a string value as error messages show it.
std::string quote_text(const std::string& s);

// The value that `text`, read at `key` of `t`, names among `choices`; any other text fails as
// "<key>: must be \"a\", \"b\" or \"c\", got \"text\"".
template <class E>
E named_choice(const TableReader& t, const std::string& key, const std::string& text,
               std::initializer_list<std::pair<const char*, E>> choices) {
  std::string names;
  int i = 0;
  for (const auto& [name, value] : choices) {
    if (text == name) return value;
    const bool last = i + 1 == static_cast<int>(choices.size());
    names += (i == 0 ? "" : last ? " or " : ", ") + quote_text(name);
    ++i;
  }
  t.fail(key, "must be " + names, quote_text(text));
}

}  // namespace updraft::scenario_detail
