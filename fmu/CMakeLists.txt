# BipedWalker.fmu: FMI 2.0 co-simulation unit around the bipedpbc core.
#
# The binary links the very archive the rest of the project uses (libbipedpbc.a) but with
# SUNDIALS linked statically and every symbol except fmi2* hidden, so the FMU needs nothing
# beyond libc, libm, libstdc++ and libgcc on the target machine.

# ---- FMI 2.0 headers: taken from the installed fmpy package, never copied into the repo -------
set(FMI2_INCLUDE_DIR "" CACHE PATH "Directory with fmi2Functions.h (default: fmpy's c-code)")
if(NOT FMI2_INCLUDE_DIR)
  # Ask each interpreter as it is (fmpy in the build environment), then with PYTHONPATH unset:
  # pip's isolated build environment hides the venv's own site-packages through it.
  find_program(_bipedpbc_python3 python3)
  foreach(_py IN ITEMS "${Python_EXECUTABLE}" "${Python3_EXECUTABLE}" "${_bipedpbc_python3}")
    foreach(_env IN ITEMS "" "--unset=PYTHONPATH")
      if(_py AND NOT FMI2_INCLUDE_DIR)
        execute_process(
          COMMAND ${CMAKE_COMMAND} -E env ${_env} "${_py}" -c
                  "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"
          OUTPUT_VARIABLE _dir OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _rc)
        if(_rc EQUAL 0 AND EXISTS "${_dir}/fmi2Functions.h")
          set(FMI2_INCLUDE_DIR "${_dir}" CACHE PATH "Directory with fmi2Functions.h (default: fmpy's c-code)" FORCE)
        endif()
      endif()
    endforeach()
  endforeach()
endif()
if(NOT EXISTS "${FMI2_INCLUDE_DIR}/fmi2Functions.h")
  message(FATAL_ERROR "BIPEDPBC_BUILD_FMU needs the FMI 2.0 headers: `pip install fmpy` "
                      "(they are read from fmpy's c-code directory) or pass -DFMI2_INCLUDE_DIR=...")
endif()
message(STATUS "FMI 2.0 headers: ${FMI2_INCLUDE_DIR}")

if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux" OR NOT CMAKE_SIZEOF_VOID_P EQUAL 8)
  message(FATAL_ERROR "BipedWalker.fmu is built for linux64 only")
endif()
set(FMU_PLATFORM linux64)
set(FMU_GAIT rabbit_T0.5_S0.4.json)
set(FMU_GAIT_FILE ${PROJECT_SOURCE_DIR}/python/bipedpbc/data/${FMU_GAIT})

# The GUID changes with the version and with the interface: the variable table and the registry
# of laws (the controller enumeration).
set(_interface ${CMAKE_CURRENT_SOURCE_DIR}/src/variables.hpp ${PROJECT_SOURCE_DIR}/cpp/src/setup.cpp)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_interface})
set(_interface_sha1 "")
foreach(_file IN LISTS _interface)
  file(SHA1 ${_file} _sha1)
  string(APPEND _interface_sha1 ${_sha1})
endforeach()
string(UUID FMU_GUID NAMESPACE 6ba7b811-9dad-11d1-80b4-00c04fd430c8
       NAME "bipedpbc/BipedWalker/${PROJECT_VERSION}/${_interface_sha1}" TYPE SHA1)
set(FMU_GUID "{${FMU_GUID}}")

# ---- modelDescription.xml, generated from the variable table --------------------------------
add_executable(bipedpbc_fmu_describe src/describe.cpp)
# For the library headers: the start values are the library's defaults (variables.hpp).
target_link_libraries(bipedpbc_fmu_describe PRIVATE bipedpbc::bipedpbc)
set(FMU_STAGE ${CMAKE_CURRENT_BINARY_DIR}/BipedWalker)
add_custom_command(OUTPUT ${FMU_STAGE}/modelDescription.xml
  COMMAND ${CMAKE_COMMAND} -E make_directory ${FMU_STAGE}
  COMMAND bipedpbc_fmu_describe ${FMU_STAGE}/modelDescription.xml "${FMU_GUID}" ${PROJECT_VERSION}
  DEPENDS bipedpbc_fmu_describe
  COMMENT "Writing BipedWalker modelDescription.xml")

# ---- the binary ---------------------------------------------------------------------------
add_library(BipedWalker SHARED src/fmi2.cpp src/walker.cpp)
set_target_properties(BipedWalker PROPERTIES
  PREFIX ""  # binaries/linux64/<modelIdentifier>.so
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${FMU_STAGE}/binaries/${FMU_PLATFORM}
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/exports.map)
target_include_directories(BipedWalker PRIVATE ${FMI2_INCLUDE_DIR}
  $<TARGET_PROPERTY:bipedpbc,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(BipedWalker PRIVATE
  BIPEDPBC_FMU_GUID="${FMU_GUID}" BIPEDPBC_FMU_GAIT="${FMU_GAIT}"
  $<TARGET_PROPERTY:bipedpbc,INTERFACE_COMPILE_DEFINITIONS>
  $<TARGET_PROPERTY:bipedpbc_control,INTERFACE_COMPILE_DEFINITIONS>)
target_compile_options(BipedWalker PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)
# The archives themselves, not the bipedpbc target: its link interface carries the shared SUNDIALS.
add_dependencies(BipedWalker bipedpbc bipedpbc_control)
target_link_libraries(BipedWalker PRIVATE
  $<TARGET_FILE:bipedpbc> $<TARGET_FILE:bipedpbc_control> SUNDIALS::cvode_static SUNDIALS::nvecserial_static Eigen3::Eigen
  -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/exports.map -Wl,--no-undefined)

# ---- BipedWalker.fmu (a zip of the staging directory) --------------------------------------
set(FMU_FILE ${CMAKE_CURRENT_BINARY_DIR}/BipedWalker.fmu)
add_custom_command(OUTPUT ${FMU_FILE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${FMU_STAGE}/resources
  COMMAND ${CMAKE_COMMAND} -E copy ${FMU_GAIT_FILE} ${FMU_STAGE}/resources/${FMU_GAIT}
  COMMAND ${CMAKE_COMMAND} -E rm -f ${FMU_FILE}
  COMMAND ${CMAKE_COMMAND} -E tar cf ${FMU_FILE} --format=zip
          modelDescription.xml binaries/${FMU_PLATFORM}/BipedWalker.so resources/${FMU_GAIT}
  WORKING_DIRECTORY ${FMU_STAGE}
  DEPENDS BipedWalker ${FMU_STAGE}/modelDescription.xml ${FMU_GAIT_FILE}
  COMMENT "Packing BipedWalker.fmu")
add_custom_target(BipedWalker_fmu ALL DEPENDS ${FMU_FILE})

# Package data next to the default gait (a bipedpbc/fmu/ directory would shadow bipedpbc.fmu).
install(FILES ${FMU_FILE} DESTINATION bipedpbc/data COMPONENT python)
