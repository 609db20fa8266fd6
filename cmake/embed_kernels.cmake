# Writes every OpenCL source given in KERNEL_FILES into one C++ file as string literals,
# so the binaries carry their kernels and never look for .cl files at run time.
set(body "// Generated from kernels/*.cl by cmake/embed_kernels.cmake. Do not edit.\n#include \"engine/kernel_sources.h\"\n\nnamespace camdepth {\n\nconst std::map<std::string, std::string>& kernel_sources() {\n  static const std::map<std::string, std::string> sources = {\n")
string(REPLACE "|" ";" KERNEL_FILES "${KERNEL_FILES}")
foreach(path IN LISTS KERNEL_FILES)
  get_filename_component(name "${path}" NAME_WE)
  file(READ "${path}" text)
  string(APPEND body "      {\"${name}\", R\"CLSRC(${text})CLSRC\"},\n")
endforeach()
string(APPEND body "  };\n  return sources;\n}\n\n}  // namespace camdepth\n")
file(WRITE "${OUTPUT}.tmp" "${body}")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different "${OUTPUT}.tmp" "${OUTPUT}")
