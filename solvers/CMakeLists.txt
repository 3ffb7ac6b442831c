file(GLOB UPDRAFT_SOLVERS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
updraft_add_library(updraft_solvers EXPORT_NAME solvers SOURCES ${UPDRAFT_SOLVERS_SOURCES})
target_link_libraries(updraft_solvers PUBLIC updraft_core Threads::Threads)

# Backends: one target each, plus the factory that knows them all.
add_subdirectory(ipopt)
add_subdirectory(nlopt)
add_subdirectory(sqp)
add_subdirectory(backends)
