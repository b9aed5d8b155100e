find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(_core MODULE module.cpp convert.cpp model.cpp gait.cpp control.cpp robot.cpp)
target_link_libraries(_core PRIVATE bipedpbc::bipedpbc)
install(TARGETS _core LIBRARY DESTINATION bipedpbc COMPONENT python)
# The command's entry point, beside the package (not in it: it guards the package's import).
install(FILES ${PROJECT_SOURCE_DIR}/python/bipedpbc_command.py DESTINATION . COMPONENT python)

# ---- the typing stub bipedpbc/_core.pyi, generated from the module just built -------------
# pybind11-stubgen imports bipedpbc._core from a staging folder that holds only the fresh module
# and an empty __init__.py. Without that file the folder would be a namespace-package portion, and
# an installed bipedpbc (a regular package, which wins over namespace portions wherever it sits on
# sys.path) would be imported instead: a stub of the installed module, not of this build.
# Version 3 at least: 2.x leaves the module prefix in pybind11 3's "bipedpbc._core.Model | None",
# a name the stub does not define.
execute_process(COMMAND ${Python_EXECUTABLE} -c
  "import importlib.metadata as m; assert int(m.version('pybind11-stubgen').split('.')[0]) >= 3"
  RESULT_VARIABLE _stubgen_missing OUTPUT_QUIET ERROR_QUIET)
if(_stubgen_missing)
  message(FATAL_ERROR "pybind11-stubgen >= 3 is not installed for ${Python_EXECUTABLE}; it generates "
    "bipedpbc/_core.pyi. Install it (python -m pip install 'pybind11-stubgen>=3') or build with pip, "
    "which installs the [build-system] requirements of pyproject.toml.")
endif()
set(BIPEDPBC_STUB_DIR ${CMAKE_CURRENT_BINARY_DIR}/stubs)
set(BIPEDPBC_STUB ${BIPEDPBC_STUB_DIR}/bipedpbc/_core.pyi)
add_custom_command(OUTPUT ${BIPEDPBC_STUB}
  COMMAND ${CMAKE_COMMAND} -DPython_EXECUTABLE=${Python_EXECUTABLE} -DMODULE_FILE=$<TARGET_FILE:_core>
          -DSTAGE_DIR=${CMAKE_CURRENT_BINARY_DIR}/stub_stage -DOUTPUT_DIR=${BIPEDPBC_STUB_DIR}
          -DSTUB=${BIPEDPBC_STUB} -P ${CMAKE_CURRENT_SOURCE_DIR}/stubgen.cmake
  DEPENDS _core ${CMAKE_CURRENT_SOURCE_DIR}/stubgen.cmake
  COMMENT "Generating the typing stub bipedpbc/_core.pyi (pybind11-stubgen)"
  VERBATIM)
add_custom_target(_core_stub ALL DEPENDS ${BIPEDPBC_STUB})
install(FILES ${BIPEDPBC_STUB} DESTINATION bipedpbc COMPONENT python)
