cmake_minimum_required(VERSION 3.25)
project(updraft VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(UPDRAFT_BUILD_TESTS "Build the test suite" ON)
option(UPDRAFT_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(UPDRAFT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# The libFuzzer harnesses of fuzz/ (clang only): every target is then compiled with ASan, UBSan and
# libFuzzer's coverage instrumentation, with assertions on. Build only the `fuzzers` target.
option(UPDRAFT_BUILD_FUZZERS "Build the libFuzzer harnesses (clang; ASan + UBSan)" OFF)
# -march=native on every updraft library, PUBLIC so that everything linking them (apps, tests, an
# installed package's consumers) compiles Eigen with the same vector width and alignment. The
# Riccati SQP iteration and the RK4 derivatives run about 1.5x faster with AVX2/FMA. Turn it off
# for binaries that must run on other CPUs.
option(UPDRAFT_NATIVE_ARCH "Compile for the build machine's CPU (-march=native)" ON)

if(UPDRAFT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(UPDRAFT_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "UPDRAFT_BUILD_FUZZERS needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -UNDEBUG)
  add_compile_options("-DTOML_ASSERT(expr)=static_assert(true)")
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
if(UPDRAFT_NATIVE_ARCH)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native UPDRAFT_HAS_MARCH_NATIVE)
  if(NOT UPDRAFT_HAS_MARCH_NATIVE)
    message(STATUS "updraft: the compiler does not take -march=native; building for the generic CPU")
  endif()
endif()
include(cmake/UpdraftModule.cmake)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(tomlplusplus 3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
# MPI for the task farm's multi-machine mode (parallel/); without it the farm runs local workers.
option(UPDRAFT_USE_MPI "Build the task farm's MPI mode when MPI is found" ON)
set(UPDRAFT_WITH_MPI OFF)
if(UPDRAFT_USE_MPI AND NOT UPDRAFT_BUILD_FUZZERS)
  enable_language(C)  # FindMPI checks its C component with the C compiler
  find_package(MPI COMPONENTS C)
  if(MPI_C_FOUND)
    set(UPDRAFT_WITH_MPI ON)
  endif()
endif()
message(STATUS "updraft: task farm MPI mode ${UPDRAFT_WITH_MPI}")

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

add_subdirectory(core)
add_subdirectory(parallel)
add_subdirectory(problems)
add_subdirectory(solvers)
add_subdirectory(cycles)
add_subdirectory(control)
add_subdirectory(studies)
add_subdirectory(apps)
if(UPDRAFT_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

if(UPDRAFT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()

if(UPDRAFT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# Installation and the exported package config.
include(CMakePackageConfigHelpers)
install(EXPORT updraftTargets NAMESPACE updraft:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/updraft)
configure_package_config_file(cmake/updraftConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/updraftConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/updraft)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/updraftConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/updraftConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/updraftConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/updraft)
