# Riccati SQP (paper 3), its sparse-KKT cross-check and the sparse-KKT SQP backend "sqp" for
# coupled problems (the periodic cycles). The receding-horizon controller built on the Riccati SQP
# lives in control/.
# SuiteSparse 5.12 ships no CMake config: find UMFPACK and its dependencies directly.
find_path(UPDRAFT_SUITESPARSE_INCLUDE_DIR umfpack.h PATH_SUFFIXES suitesparse REQUIRED)
set(UPDRAFT_SUITESPARSE_LIBRARIES)
foreach(lib umfpack cholmod amd colamd camd ccolamd suitesparseconfig)
  find_library(UPDRAFT_SUITESPARSE_${lib}_LIBRARY NAMES ${lib} REQUIRED)
  list(APPEND UPDRAFT_SUITESPARSE_LIBRARIES ${UPDRAFT_SUITESPARSE_${lib}_LIBRARY})
endforeach()

updraft_add_library(updraft_sqp EXPORT_NAME sqp
                    SOURCES src/kkt.cpp src/restoration_nlp.cpp src/sparse_kkt.cpp src/sparse_sqp.cpp
                            src/sparse_sqp_restoration.cpp src/sparse_sqp_run.cpp
                            src/thread_support.cpp)
target_include_directories(updraft_sqp PRIVATE ${UPDRAFT_SUITESPARSE_INCLUDE_DIR})
target_link_libraries(updraft_sqp PUBLIC updraft_solvers updraft_core
                      PRIVATE ${UPDRAFT_SUITESPARSE_LIBRARIES})
