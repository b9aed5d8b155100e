# GoogleTest suite of the C++ library (Debian's libgtest-dev), and a test that builds the
# downstream project examples/cpp against the installed package.
find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(bipedpbc_tests
  test_model.cpp
  test_hamiltonian.cpp
  test_impact.cpp
  test_ode.cpp
  test_parameters.cpp
  test_no_malloc.cpp
  test_controllers.cpp
  test_simulator.cpp
  test_setup.cpp
  test_hardware.cpp
  test_control_core.cpp
  test_math.cpp
  test_robot.cpp
  test_robot_walk.cpp
)
# SUNDIALS directly too: test_ode compares the wrapper with a plain CVODE set-up.
target_link_libraries(bipedpbc_tests PRIVATE bipedpbc::bipedpbc GTest::gtest_main SUNDIALS::cvode_static
                                             SUNDIALS::nvecserial_static)
target_compile_options(bipedpbc_tests PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)
# One ctest test per TEST(); each runs in its own process, so an Eigen malloc-guard abort
# fails only that test. The slowest, the tolerance scan of the simulator, takes 0.5 s in Release
# and 60 s in a Debug build. A per-test TIMEOUT property wins over `ctest --timeout`, so the limits
# are cache variables: tools/sanitize.sh raises them for its Debug ASan/UBSan build (10-30x slower).
set(BIPEDPBC_TEST_TIMEOUT 180 CACHE STRING "ctest time limit of each GoogleTest test, in seconds")
set(BIPEDPBC_TEST_DISCOVERY_TIMEOUT 60 CACHE STRING
  "time limit of gtest_discover_tests' listing of bipedpbc_tests at build time, in seconds")
gtest_discover_tests(bipedpbc_tests DISCOVERY_TIMEOUT ${BIPEDPBC_TEST_DISCOVERY_TIMEOUT}
                     PROPERTIES TIMEOUT ${BIPEDPBC_TEST_TIMEOUT})

target_include_directories(bipedpbc_tests PRIVATE ${bipedpbc_SOURCE_DIR}/examples/embedded)  # rabbit_gait.h
target_compile_definitions(bipedpbc_tests PRIVATE BIPEDPBC_ROBOTS_DIR="${bipedpbc_SOURCE_DIR}/python/bipedpbc/data/robots"
                                                   BIPEDPBC_DATA_DIR="${bipedpbc_SOURCE_DIR}/python/bipedpbc/data")

# ---- the embedded core: its C API from a C program, and no forbidden symbol in its archive ----
enable_language(C)
add_executable(test_control_api ${bipedpbc_SOURCE_DIR}/tests/c/test_control_api.c)
target_include_directories(test_control_api PRIVATE ${bipedpbc_SOURCE_DIR}/examples/embedded)
target_link_libraries(test_control_api PRIVATE bipedpbc::control m)
set_target_properties(test_control_api PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
add_test(NAME control_c_api COMMAND test_control_api)
add_test(NAME control_symbols
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DFILES=$<TARGET_FILE:bipedpbc_control>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_control_symbols.cmake)

# find_package(bipedpbc) from a clean prefix: install the cpp component of this build tree,
# then configure, build and run examples/cpp with the same generator and compiler.
set(_example_work ${CMAKE_CURRENT_BINARY_DIR}/example_find_package)
add_test(NAME example_find_package
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${bipedpbc_BINARY_DIR}
    -DSOURCE_DIR=${bipedpbc_SOURCE_DIR}/examples/cpp
    -DWORK_DIR=${_example_work}
    -DCONFIG=$<CONFIG>
    "-DGENERATOR=${CMAKE_GENERATOR}"
    -DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DEigen3_DIR=${Eigen3_DIR}
    -DSUNDIALS_DIR=${SUNDIALS_DIR}
    -Dnlohmann_json_DIR=${nlohmann_json_DIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/example_find_package.cmake)
set_tests_properties(example_find_package PROPERTIES TIMEOUT 300)
# The example links the installed static library, so it needs the flags this tree was built with
# (a sanitized libbipedpbc.a needs -fsanitize=... on the example's link line too). CMake takes
# them from CXXFLAGS and LDFLAGS when it configures the example's fresh build directory.
if(CMAKE_CXX_FLAGS OR CMAKE_EXE_LINKER_FLAGS)
  set_property(TEST example_find_package APPEND PROPERTY ENVIRONMENT
    "CXXFLAGS=${CMAKE_CXX_FLAGS}" "LDFLAGS=${CMAKE_EXE_LINKER_FLAGS}")
endif()
