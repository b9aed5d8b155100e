# C++ benchmarks of the model and of the closed loop (no external benchmark library). Built when
# the top-level option BIPEDPBC_BUILD_BENCHMARKS is ON; run build/<dir>/bench/bench_model or
# bench_simulation [--json PATH].
foreach(bench bench_model bench_simulation)
  add_executable(${bench} ${bench}.cpp)
  target_link_libraries(${bench} PRIVATE bipedpbc::bipedpbc)
  target_compile_options(${bench} PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)
  # Recorded in the output so a number always says how it was built.
  target_compile_definitions(${bench} PRIVATE
    BIPEDPBC_BENCH_BUILD_TYPE="$<CONFIG>"
    BIPEDPBC_BENCH_CXX="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
    BIPEDPBC_BENCH_GAIT="${PROJECT_SOURCE_DIR}/python/bipedpbc/data/rabbit_T0.5_S0.4.json")
endforeach()
