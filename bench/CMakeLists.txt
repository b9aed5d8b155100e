# C++ micro-benchmarks of the model (no external benchmark library). Built when the top-level
# option BIPEDPBC_BUILD_BENCHMARKS is ON; run build/<dir>/bench/bench_model [--json PATH].
add_executable(bench_model bench_model.cpp)
target_link_libraries(bench_model PRIVATE bipedpbc::bipedpbc)
target_compile_options(bench_model PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)
# Recorded in the output so a number always says how it was built.
target_compile_definitions(bench_model PRIVATE
  BIPEDPBC_BENCH_BUILD_TYPE="$<CONFIG>"
  BIPEDPBC_BENCH_CXX="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
