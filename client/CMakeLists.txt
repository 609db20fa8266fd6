# The client library (a shared library with no engine inside: OpenCV core and imgcodecs,
# cpp-httplib) and the camdepth-client command. Installed as a CMake package:
# find_package(camdepth) + target_link_libraries(app PRIVATE camdepth::client).
# It exports camdepth::Client's API alone: its own code is compiled with hidden visibility
# (client.h marks the API), and the static libraries it links (the output codecs, the wire
# format) stay inside (--exclude-libs), so a program using it sees nothing of the engine's.
add_library(camdepth_client SHARED client.cpp)
set_target_properties(camdepth_client PROPERTIES
  OUTPUT_NAME camdepth-client VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME client CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_options(camdepth_client PRIVATE -Wl,--exclude-libs,ALL)
target_include_directories(camdepth_client PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(camdepth_client PUBLIC opencv_core
                      PRIVATE $<BUILD_INTERFACE:camdepth_io_codecs>
                      $<BUILD_INTERFACE:camdepth_proto> opencv_imgcodecs opencv_imgproc
                      nlohmann_json::nlohmann_json camdepth_httplib)
add_library(camdepth::client ALIAS camdepth_client)

# The calibration-file reader, apart so that its test and fuzzer link it without the command.
add_library(camdepth_camera_info STATIC camera_info.cpp)
target_include_directories(camdepth_camera_info PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(camdepth_camera_info PUBLIC camdepth_client camdepth_io_codecs
                      PRIVATE yaml-cpp pugixml::pugixml nlohmann_json::nlohmann_json)

# The command (not the library) reads cameras and videos: OpenCV's videoio is its own.
add_executable(camdepth-client main.cpp command.cpp stream.cpp)
target_link_libraries(camdepth-client PRIVATE camdepth_cli camdepth_camera_info camdepth_client
                      opencv_videoio opencv_imgcodecs)
set_target_properties(camdepth-client PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

install(TARGETS camdepth_client EXPORT camdepthTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES client.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/camdepth)
install(TARGETS camdepth-client RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(CAMDEPTH_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/camdepth)
install(EXPORT camdepthTargets NAMESPACE camdepth:: DESTINATION ${CAMDEPTH_CMAKE_DIR})
include(CMakePackageConfigHelpers)
configure_package_config_file(camdepthConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/camdepthConfig.cmake INSTALL_DESTINATION ${CAMDEPTH_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/camdepthConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/camdepthConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/camdepthConfigVersion.cmake
        DESTINATION ${CAMDEPTH_CMAKE_DIR})
install(FILES example/example.cpp example/CMakeLists.txt
        DESTINATION ${CMAKE_INSTALL_DOCDIR}/client-example)
