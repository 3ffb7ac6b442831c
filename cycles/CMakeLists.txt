# updraft_cycles: the closed-cycle soaring problems' solve pipelines (box and NLP), the
# compositions (hybrid+sqp, ...) and the scenario-level solve with its budgets and multi-start.
file(GLOB UPDRAFT_CYCLES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
updraft_add_library(updraft_cycles EXPORT_NAME cycles SOURCES ${UPDRAFT_CYCLES_SOURCES})
target_link_libraries(updraft_cycles PUBLIC updraft_backends updraft_solvers updraft_problems
                      updraft_core
                      PRIVATE fmt::fmt)
