file(GLOB UPDRAFT_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/updraft/*.cpp)
add_executable(updraft ${UPDRAFT_APP_SOURCES})
# updraft_parallel first: it brings MPI (when built with it), whose real MPI symbols must come
# before those of MUMPS-seq's dummy MPI library that Ipopt pulls in (updraft_backends).
target_link_libraries(updraft PRIVATE updraft_parallel updraft_cycles updraft_control updraft_backends
                      updraft_solvers updraft_problems updraft_core CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json)
if(TARGET updraft_studies)
  target_link_libraries(updraft PRIVATE updraft_studies)
endif()
target_compile_definitions(updraft PRIVATE UPDRAFT_VERSION="${PROJECT_VERSION}")
install(TARGETS updraft RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
