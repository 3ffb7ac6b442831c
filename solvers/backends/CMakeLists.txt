# The name-based factory that knows every backend (updraft::solvers stays backend-free).
updraft_add_library(updraft_backends EXPORT_NAME backends SOURCES src/backends.cpp src/backend_options.cpp)
target_link_libraries(updraft_backends PUBLIC updraft_solvers updraft_ipopt updraft_nlopt updraft_sqp)
