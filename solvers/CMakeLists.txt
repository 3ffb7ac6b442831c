file(GLOB UPDRAFT_SOLVERS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(updraft_solvers ${UPDRAFT_SOLVERS_SOURCES})
add_library(updraft::solvers ALIAS updraft_solvers)
set_target_properties(updraft_solvers PROPERTIES EXPORT_NAME solvers OUTPUT_NAME updraft_solvers
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(updraft_solvers PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(updraft_solvers PUBLIC updraft_core updraft_problems Threads::Threads)
target_compile_features(updraft_solvers PUBLIC cxx_std_20)
install(TARGETS updraft_solvers EXPORT updraftTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# Backends: one target each, plus the factory that knows them all.
add_subdirectory(ipopt)
add_subdirectory(nlopt)
add_subdirectory(backends)
