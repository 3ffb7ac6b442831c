file(GLOB UPDRAFT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(updraft_core ${UPDRAFT_CORE_SOURCES})
add_library(updraft::core ALIAS updraft_core)
set_target_properties(updraft_core PROPERTIES EXPORT_NAME core OUTPUT_NAME updraft_core
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(updraft_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(updraft_core PUBLIC Eigen3::Eigen Threads::Threads)
target_compile_features(updraft_core PUBLIC cxx_std_20)
install(TARGETS updraft_core EXPORT updraftTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
