#pragma once
// Text helpers of the studies' rendered files.

#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

namespace updraft::studies::internal {

// v with `decimals` decimals, or "-" if not finite.
inline std::string num(double v, int decimals) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, decimals) : std::string("-");
}

// "a, b, c".
inline std::string joined(const std::vector<std::string>& items) {
  std::string s;
  for (const std::string& i : items) s += (s.empty() ? "" : ", ") + i;
  return s;
}

}  // namespace updraft::studies::internal
