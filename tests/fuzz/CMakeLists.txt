# libFuzzer targets (clang, ASan + UBSan; -DCAMDEPTH_FUZZ=ON): tools/fuzz.sh builds them in
# their own tree and runs each for a bounded time from its seed corpus.
add_library(camdepth_fuzz_inputs STATIC
  ${CMAKE_SOURCE_DIR}/server/config.cpp
  ${CMAKE_SOURCE_DIR}/server/infer_request.cpp
  ${CMAKE_SOURCE_DIR}/server/predict_request.cpp)
target_link_libraries(camdepth_fuzz_inputs PUBLIC camdepth_http camdepth_io camdepth_camera_info)

set(CAMDEPTH_FUZZERS fuzz_architecture fuzz_camera_info fuzz_config fuzz_http_request
                     fuzz_image_decode fuzz_infer_request fuzz_predict_json fuzz_safetensors)
foreach(fuzzer ${CAMDEPTH_FUZZERS})
  add_executable(${fuzzer} ${fuzzer}.cpp)
  target_link_libraries(${fuzzer} PRIVATE camdepth_fuzz_inputs)
  target_link_options(${fuzzer} PRIVATE -fsanitize=fuzzer)
endforeach()

add_executable(make_seeds make_seeds.cpp)
target_link_libraries(make_seeds PRIVATE camdepth_fuzz_inputs)
add_custom_target(fuzzers DEPENDS ${CAMDEPTH_FUZZERS} make_seeds)
