find_package(benchmark REQUIRED)

# Single kernels under Google Benchmark, for tuning.
add_executable(camdepth_bench bench_main.cpp layer_bench.cpp)
target_link_libraries(camdepth_bench PRIVATE camdepth_engine benchmark::benchmark)

# The renderer: images per second, procedural and furnished rooms, reading models.
add_executable(camdepth_render_bench render_bench.cpp)
target_link_libraries(camdepth_render_bench PRIVATE camdepth_data benchmark::benchmark)

# Whole networks and per-layer tables for docs/PERFORMANCE.md, side by side with libtorch.
if(TARGET camdepth_train)
  add_executable(camdepth_profile profile.cpp network_profile.cpp layer_profile.cpp
                 torch_runner.cpp fma_peak.cpp process_memory.cpp)
  target_link_libraries(camdepth_profile PRIVATE camdepth_engine camdepth_train)
  target_compile_definitions(camdepth_profile PRIVATE CAMDEPTH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  # One training step of camdepth-train, without the data pipeline.
  add_executable(camdepth_train_bench train_step_bench.cpp network_profile.cpp)
  target_link_libraries(camdepth_train_bench PRIVATE camdepth_train benchmark::benchmark_main)
  target_compile_definitions(camdepth_train_bench PRIVATE
                             CAMDEPTH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  if(CAMDEPTH_BUILD_TESTS)
    # The comparison itself: it fails when libtorch and the engine disagree on the output.
    add_test(NAME profile_compare COMMAND camdepth_profile --compare --quick --repeats 1)
    set_tests_properties(profile_compare PROPERTIES TIMEOUT 600 ENVIRONMENT
                         "CAMDEPTH_CACHE_DIR=${CMAKE_BINARY_DIR}/tests/kernel-cache;${CAMDEPTH_OPENMP_PASSIVE}")
  endif()
endif()

# The service around the engine: in-process against POST /v1/predict.
add_executable(camdepth_service_latency service_latency.cpp ../server/heap.cpp)
target_link_libraries(camdepth_service_latency PRIVATE camdepth_engine camdepth_io camdepth_client)
