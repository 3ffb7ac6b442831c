file(GLOB UPDRAFT_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/updraft/*.cpp)
if(UPDRAFT_APP_SOURCES)
  add_executable(updraft ${UPDRAFT_APP_SOURCES})
  target_link_libraries(updraft PRIVATE updraft_backends updraft_solvers updraft_problems updraft_core CLI11::CLI11
                        fmt::fmt nlohmann_json::nlohmann_json)
  install(TARGETS updraft RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
if(TARGET updraft AND TARGET updraft_sqp)
  target_link_libraries(updraft PRIVATE updraft_sqp)  # mpc, sensitivity
endif()
if(TARGET updraft AND TARGET updraft_control)
  target_link_libraries(updraft PRIVATE updraft_control)  # static-soar, trade-study
endif()
if(TARGET updraft)
  target_compile_definitions(updraft PRIVATE UPDRAFT_VERSION="${PROJECT_VERSION}")
endif()
