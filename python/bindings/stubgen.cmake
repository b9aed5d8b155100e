# cmake -DPython_EXECUTABLE=... -DMODULE_FILE=... -DSTAGE_DIR=... -DOUTPUT_DIR=... -DSTUB=... -P stubgen.cmake
# Writes STUB (OUTPUT_DIR/bipedpbc/_core.pyi) for the built module MODULE_FILE, imported from
# STAGE_DIR/bipedpbc/ where it is the only module (CMakeLists.txt says why). Any stubgen error
# fails the build: a wheel must not ship without its stub or with a stub that has holes.
#   --exit-code                      an unparsable signature or default is an error, not a silent "..."
#   --numpy-array-remove-parameters  pybind11 2.x's numpy.ndarray[numpy.float64[5, 1]] (not a valid
#                                    type) becomes numpy.ndarray; pybind11 >= 3 already writes
#                                    numpy.typing.NDArray[numpy.float64] and is left as it is
file(REMOVE_RECURSE ${STAGE_DIR} ${OUTPUT_DIR})
file(MAKE_DIRECTORY ${STAGE_DIR}/bipedpbc)
file(WRITE ${STAGE_DIR}/bipedpbc/__init__.py "")
file(COPY ${MODULE_FILE} DESTINATION ${STAGE_DIR}/bipedpbc)
set(ENV{PYTHONPATH} ${STAGE_DIR})
execute_process(
  COMMAND ${Python_EXECUTABLE} -m pybind11_stubgen bipedpbc._core --exit-code --numpy-array-remove-parameters
          -o ${OUTPUT_DIR}
  RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE output)
if(NOT result EQUAL 0 OR NOT EXISTS ${STUB})
  message(FATAL_ERROR "pybind11-stubgen could not write the typing stub ${STUB} (exit ${result}):\n${output}\n"
    "Fix the binding it names (a default argument without a Python repr needs py::arg_v with a "
    "description) or the stubgen options in python/bindings/stubgen.cmake.")
endif()
