#pragma once
// The web page of GET / (web/viewer.html, embedded at build time by cmake/embed_text.cmake).
#include <string>

namespace camdepth::server {

const std::string& viewer_page();

}  // namespace camdepth::server
