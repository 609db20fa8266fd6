# Builds the example against an installed camdepth:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<camdepth's install prefix> && cmake --build build
cmake_minimum_required(VERSION 3.22)
project(camdepth_client_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(camdepth REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
add_executable(camdepth-client-example example.cpp)
target_link_libraries(camdepth-client-example PRIVATE camdepth::client opencv_imgcodecs
                      opencv_imgproc)
