# NLopt backend (Debian: libnlopt-cxx-dev 2.7). Two package configs are installed (nlopt and
# nlopt_cxx); pin the C one, whose NLopt::nlopt carries the C++ wrapper header nlopt.hpp.
find_package(NLopt REQUIRED CONFIG HINTS /usr/lib/x86_64-linux-gnu/cmake/nlopt)
updraft_add_library(updraft_nlopt EXPORT_NAME nlopt SOURCES src/nlopt_solver.cpp)
target_link_libraries(updraft_nlopt PUBLIC updraft_solvers PRIVATE NLopt::nlopt)
