cmake_minimum_required(VERSION 3.18)

# The version is written once, in pyproject.toml; the C++ build reads it from there.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml" _version_line REGEX "^version *= *\"[0-9.]+\"")
string(REGEX REPLACE "^version *= *\"([0-9.]+)\".*" "\\1" BIPEDPBC_VERSION "${_version_line}")
project(bipedpbc VERSION ${BIPEDPBC_VERSION} LANGUAGES CXX)

option(BIPEDPBC_BUILD_PYTHON "Build the pybind11 extension bipedpbc._core" OFF)
option(BIPEDPBC_BUILD_FMU "Build the FMI 2.0 co-simulation unit" OFF)
# The test suite by default only when this is the top-level project (not inside a consumer's build).
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(_bipedpbc_top_level ON)
else()
  set(_bipedpbc_top_level OFF)
endif()
option(BIPEDPBC_BUILD_TESTS "Build the GoogleTest suite" ${_bipedpbc_top_level})
option(BIPEDPBC_BUILD_BENCHMARKS "Build the C++ benchmarks" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# The embedded core alone (a firmware build: no SUNDIALS, no JSON, no tests, no PIC).
option(BIPEDPBC_CONTROL_ONLY "Build only bipedpbc::control" OFF)
if(NOT BIPEDPBC_CONTROL_ONLY)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # the archives go into the Python extension and the FMU
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# ---- bipedpbc::control: the embedded core -------------------------------------------------
# Model, port-Hamiltonian form, virtual constraints and the control laws: Eigen only, compiled
# without exceptions and RTTI, no heap (tests/cpp/check_control_symbols.cmake proves it from nm).
add_library(bipedpbc_control STATIC
  cpp/src/control/status.cpp
  cpp/src/control/math.cpp
  cpp/src/control/parameters.cpp
  cpp/src/control/model.cpp
  cpp/src/control/hamiltonian.cpp
  cpp/src/control/constraints.cpp
  cpp/src/control/laws.cpp
  cpp/src/control/c_api.cpp
)
add_library(bipedpbc::control ALIAS bipedpbc_control)
set_target_properties(bipedpbc_control PROPERTIES EXPORT_NAME control)
target_include_directories(bipedpbc_control PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(bipedpbc_control PUBLIC Eigen3::Eigen)
target_compile_features(bipedpbc_control PUBLIC cxx_std_17)
target_compile_options(bipedpbc_control PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -fno-math-errno -ffp-contract=off -fno-exceptions -fno-rtti>)

if(BIPEDPBC_CONTROL_ONLY)
  return()
endif()

# CVODE: the optimized build of Debian's source that tools/build_sundials.sh leaves in
# build/sundials when it is there (Debian's binaries are compiled without optimization), else
# Debian's. Linked statically either way: one copy, and the extension and the FMU carry it.
set(BIPEDPBC_SUNDIALS_PREFIX "${CMAKE_CURRENT_SOURCE_DIR}/build/sundials" CACHE PATH
  "Prefix of an optimized SUNDIALS (tools/build_sundials.sh); used when it exists")
unset(SUNDIALS_DIR CACHE)  # searched afresh: build/sundials may have appeared or gone
if(EXISTS "${BIPEDPBC_SUNDIALS_PREFIX}/lib/cmake/sundials/SUNDIALSConfig.cmake")
  find_package(SUNDIALS REQUIRED COMPONENTS cvode nvecserial PATHS "${BIPEDPBC_SUNDIALS_PREFIX}" NO_DEFAULT_PATH)
  set(BIPEDPBC_SUNDIALS "optimized, ${BIPEDPBC_SUNDIALS_PREFIX}")
else()
  find_package(SUNDIALS REQUIRED COMPONENTS cvode nvecserial)
  set(BIPEDPBC_SUNDIALS "Debian's, unoptimized (tools/build_sundials.sh builds a faster one)")
endif()
message(STATUS "bipedpbc: SUNDIALS ${SUNDIALS_VERSION}: ${BIPEDPBC_SUNDIALS}")
find_package(nlohmann_json 3.2 REQUIRED)

configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/bipedpbc/version.hpp @ONLY)

# ---- bipedpbc::bipedpbc: the full library on the core ---------------------------------------
add_library(bipedpbc STATIC
  cpp/src/parameters.cpp
  cpp/src/ode.cpp
  cpp/src/gait.cpp
  cpp/src/zero_dynamics.cpp
  cpp/src/controllers.cpp
  cpp/src/simulator.cpp
  cpp/src/setup.cpp
  cpp/src/hardware.cpp
  cpp/src/robot.cpp
  cpp/src/robot_model.cpp
  cpp/src/robot_laws.cpp
  cpp/src/robot_simulator.cpp
)
add_library(bipedpbc::bipedpbc ALIAS bipedpbc)
target_include_directories(bipedpbc PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# nlohmann_json is header-only and private to the parsers: consumers never need it.
target_link_libraries(bipedpbc
  PUBLIC bipedpbc_control Eigen3::Eigen
  PRIVATE SUNDIALS::cvode_static SUNDIALS::nvecserial_static $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
target_compile_features(bipedpbc PUBLIC cxx_std_17)
target_compile_options(bipedpbc PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -fno-math-errno>)

# Eigen's run-time allocation check, for the no-allocation tests. In-tree builds only: an
# installed package's consumers never see the macro (and the check costs one branch).
option(BIPEDPBC_MALLOC_GUARD "Compile in Eigen's malloc guard (EIGEN_RUNTIME_NO_MALLOC)" ${BIPEDPBC_BUILD_TESTS})
if(BIPEDPBC_MALLOC_GUARD)
  target_compile_definitions(bipedpbc_control PUBLIC $<BUILD_INTERFACE:EIGEN_RUNTIME_NO_MALLOC>)
endif()

# ---- install and export: find_package(bipedpbc) -> bipedpbc::bipedpbc --------------------
install(TARGETS bipedpbc_control bipedpbc EXPORT bipedpbcTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT cpp
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY cpp/include/bipedpbc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT cpp)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/bipedpbc/version.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/bipedpbc COMPONENT cpp)
set(BIPEDPBC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/bipedpbc)
install(EXPORT bipedpbcTargets NAMESPACE bipedpbc:: DESTINATION ${BIPEDPBC_CMAKE_DIR} COMPONENT cpp)
configure_package_config_file(cmake/bipedpbcConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/bipedpbcConfig.cmake INSTALL_DESTINATION ${BIPEDPBC_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/bipedpbcConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/bipedpbcConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/bipedpbcConfigVersion.cmake
  DESTINATION ${BIPEDPBC_CMAKE_DIR} COMPONENT cpp)

if(BIPEDPBC_BUILD_PYTHON)
  add_subdirectory(python/bindings)
endif()
if(BIPEDPBC_BUILD_FMU)
  add_subdirectory(fmu)
endif()
if(BIPEDPBC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
if(BIPEDPBC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
