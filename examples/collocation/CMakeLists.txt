# Poses a problem of one's own against the public Ocp interface (the Van der Pol oscillator with a
# bounded control and a state constraint), solves it by direct collocation with mesh refinement
# and Ipopt, and writes the trajectory and a gnuplot script (an installed updraft, found with
# find_package; the test suite builds it against a temporary install:
# tests/consumer/run_consumer.cmake).
cmake_minimum_required(VERSION 3.25)
project(updraft_collocation_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(updraft 0.1 REQUIRED)
add_executable(van_der_pol main.cpp)
target_link_libraries(van_der_pol PRIVATE updraft::backends updraft::solvers updraft::core)
