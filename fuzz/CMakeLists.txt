# libFuzzer harnesses of every file format updraft reads (clang only; UPDRAFT_BUILD_FUZZERS=ON).
# The top-level CMakeLists.txt compiles the whole tree with -fsanitize=fuzzer-no-link,address,
# undefined and with assertions on (-UNDEBUG: ours and Eigen's, whatever the build type); the
# harnesses link libFuzzer's main. toml++ is Debian's compiled library and its header-only
# assertions are off: a dependency's debug assertion is not a finding of ours.
# scripts/fuzz.sh builds and runs them on the seed corpora (docs/contributing.md).
set(UPDRAFT_APP_DIR ${PROJECT_SOURCE_DIR}/apps/updraft)

function(updraft_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBRARIES})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endfunction()

updraft_add_fuzzer(scenario_fuzzer SOURCES scenario_fuzzer.cpp
                   LIBRARIES updraft_problems updraft_core)
updraft_add_fuzzer(static_soar_scenario_fuzzer SOURCES static_soar_scenario_fuzzer.cpp
                   LIBRARIES updraft_control updraft_problems updraft_core)
# The program's own input readers (apps/updraft/input_files.cpp), compiled once for both harnesses.
add_library(updraft_fuzz_input_files OBJECT ${UPDRAFT_APP_DIR}/input_files.cpp)
target_include_directories(updraft_fuzz_input_files PUBLIC ${UPDRAFT_APP_DIR})
target_link_libraries(updraft_fuzz_input_files PUBLIC updraft_problems updraft_core fmt::fmt
                      nlohmann_json::nlohmann_json CLI11::CLI11)
updraft_add_fuzzer(guess_fuzzer SOURCES guess_fuzzer.cpp LIBRARIES updraft_fuzz_input_files)
updraft_add_fuzzer(plot_inputs_fuzzer SOURCES plot_inputs_fuzzer.cpp
                   LIBRARIES updraft_fuzz_input_files)
add_custom_target(fuzzers DEPENDS scenario_fuzzer static_soar_scenario_fuzzer guess_fuzzer
                                  plot_inputs_fuzzer)
