# cmake -P script run by the ctest test example_find_package. Inputs (-D): BUILD_DIR (the built
# bipedpbc tree), SOURCE_DIR (examples/cpp), WORK_DIR (scratch, recreated), CONFIG, GENERATOR,
# MAKE_PROGRAM, CXX_COMPILER, and the dependency hints Eigen3_DIR, SUNDIALS_DIR, nlohmann_json_DIR.
cmake_minimum_required(VERSION 3.18)

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "example_find_package: ${what} failed (${rc})")
  endif()
endfunction()

set(prefix ${WORK_DIR}/prefix)
set(build ${WORK_DIR}/build)
file(REMOVE_RECURSE ${WORK_DIR})  # a stale prefix or cache would hide install mistakes

run("install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix} --component cpp --config ${CONFIG})

# Only the fresh prefix provides bipedpbc; the dependencies are located as in the main build.
set(hints)
foreach(dep Eigen3 SUNDIALS nlohmann_json)
  if(${dep}_DIR)
    list(APPEND hints -D${dep}_DIR=${${dep}_DIR})
  endif()
endforeach()
set(make_program)
if(MAKE_PROGRAM)
  set(make_program -DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM})
endif()
run("configure" ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${build} -G ${GENERATOR} ${make_program}
    -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_BUILD_TYPE=${CONFIG}
    -DCMAKE_PREFIX_PATH=${prefix} ${hints})
run("build" ${CMAKE_COMMAND} --build ${build} --config ${CONFIG})

# Single-config generators put the executable in the build dir, multi-config ones below CONFIG.
set(exe ${build}/bipedpbc_example)
if(NOT EXISTS ${exe} AND NOT EXISTS ${exe}.exe)
  set(exe ${build}/${CONFIG}/bipedpbc_example)
endif()
run("running the example" ${exe})
