include(GoogleTest)
# One test program per module (tests mirror the modules; sqp is the solvers' sub-module
# solvers/sqp); every *_test.cpp in the module's folder belongs to it. Each links the libraries
# of every module: a test may set up its problem with any of them.
set(UPDRAFT_TEST_LIBRARIES updraft_cycles updraft_control updraft_backends updraft_sqp
    updraft_ipopt updraft_nlopt updraft_solvers updraft_problems updraft_core)
if(TARGET updraft_studies)
  list(PREPEND UPDRAFT_TEST_LIBRARIES updraft_studies)
endif()
foreach(module core problems solvers sqp cycles control studies apps)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  if(sources)
    add_executable(${module}_tests ${sources})
    target_link_libraries(${module}_tests PRIVATE ${UPDRAFT_TEST_LIBRARIES} GTest::gtest_main)
    target_include_directories(${module}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${module}_tests PRIVATE
      UPDRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      UPDRAFT_BINARY_DIR="${PROJECT_BINARY_DIR}")
    gtest_discover_tests(${module}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
    if(TARGET updraft)
      add_dependencies(${module}_tests updraft)  # the CLI tests run the updraft binary
    endif()
  endif()
endforeach()

# The installed package: a separate project finds and links it.
add_test(NAME consumer.installed_package
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${PROJECT_BINARY_DIR}/consumer-test -P
                 ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties(consumer.installed_package PROPERTIES TIMEOUT 600)
