file(GLOB UPDRAFT_PROBLEMS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
updraft_add_library(updraft_problems EXPORT_NAME problems SOURCES ${UPDRAFT_PROBLEMS_SOURCES})
target_link_libraries(updraft_problems PUBLIC updraft_core PRIVATE tomlplusplus::tomlplusplus)

# The builtin scenarios (problems/scenarios/*.toml), embedded so an installed updraft works anywhere.
include(${PROJECT_SOURCE_DIR}/cmake/EmbedScenarios.cmake)
set(UPDRAFT_SCENARIO_FILES S1 S2 M1 M2 M3)
list(TRANSFORM UPDRAFT_SCENARIO_FILES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/)
list(TRANSFORM UPDRAFT_SCENARIO_FILES APPEND .toml)
updraft_embed_scenarios(updraft_problems ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenarios.cpp
                        ${UPDRAFT_SCENARIO_FILES})
target_include_directories(updraft_problems PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The step kernel's SIMD lanes (glider_lanes.hpp: GCC building for AVX-512) must agree with its
# one-step path to the last bit, so it is then compiled without implicit fusion of products into
# sums, whose choice differs between the two (glider_step_kernel.hpp). Without the lanes the
# compiler fuses freely, as everywhere else.
include(CheckCXXSourceCompiles)
if(UPDRAFT_NATIVE_ARCH AND UPDRAFT_HAS_MARCH_NATIVE)
  set(CMAKE_REQUIRED_FLAGS "-march=native")
endif()
check_cxx_source_compiles("
#if !defined(__AVX512F__) || !defined(__GNUC__) || defined(__clang__)
#error no lanes
#endif
int main() { return 0; }" UPDRAFT_GLIDER_LANES_TARGET)
unset(CMAKE_REQUIRED_FLAGS)
if(UPDRAFT_GLIDER_LANES_TARGET)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/glider_step_kernel.cpp PROPERTIES
                              COMPILE_OPTIONS "-ffp-contract=off")
endif()
