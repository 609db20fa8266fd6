find_package(benchmark REQUIRED)
add_executable(camdepth_bench bench_main.cpp layer_bench.cpp network_bench.cpp)
target_link_libraries(camdepth_bench PRIVATE camdepth_engine benchmark::benchmark)
target_compile_definitions(camdepth_bench PRIVATE CAMDEPTH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
