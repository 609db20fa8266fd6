cmake_minimum_required(VERSION 3.22)
project(camdepth VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(CAMDEPTH_WERROR "Treat warnings as errors" OFF)
option(CAMDEPTH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CAMDEPTH_BUILD_TESTS "Build the tests" ON)
option(CAMDEPTH_BUILD_BENCH "Build the benchmarks" ON)
option(CAMDEPTH_BUILD_TRAINING "Build camdepth-train (needs libtorch)" ON)
option(CAMDEPTH_TSAN "Build with ThreadSanitizer (the scheduler and daemon tests: tools/tsan.sh)" OFF)
option(CAMDEPTH_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; ASan and UBSan)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(CAMDEPTH_WERROR)
  add_compile_options(-Werror)
endif()
if(CAMDEPTH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CAMDEPTH_TSAN)
  if(CAMDEPTH_SANITIZE)
    message(FATAL_ERROR "CAMDEPTH_TSAN and CAMDEPTH_SANITIZE exclude each other")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(CAMDEPTH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CAMDEPTH_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Coverage for libFuzzer everywhere; the fuzz targets add its main when they link.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenCL REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nlohmann_json REQUIRED)
find_package(yaml-cpp REQUIRED)  # camdepth-client --camera-info
find_package(pugixml REQUIRED)
find_package(Threads REQUIRED)
include(GNUInstallDirs)
include(cmake/manuals.cmake)

# Kernels: every kernels/*.cl is embedded into the library at build time.
file(GLOB CAMDEPTH_KERNELS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/kernels/*.cl)
set(CAMDEPTH_KERNEL_CPP ${CMAKE_BINARY_DIR}/generated/kernel_sources.cpp)
string(REPLACE ";" "|" CAMDEPTH_KERNEL_LIST "${CAMDEPTH_KERNELS}")
add_custom_command(
  OUTPUT ${CAMDEPTH_KERNEL_CPP}
  COMMAND ${CMAKE_COMMAND} "-DKERNEL_FILES=${CAMDEPTH_KERNEL_LIST}" -DOUTPUT=${CAMDEPTH_KERNEL_CPP}
          -P ${CMAKE_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${CAMDEPTH_KERNELS} ${CMAKE_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernels"
  VERBATIM)

add_library(camdepth_engine STATIC
  engine/architecture.cpp
  engine/camera.cpp
  engine/device.cpp
  engine/device_params.cpp
  engine/engine.cpp
  engine/faults.cpp
  engine/executor.cpp
  engine/graph.cpp
  engine/model.cpp
  engine/reference_executor.cpp
  engine/reference_ops.cpp
  engine/safetensors.cpp
  engine/ops/camconv.cpp
  engine/ops/conv2d.cpp
  engine/ops/convert.cpp
  engine/ops/deconv.cpp
  engine/ops/depthwise.cpp
  engine/ops/heads.cpp
  engine/ops/pool.cpp
  engine/ops/registry.cpp
  engine/ops/resize.cpp
  engine/ops/winograd.cpp
  ${CAMDEPTH_KERNEL_CPP})
target_include_directories(camdepth_engine PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(camdepth_engine PUBLIC OpenCL::OpenCL opencv_core opencv_imgproc
                      nlohmann_json::nlohmann_json Threads::Threads)
# The C++ bindings use deprecated 1.2 entry points on purpose (PoCL and most GPUs speak 1.2).
target_compile_definitions(camdepth_engine PUBLIC CL_TARGET_OPENCL_VERSION=120)

# Image and map files: decoding inputs, encoding outputs (the commands, the daemon, the client).
find_package(ZLIB REQUIRED)
# The output table and codecs and the image-header reader: OpenCV only, without the engine, and
# position-independent, because the client's shared library links them too.
add_library(camdepth_io_codecs STATIC io/image_header.cpp io/outputs.cpp)
target_include_directories(camdepth_io_codecs PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(camdepth_io_codecs PUBLIC opencv_core PRIVATE opencv_imgcodecs opencv_imgproc)
set_target_properties(camdepth_io_codecs PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(camdepth_io STATIC io/images.cpp io/maps.cpp io/png.cpp)
target_link_libraries(camdepth_io PUBLIC camdepth_engine camdepth_io_codecs opencv_imgcodecs
                      ZLIB::ZLIB)

find_package(PkgConfig REQUIRED)
# Data: the renderer and the data set readers (OpenCV only; no libtorch).
add_library(camdepth_data STATIC
  data/augment.cpp
  data/datasets.cpp
  data/generic.cpp
  data/io.cpp
  data/synth.cpp
  data/render/bounds_tree.cpp
  data/render/catalog.cpp
  data/render/furnish.cpp
  data/render/mesh.cpp
  data/render/obj.cpp
  data/render/raytrace.cpp
  data/render/scene.cpp
  data/render/sensor.cpp
  data/render/texture.cpp
  data/render/zip.cpp)
# libzip reads Sweet Home 3D's furniture libraries (zip archives of OBJ models).
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
target_link_libraries(camdepth_data PUBLIC camdepth_engine camdepth_io PRIVATE PkgConfig::LIBZIP)

# Metrics and figures (OpenCV only): camdepth eval and depth-stats, training's validation.
add_library(camdepth_eval STATIC eval/metrics.cpp eval/plot.cpp)
target_include_directories(camdepth_eval PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(camdepth_eval PUBLIC opencv_core opencv_imgproc nlohmann_json::nlohmann_json)

# The four programs' command lines (Debian's CLI11, header-only): parsing, --help, --version,
# the man pages and the bash completions, all from one declaration per program.
find_package(CLI11 2.1 CONFIG REQUIRED)
add_library(camdepth_cli STATIC cli/command_line.cpp cli/man_page.cpp cli/bash_completion.cpp)
target_include_directories(camdepth_cli PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(camdepth_cli PRIVATE CLI11::CLI11)
target_compile_definitions(camdepth_cli PRIVATE CAMDEPTH_VERSION="${PROJECT_VERSION}")

# The offline command; it runs the shipped model unless told otherwise.
add_executable(camdepth tools/camdepth/main.cpp tools/camdepth/synth.cpp tools/camdepth/eval.cpp tools/camdepth/consistency.cpp
               tools/camdepth/compare.cpp tools/camdepth/depth_stats.cpp
               tools/camdepth/plot_training.cpp)
target_link_libraries(camdepth PRIVATE camdepth_cli camdepth_engine camdepth_data camdepth_eval
                      opencv_imgcodecs)
install(TARGETS camdepth RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The one place that names the shipped model; installs, the engine's default and tests follow it.
set(CAMDEPTH_SHIPPED_MODEL_ID camdepth-fastdepth-unet)
set(CAMDEPTH_SHIPPED_MODEL_FILE ${CAMDEPTH_SHIPPED_MODEL_ID}.safetensors)
set(CAMDEPTH_SHIPPED_MODEL ${CMAKE_SOURCE_DIR}/models/${CAMDEPTH_SHIPPED_MODEL_FILE})
set(CAMDEPTH_SHIPPED_ARCH ${CMAKE_SOURCE_DIR}/models/arch/fastdepth-unet.json)
set_source_files_properties(
  engine/model.cpp PROPERTIES COMPILE_DEFINITIONS
  "CAMDEPTH_SOURCE_MODEL=\"${CAMDEPTH_SHIPPED_MODEL}\";CAMDEPTH_SHIPPED_MODEL_FILE=\"${CAMDEPTH_SHIPPED_MODEL_FILE}\"")

# The HTTP contract's shared pieces (base64, intrinsics JSON, problem types).
add_library(camdepth_proto STATIC proto/wire.cpp)
target_include_directories(camdepth_proto PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(camdepth_proto PUBLIC nlohmann_json::nlohmann_json)
set_target_properties(camdepth_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)  # in the client

# cpp-httplib is Debian's compiled library; its flags come from pkg-config.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(OpenSSL REQUIRED)  # camdepthd's TLS (httplib is built with it)
add_library(camdepth_httplib INTERFACE)
target_link_libraries(camdepth_httplib INTERFACE PkgConfig::HTTPLIB)
if((CAMDEPTH_SANITIZE OR CAMDEPTH_TSAN) AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 under ASan reports <regex> (included by httplib.h) as maybe-uninitialized: a known
  # false positive of the standard library, not of our code.
  target_compile_options(camdepth_httplib INTERFACE -Wno-maybe-uninitialized)
endif()
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(deploy)
if(CAMDEPTH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Training (libtorch; never linked by the engine, the commands or the daemon).
if(CAMDEPTH_BUILD_TRAINING)
  find_package(Torch QUIET)
endif()
if(CAMDEPTH_BUILD_TRAINING AND Torch_FOUND)
  add_library(camdepth_train STATIC train/torch_net.cpp train/torch_ops.cpp train/losses.cpp train/trainer.cpp
              train/weight_average.cpp train/teacher.cpp
              train/skip_balance.cpp train/validation.cpp)
  target_link_libraries(camdepth_train PUBLIC camdepth_data camdepth_eval ${TORCH_LIBRARIES})
  # libtorch's headers take about 30 s to parse per file on a 2-core machine: once per build.
  target_precompile_headers(camdepth_train PRIVATE <torch/torch.h>)
  add_executable(camdepth-train train/main.cpp)
  target_link_libraries(camdepth-train PRIVATE camdepth_cli camdepth_train)
  camdepth_manuals(camdepth-train 1)  # in the build tree: camdepth-train is not installed
elseif(CAMDEPTH_BUILD_TRAINING)
  message(WARNING "libtorch not found: camdepth-train and its tests are not built")
endif()

if(CAMDEPTH_BUILD_TESTS)
  enable_testing()
  # libtorch's OpenMP threads spin while they wait for work. Two such tests side by side under
  # ctest -j2 on two cores each spun on the core the other needed: TrainRun.LossFalls... took
  # 10.7 s alone and 82.7 s beside a second copy; waiting passively, 12.3 s beside it.
  set(CAMDEPTH_OPENMP_PASSIVE OMP_WAIT_POLICY=PASSIVE)
  add_subdirectory(tests)
endif()
if(CAMDEPTH_BUILD_BENCH)
  add_subdirectory(bench)
endif()
