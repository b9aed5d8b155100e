# Firmware for an ARM MPS2 AN500 board (Cortex-M7, double-precision FPU), as QEMU emulates it:
#   cmake -S examples/embedded -B build/arm -DCMAKE_TOOLCHAIN_FILE=examples/embedded/arm-none-eabi.cmake
#   cmake --build build/arm
#   qemu-system-arm -M mps2-an500 -nographic -semihosting -kernel build/arm/walker_loop.elf
# walker_loop: the 1 kHz control loop. replay: the test firmware (torques at recorded states,
# states.h from the host test, -DBIPEDPBC_STATES_DIR=...). Both link only bipedpbc::control.
cmake_minimum_required(VERSION 3.18)
project(bipedpbc_firmware C CXX)

set(BIPEDPBC_CONTROL_ONLY ON CACHE BOOL "" FORCE)
set(BIPEDPBC_BUILD_TESTS OFF CACHE BOOL "" FORCE)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../.. bipedpbc)
target_compile_options(bipedpbc_control PRIVATE -O2)

set(_link -T${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)
function(firmware name)
  add_executable(${name} ${ARGN} startup.c)
  set_target_properties(${name} PROPERTIES SUFFIX ".elf" C_STANDARD 11 LINKER_LANGUAGE CXX)
  target_compile_options(${name} PRIVATE -O2 -Wall -Wextra)
  target_link_libraries(${name} PRIVATE bipedpbc::control m)
  target_link_options(${name} PRIVATE ${_link} -Wl,-Map=${name}.map)
  set_property(TARGET ${name} APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)
endfunction()

firmware(walker_loop walker_loop.c board_qemu.c)
if(BIPEDPBC_STATES_DIR)
  firmware(replay replay.c)
  target_include_directories(replay PRIVATE ${BIPEDPBC_STATES_DIR})
endif()
