file(GLOB UPDRAFT_PROBLEMS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(updraft_problems ${UPDRAFT_PROBLEMS_SOURCES})
add_library(updraft::problems ALIAS updraft_problems)
set_target_properties(updraft_problems PROPERTIES EXPORT_NAME problems OUTPUT_NAME updraft_problems
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(updraft_problems PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(updraft_problems PUBLIC updraft_core PRIVATE tomlplusplus::tomlplusplus)
install(TARGETS updraft_problems EXPORT updraftTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The builtin scenarios (problems/scenarios/*.toml), embedded so an installed updraft works anywhere.
include(${PROJECT_SOURCE_DIR}/cmake/EmbedScenarios.cmake)
set(UPDRAFT_SCENARIO_FILES S1 S2 M1 M2 M3)
list(TRANSFORM UPDRAFT_SCENARIO_FILES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/)
list(TRANSFORM UPDRAFT_SCENARIO_FILES APPEND .toml)
updraft_embed_scenarios(updraft_problems ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenarios.cpp
                        ${UPDRAFT_SCENARIO_FILES})
target_include_directories(updraft_problems PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
