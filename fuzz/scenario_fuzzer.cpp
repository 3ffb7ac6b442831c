// libFuzzer harness of the scenario loader (problems/src/scenario.cpp, scenario_toml.cpp): the
// input is a scenario file's text. A loaded scenario is also described (`updraft show`), built into
// its problem and its guess simulated (`updraft simulate`), as every command does with a file.

#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_check.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace updraft;
  const std::string text(reinterpret_cast<const char*>(data), size);
  Scenario scenario;
  try {
    scenario = parse_scenario(text, "fuzz.toml");
  } catch (const ScenarioError& e) {
    fuzz::check_one_line("ScenarioError", e);
    return 0;
  } catch (const std::exception& e) {
    fuzz::finding(std::string("parse_scenario threw a non-ScenarioError: ") + e.what());
  }
  try {
    (void)describe(scenario);
    const ScenarioProblem problem = build_problem(scenario);
    const SingleShooting shooting(problem.ocp, problem.controls, problem.steps);
    (void)shooting.simulate(problem.guess);
  } catch (const std::exception& e) {
    fuzz::finding(std::string("a loaded scenario failed to build or simulate: ") + e.what());
  }
  return 0;
}
