#pragma once
// One exception type for every user-facing failure of the engine: callers (the CLI, the
// future daemon) map it to an exit code or an HTTP status by its kind.
#include <stdexcept>
#include <string>

namespace camdepth {

enum class ErrorKind {
  kInvalidArgument,  // bad image, bad intrinsics, bad options
  kInvalidModel,     // model file or architecture rejected
  kDevice,           // no OpenCL device, kernel build or enqueue failure
  kIo,               // file could not be read or written
};

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const { return kind_; }

 private:
  ErrorKind kind_;
};

[[noreturn]] inline void fail(ErrorKind kind, const std::string& message) {
  throw Error(kind, message);
}

}  // namespace camdepth
