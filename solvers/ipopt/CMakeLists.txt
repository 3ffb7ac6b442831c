# Ipopt backend (Debian: coinor-libipopt-dev 3.11). The pkg-config cflags carry -DHAVE_CSTDDEF,
# without which Ipopt's headers do not compile; they stay PRIVATE (no Ipopt in public headers).
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET GLOBAL ipopt)
updraft_add_library(updraft_ipopt EXPORT_NAME ipopt SOURCES src/ipopt_solver.cpp)
# (updraftConfig.cmake re-creates PkgConfig::IPOPT for consumers of the installed package.)
target_link_libraries(updraft_ipopt PUBLIC updraft_solvers PRIVATE PkgConfig::IPOPT)
