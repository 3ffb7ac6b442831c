include(GoogleTest)
# One test program per module (tests mirror the modules; sqp is the solvers' sub-module
# solvers/sqp); every *_test.cpp in the module's folder belongs to it. Each links the libraries
# its tests set their problems up with (a sanitizer build of one module's tests builds only those).
set(UPDRAFT_TEST_LIBRARIES updraft_cycles updraft_control updraft_backends updraft_sqp
    updraft_ipopt updraft_nlopt updraft_solvers updraft_problems updraft_core)
if(TARGET updraft_studies)
  list(PREPEND UPDRAFT_TEST_LIBRARIES updraft_studies)
endif()
set(UPDRAFT_core_TEST_LIBRARIES updraft_core)
set(UPDRAFT_parallel_TEST_LIBRARIES updraft_parallel)
set(UPDRAFT_problems_TEST_LIBRARIES updraft_problems updraft_core)
set(UPDRAFT_solvers_TEST_LIBRARIES updraft_cycles updraft_backends updraft_sqp updraft_ipopt
    updraft_nlopt updraft_solvers updraft_problems updraft_core)
set(UPDRAFT_sqp_TEST_LIBRARIES updraft_cycles updraft_control updraft_backends updraft_sqp
    updraft_ipopt updraft_nlopt updraft_solvers updraft_problems updraft_core)
foreach(module core parallel problems solvers sqp cycles control studies apps)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  if(sources)
    add_executable(${module}_tests ${sources})
    if(DEFINED UPDRAFT_${module}_TEST_LIBRARIES)
      target_link_libraries(${module}_tests PRIVATE ${UPDRAFT_${module}_TEST_LIBRARIES}
                            GTest::gtest_main)
    else()
      target_link_libraries(${module}_tests PRIVATE ${UPDRAFT_TEST_LIBRARIES} GTest::gtest_main)
    endif()
    target_include_directories(${module}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${module}_tests PRIVATE
      UPDRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      UPDRAFT_BINARY_DIR="${PROJECT_BINARY_DIR}")
    # Each module's tests carry its name as a label (ctest -L: scripts/ci_sanitize.sh's subset).
    gtest_discover_tests(${module}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${module})
    if(TARGET updraft AND module MATCHES "^(apps|control)$")
      add_dependencies(${module}_tests updraft)  # their CLI tests run the updraft binary
    endif()
  endif()
endforeach()
# The input-file readers of the program are tested (and fuzzed, fuzz/) on their own.
if(TARGET apps_tests)
  target_sources(apps_tests PRIVATE ${PROJECT_SOURCE_DIR}/apps/updraft/input_files.cpp)
  target_include_directories(apps_tests PRIVATE ${PROJECT_SOURCE_DIR}/apps/updraft)
  target_link_libraries(apps_tests PRIVATE fmt::fmt nlohmann_json::nlohmann_json CLI11::CLI11)
  # The sweep's MPI test runs `mpirun -np 2` when the task farm has its MPI mode.
  if(UPDRAFT_WITH_MPI)
    target_compile_definitions(apps_tests PRIVATE UPDRAFT_TEST_WITH_MPI)
  endif()
endif()

# The installed package: a separate project finds and links it. Under UPDRAFT_SANITIZE the
# installed static libraries are instrumented, so the consumer is compiled and linked with the
# same sanitizer flags (a consumer of a sanitized install must be).
set(UPDRAFT_CONSUMER_FLAGS "")
if(UPDRAFT_SANITIZE)
  set(UPDRAFT_CONSUMER_FLAGS "-fsanitize=address,undefined")
endif()
add_test(NAME consumer.installed_package
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${PROJECT_BINARY_DIR}/consumer-test
                 -DCXX_COMPILER=${CMAKE_CXX_COMPILER} "-DEXTRA_FLAGS=${UPDRAFT_CONSUMER_FLAGS}" -P
                 ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties(consumer.installed_package PROPERTIES TIMEOUT 600)

# The module rules: which module may include which (docs/architecture.md), and public headers that
# compile on their own.
add_test(NAME modules.dependencies
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DCHECK=deps -P
                 ${CMAKE_CURRENT_SOURCE_DIR}/modules/check_modules.cmake)
# Every public header compiles on its own: one generated translation unit per header, built with
# the tests (ccache makes the rebuilds free).
set(UPDRAFT_HEADER_CHECK_SOURCES "")
foreach(module core parallel problems solvers cycles control studies)
  file(GLOB_RECURSE headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${module}/*.hpp)
  foreach(h ${headers})
    if(NOT h MATCHES "/include/(updraft/.*)$")
      continue()
    endif()
    set(include_path ${CMAKE_MATCH_1})
    string(REPLACE "/" "_" stem ${include_path})
    set(tu ${CMAKE_CURRENT_BINARY_DIR}/header_check/${stem}.cpp)
    file(CONFIGURE OUTPUT ${tu} CONTENT "#include \"${include_path}\"\n")
    list(APPEND UPDRAFT_HEADER_CHECK_SOURCES ${tu})
  endforeach()
endforeach()
add_library(updraft_header_check OBJECT ${UPDRAFT_HEADER_CHECK_SOURCES})
target_link_libraries(updraft_header_check PRIVATE ${UPDRAFT_TEST_LIBRARIES} updraft_parallel)
# ... and the check fails on a tree that breaks the rule (the solver layer including a glider).
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/modules/bad_tree/solvers/src/uses_glider.cpp
     CONTENT "#include \"updraft/problems/glider.hpp\"\n")
add_test(NAME modules.dependencies_catch_a_violation
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_BINARY_DIR}/modules/bad_tree
                 -DCHECK=deps -P ${CMAKE_CURRENT_SOURCE_DIR}/modules/check_modules.cmake)
set_tests_properties(modules.dependencies_catch_a_violation PROPERTIES
                     PASS_REGULAR_EXPRESSION "uses_glider.cpp: module solvers includes")

# The task farm's child program and its MPI run: two ranks under mpirun (as root: allowed by the
# environment; --oversubscribe for more ranks than cores), skipped (exit 77) without MPI.
add_executable(farm_child parallel/farm_child.cpp)
add_executable(farm_mpi_driver parallel/farm_mpi_driver.cpp)
target_link_libraries(farm_mpi_driver PRIVATE updraft_parallel)
if(TARGET parallel_tests)
  target_compile_definitions(parallel_tests PRIVATE UPDRAFT_FARM_CHILD="$<TARGET_FILE:farm_child>")
  add_dependencies(parallel_tests farm_child)
endif()
if(UPDRAFT_WITH_MPI AND MPIEXEC_EXECUTABLE)
  add_test(NAME parallel.mpi_two_ranks
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe
                   $<TARGET_FILE:farm_mpi_driver> $<TARGET_FILE:farm_child>)
else()
  add_test(NAME parallel.mpi_two_ranks
           COMMAND farm_mpi_driver $<TARGET_FILE:farm_child>)
endif()
set_tests_properties(parallel.mpi_two_ranks PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS parallel
                     ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
# The glider's lane kernels (problems/src/glider_lanes.hpp) are tested against the one-step path.
if(TARGET problems_tests)
  target_include_directories(problems_tests PRIVATE ${PROJECT_SOURCE_DIR}/problems/src)
endif()
