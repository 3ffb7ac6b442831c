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
# The step kernel runs the same code on double and on SIMD lanes, bit for bit alike: no implicit
# fusion of products into sums, whose choice differs between the two, and no auto-vectorization,
# whose packing of independent scalar operations changes it on the double path only
# (glider_step_kernel.hpp).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(UPDRAFT_EXACT_ROUNDING_FLAGS "-ffp-contract=off")
else()
  set(UPDRAFT_EXACT_ROUNDING_FLAGS "-ffp-contract=off;-fno-vectorize;-fno-slp-vectorize")
endif()
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/glider_step_kernel.cpp PROPERTIES
                            COMPILE_OPTIONS "${UPDRAFT_EXACT_ROUNDING_FLAGS}")
