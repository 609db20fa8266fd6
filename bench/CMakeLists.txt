find_package(benchmark REQUIRED)

# Single kernels under Google Benchmark, for tuning.
add_executable(camdepth_bench bench_main.cpp layer_bench.cpp)
target_link_libraries(camdepth_bench PRIVATE camdepth_engine benchmark::benchmark)

# Whole networks and per-layer tables for docs/PERFORMANCE.md.
add_executable(camdepth_profile profile.cpp)
target_link_libraries(camdepth_profile PRIVATE camdepth_engine)
target_compile_definitions(camdepth_profile PRIVATE CAMDEPTH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The service around the engine: in-process against POST /v1/predict.
add_executable(camdepth_service_latency service_latency.cpp)
target_link_libraries(camdepth_service_latency PRIVATE camdepth_engine camdepth_io camdepth_client)
