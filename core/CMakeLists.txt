file(GLOB UPDRAFT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
updraft_add_library(updraft_core EXPORT_NAME core SOURCES ${UPDRAFT_CORE_SOURCES})
target_link_libraries(updraft_core PUBLIC Eigen3::Eigen Threads::Threads)
# glibc's vector math library for sincos4 (core/fast_math.hpp); only with the native-CPU build,
# whose AVX2 target the 4-lane functions need.
find_library(UPDRAFT_LIBMVEC NAMES mvec)
if(UPDRAFT_LIBMVEC AND UPDRAFT_NATIVE_ARCH AND UPDRAFT_HAS_MARCH_NATIVE)
  target_link_libraries(updraft_core PUBLIC mvec)
  target_compile_definitions(updraft_core PUBLIC UPDRAFT_HAVE_LIBMVEC)
endif()
