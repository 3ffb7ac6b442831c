# NLopt backend (Debian: libnlopt-cxx-dev 2.7). Two package configs are installed (nlopt and
# nlopt_cxx); pin the C one, whose NLopt::nlopt carries the C++ wrapper header nlopt.hpp.
find_package(NLopt REQUIRED CONFIG HINTS /usr/lib/x86_64-linux-gnu/cmake/nlopt)
add_library(updraft_nlopt src/nlopt_solver.cpp)
add_library(updraft::nlopt ALIAS updraft_nlopt)
set_target_properties(updraft_nlopt PROPERTIES EXPORT_NAME nlopt OUTPUT_NAME updraft_nlopt
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(updraft_nlopt PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(updraft_nlopt PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src)
target_link_libraries(updraft_nlopt PUBLIC updraft_solvers PRIVATE NLopt::nlopt)
install(TARGETS updraft_nlopt EXPORT updraftTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
