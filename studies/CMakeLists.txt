# updraft_studies: the benchmark harness (any problems x solvers x seeds x guesses, one record per
# run, bench.json / bench.csv / bench.md), the closed cycles' bench, and the studies on top of the
# controllers.
file(GLOB UPDRAFT_STUDIES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(UPDRAFT_STUDIES_SOURCES)
  updraft_add_library(updraft_studies EXPORT_NAME studies SOURCES ${UPDRAFT_STUDIES_SOURCES})
  target_link_libraries(updraft_studies PUBLIC updraft_cycles updraft_control updraft_backends
                        updraft_solvers updraft_problems updraft_core nlohmann_json::nlohmann_json
                        PRIVATE fmt::fmt tomlplusplus::tomlplusplus)
endif()
