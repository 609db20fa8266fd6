#pragma once
// OpenCL sources of kernels/*.cl, embedded at build time (see cmake/embed_kernels.cmake).
#include <map>
#include <string>

namespace camdepth {
// Family name (file name without .cl) -> source text. "common" is prepended to every family.
const std::map<std::string, std::string>& kernel_sources();
}  // namespace camdepth
