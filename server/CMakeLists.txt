# camdepthd: the HTTP daemon.
# The HTTP layer (httplib behind one route table, connections, limits, TLS): also linked by
# test_http, test_connections and the fuzzers, so that it is compiled once.
add_library(camdepth_http STATIC http.cpp http_socket.cpp connections.cpp)
target_include_directories(camdepth_http PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(camdepth_http PUBLIC camdepth_proto camdepth_httplib OpenSSL::SSL
                      OpenSSL::Crypto Threads::Threads)

# The web page of GET /, carried by the binary: a robot may have no network to fetch it from.
set(CAMDEPTH_VIEWER_CPP ${CMAKE_BINARY_DIR}/generated/viewer_page.cpp)
add_custom_command(
  OUTPUT ${CAMDEPTH_VIEWER_CPP}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${CMAKE_SOURCE_DIR}/web/viewer.html -DOUTPUT=${CAMDEPTH_VIEWER_CPP}
          -DHEADER=server/viewer.h -DNAMESPACE=camdepth::server -DFUNCTION=viewer_page
          -P ${CMAKE_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${CMAKE_SOURCE_DIR}/web/viewer.html ${CMAKE_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding the web viewer"
  VERBATIM)

add_executable(camdepthd main.cpp config.cpp heap.cpp infer_request.cpp metrics.cpp open_inference.cpp predict_request.cpp
               scheduler.cpp service.cpp systemd.cpp ${CAMDEPTH_VIEWER_CPP})
target_link_libraries(camdepthd PRIVATE camdepth_cli camdepth_http camdepth_engine camdepth_io)
set_target_properties(camdepthd PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
install(TARGETS camdepthd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
