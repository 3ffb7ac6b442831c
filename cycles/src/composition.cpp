#include "updraft/cycles/composition.hpp"

#include "updraft/solvers/backends.hpp"

namespace updraft {

std::optional<ComposedSolverName> parse_composed_solver(const std::string& name) {
  const auto plus = name.find('+');
  if (plus == std::string::npos) return std::nullopt;
  ComposedSolverName parts{name.substr(0, plus), name.substr(plus + 1)};
  if (!is_closed_cycle_method(parts.global) || !backends::is_nlp_solver(parts.local)) {
    return std::nullopt;
  }
  return parts;
}

CycleTranscription cycle_transcription_for(const std::string& name) {
  if (const auto composed = parse_composed_solver(name)) {
    return cycle_transcription_for(composed->local);
  }
  return name == "ipopt" || name == "sqp" ? CycleTranscription::kMultipleShooting
                                          : CycleTranscription::kSingleShooting;
}

}  // namespace updraft
