#pragma once
// The "multipliers" object of a collocation solve's JSON (result.json of `updraft solve
// --transcription ...`, the rows of `updraft reference`'s reference.json): the costates, path and
// boundary multipliers and the Hamiltonian (updraft/core/collocation_multipliers.hpp for the
// conventions; docs/collocation.md).

#include <nlohmann/json.hpp>

#include "updraft/core/collocation_multipliers.hpp"

namespace updraft::cli {

// {"available": false} when the backend reported no multipliers; otherwise the conventions line,
// tf_free, the Hamiltonian's transversality value, min, max and spread, the boundary (by
// OcpInfo::boundary_names, else b0, b1, ...) and periodic-control multipliers, and per point
// "points": {"t", "hamiltonian", "costate": {state name: [...]}, "path": {name: [...]},
// "point_weight"}. Non-finite numbers are null.
nlohmann::ordered_json multipliers_json(const CollocationMultipliers& m, const OcpInfo& info);

}  // namespace updraft::cli
