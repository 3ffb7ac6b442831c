# Ipopt backend (Debian: coinor-libipopt-dev 3.11). The pkg-config cflags carry -DHAVE_CSTDDEF,
# without which Ipopt's headers do not compile; they stay PRIVATE (no Ipopt in public headers).
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET GLOBAL ipopt)
add_library(updraft_ipopt src/ipopt_solver.cpp)
add_library(updraft::ipopt ALIAS updraft_ipopt)
set_target_properties(updraft_ipopt PROPERTIES EXPORT_NAME ipopt OUTPUT_NAME updraft_ipopt
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(updraft_ipopt PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(updraft_ipopt PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src)
# (updraftConfig.cmake re-creates PkgConfig::IPOPT for consumers of the installed package.)
target_link_libraries(updraft_ipopt PUBLIC updraft_solvers PRIVATE PkgConfig::IPOPT)
install(TARGETS updraft_ipopt EXPORT updraftTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
