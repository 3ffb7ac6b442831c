# updraft_control: the controllers. The receding-horizon controller on the Riccati SQP (seed
# paper 3) with its plant settings; the Taylor-series nonlinear predictive control law (seed
# paper 1, eqs 17-64), circle guidance (eqs 65-66) and the two-thermal static-soaring mission of
# the 6DOF glider.
file(GLOB UPDRAFT_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

# The builtin static-soaring scenario (problems/scenarios/static_soar.toml), embedded as a raw
# string so that an installed updraft runs it anywhere; re-configured when the file changes.
set(UPDRAFT_STATIC_SOAR_TOML ${PROJECT_SOURCE_DIR}/problems/scenarios/static_soar.toml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${UPDRAFT_STATIC_SOAR_TOML})
file(READ ${UPDRAFT_STATIC_SOAR_TOML} UPDRAFT_STATIC_SOAR_TEXT)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/builtin_static_soar.cpp
     CONTENT "// Generated from problems/scenarios/static_soar.toml by control/CMakeLists.txt.\n#include <string>\nnamespace updraft::control_detail {\nconst char* builtin_static_soar_text() {\n  return R\"usstoml(@UPDRAFT_STATIC_SOAR_TEXT@)usstoml\";\n}\n}  // namespace updraft::control_detail\n"
     @ONLY)

updraft_add_library(updraft_control EXPORT_NAME control
                    SOURCES ${UPDRAFT_CONTROL_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/builtin_static_soar.cpp)
target_link_libraries(updraft_control PUBLIC updraft_sqp updraft_problems updraft_core
                      PRIVATE tomlplusplus::tomlplusplus)
