# updraft_parallel: the task farm. Runs command lines as child processes, on local worker slots or
# across the ranks of an mpirun launch (when MPI is found: linked privately, UPDRAFT_HAVE_MPI in
# these sources only; no MPI header is public).
file(GLOB UPDRAFT_PARALLEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
updraft_add_library(updraft_parallel EXPORT_NAME parallel SOURCES ${UPDRAFT_PARALLEL_SOURCES})
if(UPDRAFT_WITH_MPI)
  target_link_libraries(updraft_parallel PRIVATE MPI::MPI_C)
  # The C API only (no deprecated C++ bindings, which would need libmpi_cxx).
  target_compile_definitions(updraft_parallel PRIVATE UPDRAFT_HAVE_MPI OMPI_SKIP_MPICXX=1
                             MPICH_SKIP_MPICXX=1)
endif()
