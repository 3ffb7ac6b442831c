# Installs the current build into a temporary prefix, builds examples/consumer against it with
# find_package(updraft), runs it and checks its output.
# Inputs: -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=..., optionally -DCXX_COMPILER=... (the
# build's compiler) and -DEXTRA_FLAGS=... (compile and link flags the installed libraries need,
# e.g. -fsanitize=address,undefined for a sanitized build).
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
if(NOT EXISTS ${WORK_DIR}/prefix/bin/updraft)
  message(FATAL_ERROR "the install did not leave bin/updraft")
endif()
set(consumer_args -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
if(CXX_COMPILER)
  list(APPEND consumer_args -DCMAKE_CXX_COMPILER=${CXX_COMPILER})
endif()
if(EXTRA_FLAGS)
  list(APPEND consumer_args "-DCMAKE_CXX_FLAGS=${EXTRA_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${EXTRA_FLAGS}")
endif()

# Configures examples/<example> in <build_dir> with the arguments after <out_var>, builds it, runs
# <program> in <build_dir> and sets <out_var> to what it printed; `what` names it in the failures.
function(build_and_run what example build_dir program out_var)
  execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/${example} -B ${build_dir}
                          ${ARGN}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "configuring ${what} failed:\n${out}\n${err}")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} --build ${build_dir} -j2
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "building ${what} failed:\n${out}\n${err}")
  endif()
  execute_process(COMMAND ${build_dir}/${program}
                  WORKING_DIRECTORY ${build_dir} RESULT_VARIABLE rc OUTPUT_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} exited with ${rc}:\n${out}")
  endif()
  set(${out_var} "${out}" PARENT_SCOPE)
endfunction()

build_and_run("the consumer" consumer ${WORK_DIR}/build consumer out ${consumer_args})
if(NOT out MATCHES "variables 36 altitude_gain_m -?[0-9]+\\.[0-9]+ gradient_norm [0-9]+\\.[0-9]+")
  message(FATAL_ERROR "unexpected consumer output: ${out}")
endif()
message(STATUS "consumer: ${out}")

# The benchmark-harness example (examples/bench): two solvers on a user's OCP.
build_and_run(examples/bench bench ${WORK_DIR}/bench-build bench_user_problem out
              -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
if(NOT out MATCHES "## zermelo" OR NOT out MATCHES "\\| sqp \\(default\\) \\| 3 \\|"
   OR NOT EXISTS ${WORK_DIR}/bench-build/bench.json)
  message(FATAL_ERROR "unexpected examples/bench output:\n${out}")
endif()
message(STATUS "examples/bench:\n${out}")

# The collocation example (examples/collocation): a problem posed from scratch, solved by
# collocation with mesh refinement, written with its gnuplot script.
build_and_run(examples/collocation collocation ${WORK_DIR}/collocation-build van_der_pol out
              ${consumer_args})
if(NOT out MATCHES "hermite-simpson, [0-9]+ meshes .*: CONVERGED"
   OR NOT EXISTS ${WORK_DIR}/collocation-build/van_der_pol.dat
   OR NOT EXISTS ${WORK_DIR}/collocation-build/van_der_pol.gp)
  message(FATAL_ERROR "unexpected examples/collocation output:\n${out}")
endif()
message(STATUS "examples/collocation:\n${out}")
