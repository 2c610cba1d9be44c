// strata — the one error type users see.
#pragma once

#include <stdexcept>
#include <string>

namespace strata {

// What kind of failure an Error reports, so that host code can react without parsing messages.
enum class ErrorKind {
  BadInput,        // a file, scene, option or argument the caller gave is invalid; fix the input
  Device,          // an OpenCL call or the kernel build failed (no platform, driver error, build log)
  OutOfResources,  // the device or host ran out of memory or resources (CL_OUT_OF_RESOURCES, a buffer
                   // allocation, a size beyond the device's limits); a smaller frame or budget may work
  Internal,        // a broken invariant inside strata: a bug to report
};

// The kind's name: "bad input", "device", "out of resources", "internal".
inline const char* to_string(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::BadInput: return "bad input";
    case ErrorKind::Device: return "device";
    case ErrorKind::OutOfResources: return "out of resources";
    case ErrorKind::Internal: return "internal";
  }
  return "internal";
}

// Every failure strata reports: bad input (with file and place), OpenCL errors (with the call
// and the error's name), build failures (with options and build log). The message is one line
// a user can act on, except build logs, which follow the first line.
//
// A Context or Renderer that threw stays usable: the next call starts from a clean frame (device
// buffers that failed to grow are released, pending profiling events dropped).
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message, ErrorKind kind = ErrorKind::BadInput)
      : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const noexcept { return kind_; }

 private:
  ErrorKind kind_;
};

}  // namespace strata
