# The name-based factory that knows every backend (updraft::solvers stays backend-free).
add_library(updraft_backends src/backends.cpp)
add_library(updraft::backends ALIAS updraft_backends)
set_target_properties(updraft_backends PROPERTIES EXPORT_NAME backends OUTPUT_NAME updraft_backends
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(updraft_backends PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(updraft_backends PUBLIC updraft_solvers updraft_ipopt updraft_nlopt)
install(TARGETS updraft_backends EXPORT updraftTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
