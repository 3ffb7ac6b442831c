#pragma once
// The best known closed cycles of S1 and S2 under MODELS.md section 4 (every bound at every
// instant), docs/best_cycles.md, for the tests that compare a solver's cycle with them. The same
// figures are bench's (apps/updraft/bench_summary.cpp).

namespace updraft::testing {

inline constexpr double kBestKnownS1GainM = 19.6702;
inline constexpr double kBestKnownS2GainM = 30.6359;

}  // namespace updraft::testing
