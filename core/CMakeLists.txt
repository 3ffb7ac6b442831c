file(GLOB UPDRAFT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
updraft_add_library(updraft_core EXPORT_NAME core SOURCES ${UPDRAFT_CORE_SOURCES})
target_link_libraries(updraft_core PUBLIC Eigen3::Eigen Threads::Threads)
