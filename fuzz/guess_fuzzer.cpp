// libFuzzer harness of the --guess reader (apps/updraft/input_files.cpp, parse_guess_json): the
// input is a result.json's text, taken as a guess for S1 and for S2 (36 and 34 unknowns; the
// shipped best cycles docs/s1_best_cycle.json and docs/s2_best_cycle.json seed both).

#include <cstddef>
#include <cstdint>
#include <string>

#include "command.hpp"
#include "fuzz_check.hpp"
#include "input_files.hpp"

namespace {

const updraft::ScenarioProblem& problem(const char* id) {
  static const updraft::ScenarioProblem s1 = updraft::build_problem(updraft::load_scenario("S1"));
  static const updraft::ScenarioProblem s2 = updraft::build_problem(updraft::load_scenario("S2"));
  return std::string(id) == "S1" ? s1 : s2;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace updraft;
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (const char* id : {"S1", "S2"}) {
    const ScenarioProblem& p = problem(id);
    try {
      const Vector v = cli::parse_guess_json(text, "fuzz.json", p);
      if (v.size() != p.guess.size()) fuzz::finding("the guess has the wrong size");
    } catch (const cli::UsageError& e) {
      fuzz::check_one_line("UsageError", e);
    } catch (const std::exception& e) {
      fuzz::finding(std::string("parse_guess_json threw a non-UsageError: ") + e.what());
    }
  }
  return 0;
}
