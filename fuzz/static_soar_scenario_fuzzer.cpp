// libFuzzer harness of the static-soaring scenario loader (control/src/static_soar_scenario.cpp,
// `updraft static-soar --scenario FILE`, `updraft trade-study`): the input is the file's text.

#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_check.hpp"
#include "updraft/control/static_soar.hpp"
#include "updraft/problems/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace updraft;
  using updraft::control::parse_static_soar_scenario;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)parse_static_soar_scenario(text, "fuzz.toml");
  } catch (const ScenarioError& e) {
    fuzz::check_one_line("ScenarioError", e);
  } catch (const std::exception& e) {
    fuzz::finding(std::string("parse_static_soar_scenario threw a non-ScenarioError: ") + e.what());
  }
  return 0;
}
