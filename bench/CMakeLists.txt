find_package(benchmark REQUIRED)

# Single kernels under Google Benchmark, for tuning.
add_executable(camdepth_bench bench_main.cpp layer_bench.cpp)
target_link_libraries(camdepth_bench PRIVATE camdepth_engine benchmark::benchmark)

# Whole networks and per-layer tables for docs/PERFORMANCE.md.
add_executable(camdepth_profile profile.cpp)
target_link_libraries(camdepth_profile PRIVATE camdepth_engine)
target_compile_definitions(camdepth_profile PRIVATE CAMDEPTH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
