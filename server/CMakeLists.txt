# camdepthd: the HTTP daemon.
add_executable(camdepthd main.cpp config.cpp connections.cpp heap.cpp http.cpp http_socket.cpp
               metrics.cpp predict_request.cpp scheduler.cpp service.cpp systemd.cpp)
target_link_libraries(camdepthd PRIVATE camdepth_engine camdepth_io camdepth_proto
                      camdepth_httplib OpenSSL::SSL OpenSSL::Crypto)
set_target_properties(camdepthd PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
install(TARGETS camdepthd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
