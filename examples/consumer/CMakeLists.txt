# A separate project that uses an installed updraft through find_package (the test suite builds
# it against a temporary install: tests/consumer/run_consumer.cmake).
cmake_minimum_required(VERSION 3.25)
project(updraft_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(updraft 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE updraft::problems updraft::core)
