find_package(GTest REQUIRED)
include(GoogleTest)

add_library(camdepth_testutil STATIC testutil.cpp)
target_link_libraries(camdepth_testutil PUBLIC camdepth_engine GTest::gtest)

# PoCL compiles each kernel once more for every work-group size it is launched with (the engine
# launches one row per work-group on the CPU), so the random odd shapes of the kernel tests cost
# a compile each: Conv2d.WinogradMatchesReference took 75 s from a cold PoCL cache and 6 s
# without that specialisation. The tests of kernels and networks against their references run
# PoCL's generic work-group code, which computes the same thing; the tests of the shipped model,
# the pretrained checks, the libtorch parity and the daemon run the specialised code users get.
set(CAMDEPTH_GENERIC_WORK_GROUPS POCL_WORK_GROUP_SPECIALIZATION=0)
foreach(t ops camconv network model_file architecture geometry device pretrained)
  add_executable(test_${t} test_${t}.cpp)
  target_link_libraries(test_${t} PRIVATE camdepth_testutil GTest::gtest_main)
  target_compile_definitions(test_${t} PRIVATE CAMDEPTH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  if(t STREQUAL "pretrained")
    gtest_discover_tests(test_${t} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
  else()
    gtest_discover_tests(test_${t} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900
                         ENVIRONMENT ${CAMDEPTH_GENERIC_WORK_GROUPS})
  endif()
endforeach()
target_link_libraries(test_pretrained PRIVATE opencv_imgcodecs)

add_executable(test_data test_data.cpp)
target_link_libraries(test_data PRIVATE camdepth_data camdepth_eval GTest::gtest_main)
gtest_discover_tests(test_data DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

# libzip directly too: the test writes a furniture library of its own.
add_executable(test_render test_render.cpp)
target_link_libraries(test_render PRIVATE camdepth_data PkgConfig::LIBZIP GTest::gtest_main)
gtest_discover_tests(test_render DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

if(TARGET camdepth_train)
  add_executable(test_train test_train.cpp)
  target_link_libraries(test_train PRIVATE camdepth_testutil camdepth_train GTest::gtest_main)
  target_compile_definitions(test_train PRIVATE CAMDEPTH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(test_train DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 900
                       ENVIRONMENT ${CAMDEPTH_OPENMP_PASSIVE})
  add_test(NAME cli_train
           COMMAND ${CMAKE_COMMAND} -DCAMDEPTH=$<TARGET_FILE:camdepth> -DTRAIN=$<TARGET_FILE:camdepth-train>
                   -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/cli_train
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/train_cli_test.cmake)
  set_tests_properties(cli_train PROPERTIES TIMEOUT 900 ENVIRONMENT ${CAMDEPTH_OPENMP_PASSIVE})
endif()
# The experiment scripts are shell around camdepth-train and camdepth (TrainRun.* and cli_train
# run those); in a sanitizer build they would add five minutes to the CI.
if(TARGET camdepth_train AND NOT CAMDEPTH_SANITIZE)
  add_test(NAME experiments_tiny
           COMMAND ${CMAKE_COMMAND} -DBIN_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/experiments
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/experiments_test.cmake)
  set_tests_properties(experiments_tiny PROPERTIES TIMEOUT 1200
                       ENVIRONMENT "${CAMDEPTH_GENERIC_WORK_GROUPS};${CAMDEPTH_OPENMP_PASSIVE}")
endif()

# The command-line module, and the four programs' command lines as a new user tries them.
add_executable(test_cli test_cli.cpp)
target_link_libraries(test_cli PRIVATE camdepth_cli GTest::gtest_main)
gtest_discover_tests(test_cli DISCOVERY_TIMEOUT 60)
set(train_program "")
if(TARGET camdepth-train)
  set(train_program -DTRAIN=$<TARGET_FILE:camdepth-train>)
endif()
add_test(NAME command_lines
         COMMAND ${CMAKE_COMMAND} -DCAMDEPTH=$<TARGET_FILE:camdepth>
                 -DCLIENT=$<TARGET_FILE:camdepth-client> -DDAEMON=$<TARGET_FILE:camdepthd>
                 ${train_program} -DMANUALS=${CMAKE_BINARY_DIR}/manuals -DVERSION=${PROJECT_VERSION}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/command_lines_test.cmake)
set_tests_properties(command_lines PROPERTIES TIMEOUT 300)

# The command itself, as a user runs it.
add_test(NAME cli_predict
         COMMAND ${CMAKE_COMMAND} -DCAMDEPTH=$<TARGET_FILE:camdepth>
                 -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/cli
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.cmake)
set_tests_properties(cli_predict PROPERTIES TIMEOUT 600)

add_test(NAME shipped_model
         COMMAND ${CMAKE_COMMAND} -DCAMDEPTH=$<TARGET_FILE:camdepth>
                 -DSHIPPED_MODEL=${CAMDEPTH_SHIPPED_MODEL} -DSHIPPED_MODEL_ID=${CAMDEPTH_SHIPPED_MODEL_ID}
                 -DSHIPPED_ARCH=${CAMDEPTH_SHIPPED_ARCH}
                 -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/shipped
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/shipped_model_test.cmake)
set_tests_properties(shipped_model PROPERTIES TIMEOUT 600)

# The daemon, its client library and its command, started for real on free ports. They share
# one kernel cache, so that only the first builds the OpenCL programs.
add_executable(test_server test_server.cpp)
target_link_libraries(test_server PRIVATE camdepth_client camdepth_engine camdepth_io
                      camdepth_httplib GTest::gtest_main)
target_compile_definitions(test_server PRIVATE CAMDEPTH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           CAMDEPTH_SHIPPED_MODEL="${CAMDEPTH_SHIPPED_MODEL}"
                           CAMDEPTH_SHIPPED_MODEL_ID="${CAMDEPTH_SHIPPED_MODEL_ID}"
                           CAMDEPTHD="$<TARGET_FILE:camdepthd>"
                           CAMDEPTH_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/server"
                           CAMDEPTH_KERNEL_CACHE="${CMAKE_CURRENT_BINARY_DIR}/kernel-cache")
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/server)
gtest_discover_tests(test_server DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)

add_executable(test_scheduler test_scheduler.cpp ${CMAKE_SOURCE_DIR}/server/scheduler.cpp)
target_link_libraries(test_scheduler PRIVATE camdepth_engine GTest::gtest_main)
target_compile_definitions(test_scheduler PRIVATE CAMDEPTH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           CAMDEPTH_SHIPPED_MODEL="${CAMDEPTH_SHIPPED_MODEL}"
                           CAMDEPTH_KERNEL_CACHE="${CMAKE_CURRENT_BINARY_DIR}/kernel-cache")
gtest_discover_tests(test_scheduler DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

add_executable(test_config test_config.cpp ${CMAKE_SOURCE_DIR}/server/config.cpp)
target_link_libraries(test_config PRIVATE camdepth_http camdepth_engine GTest::gtest_main)
gtest_discover_tests(test_config DISCOVERY_TIMEOUT 60)

add_executable(test_faults test_faults.cpp)
target_link_libraries(test_faults PRIVATE camdepth_engine GTest::gtest_main)
gtest_discover_tests(test_faults DISCOVERY_TIMEOUT 60)

add_executable(test_connections test_connections.cpp)
target_link_libraries(test_connections PRIVATE camdepth_http GTest::gtest_main)
gtest_discover_tests(test_connections DISCOVERY_TIMEOUT 60)

add_executable(test_http test_http.cpp)
target_link_libraries(test_http PRIVATE camdepth_http GTest::gtest_main)
gtest_discover_tests(test_http DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

add_executable(test_camera_info test_camera_info.cpp)
target_link_libraries(test_camera_info PRIVATE camdepth_camera_info GTest::gtest_main)
target_compile_definitions(test_camera_info PRIVATE CAMDEPTH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(test_camera_info DISCOVERY_TIMEOUT 60)

add_executable(test_png test_png.cpp)
target_link_libraries(test_png PRIVATE camdepth_io GTest::gtest_main)
gtest_discover_tests(test_png DISCOVERY_TIMEOUT 60)

add_executable(test_wire test_wire.cpp)
target_link_libraries(test_wire PRIVATE camdepth_proto GTest::gtest_main)
gtest_discover_tests(test_wire DISCOVERY_TIMEOUT 60)

# A video for camdepth-client stream's test.
add_executable(make_video make_video.cpp)
target_link_libraries(make_video PRIVATE opencv_videoio opencv_imgproc)

# Debian's python3 (with python3-jsonschema and python3-yaml), not whichever is first on PATH.
find_program(CAMDEPTH_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
foreach(t daemon connections faults client_cli install scale_out open_inference viewer)
  add_test(NAME server_${t}
           COMMAND ${CAMDEPTH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/server/test_${t}.py)
  set_tests_properties(server_${t} PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE ENVIRONMENT
    "CAMDEPTHD=$<TARGET_FILE:camdepthd>;CAMDEPTH_CLIENT=$<TARGET_FILE:camdepth-client>;MAKE_VIDEO=$<TARGET_FILE:make_video>;SOURCE_DIR=${CMAKE_SOURCE_DIR};SHIPPED_MODEL=${CAMDEPTH_SHIPPED_MODEL};SHIPPED_MODEL_ID=${CAMDEPTH_SHIPPED_MODEL_ID};BUILD_DIR=${CMAKE_BINARY_DIR};WORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/server_${t};KERNEL_CACHE=${CMAKE_CURRENT_BINARY_DIR}/kernel-cache;PYTHONDONTWRITEBYTECODE=1")
endforeach()

# The Debian package: of this tree when it is a Release tree for /usr (as CI's), else of a
# Release tree of its own; the sanitizer suite leaves it out.
if(NOT CAMDEPTH_SANITIZE)
  set(packaged_tree "")
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr" AND CMAKE_BUILD_TYPE STREQUAL "Release")
    set(packaged_tree ${CMAKE_BINARY_DIR})
  endif()
  add_test(NAME deb_package COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deb_test.sh
                                    ${CMAKE_CURRENT_BINARY_DIR}/deb ${CAMDEPTH_SHIPPED_MODEL_FILE}
                                    ${packaged_tree})
  set_tests_properties(deb_package PROPERTIES TIMEOUT 1200)
endif()
