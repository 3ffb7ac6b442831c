# Benchmarks two solvers on a problem of one's own with the updraft benchmark harness (an
# installed updraft, found with find_package; the test suite builds it against a temporary
# install: tests/consumer/run_consumer.cmake).
cmake_minimum_required(VERSION 3.25)
project(updraft_bench_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(updraft 0.1 REQUIRED)
add_executable(bench_user_problem main.cpp)
target_link_libraries(bench_user_problem PRIVATE updraft::studies)
