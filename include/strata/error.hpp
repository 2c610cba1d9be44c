// strata — the one error type users see.
#pragma once

#include <stdexcept>
#include <string>

namespace strata {

// Every failure strata reports: bad input (with file and place), OpenCL errors (with the call
// and the error's name), build failures (with options and build log). The message is one line
// a user can act on, except build logs, which follow the first line.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace strata
