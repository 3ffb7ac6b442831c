# Google Benchmark programs, one per module with hot paths (see each file's header for what it
# measures and the floor it is compared with).
file(GLOB UPDRAFT_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${UPDRAFT_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE updraft_cycles updraft_control updraft_backends updraft_sqp
                        updraft_ipopt updraft_solvers updraft_problems updraft_core
                        benchmark::benchmark)
  # tests/ for the fixtures; problems/src for the step kernel's lane type (glider_lanes.hpp).
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests
                             ${PROJECT_SOURCE_DIR}/problems/src)
endforeach()
