include(GoogleTest)
# One test program per module; every *_test.cpp in the module's folder belongs to it.
foreach(module core problems solvers apps sqp sixdof)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  if(sources)
    add_executable(${module}_tests ${sources})
    target_link_libraries(${module}_tests PRIVATE updraft_problems updraft_core GTest::gtest_main)
    if(TARGET updraft_solvers)
      target_link_libraries(${module}_tests PRIVATE updraft_solvers)
    endif()
    target_include_directories(${module}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${module}_tests PRIVATE
      UPDRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      UPDRAFT_BINARY_DIR="${PROJECT_BINARY_DIR}")
    # Each module's tests carry its name as a label (ctest -L: scripts/ci_sanitize.sh's subset).
    gtest_discover_tests(${module}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${module})
  endif()
endforeach()
# The conformance suite of the NLP backends lives in solvers_tests.
if(TARGET solvers_tests AND TARGET updraft_backends)
  target_link_libraries(solvers_tests PRIVATE updraft_backends)
endif()
# The Riccati SQP and receding-horizon controller (solvers/sqp).
if(TARGET sqp_tests AND TARGET updraft_sqp)
  target_link_libraries(sqp_tests PRIVATE updraft_sqp)
endif()
if(TARGET apps_tests AND TARGET updraft)
  add_dependencies(apps_tests updraft)
endif()
# The input-file readers of the program are tested (and fuzzed, fuzz/) on their own.
if(TARGET apps_tests)
  target_sources(apps_tests PRIVATE ${PROJECT_SOURCE_DIR}/apps/updraft/input_files.cpp)
  target_include_directories(apps_tests PRIVATE ${PROJECT_SOURCE_DIR}/apps/updraft)
  target_link_libraries(apps_tests PRIVATE fmt::fmt nlohmann_json::nlohmann_json CLI11::CLI11)
endif()
# The 6DOF glider and Taylor-series NMPC (issue 6); the CLI tests run the updraft binary.
if(TARGET sixdof_tests)
  target_link_libraries(sixdof_tests PRIVATE updraft_control)
  if(TARGET updraft)
    add_dependencies(sixdof_tests updraft)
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
set_tests_properties(consumer.installed_package PROPERTIES TIMEOUT 600 LABELS consumer)
