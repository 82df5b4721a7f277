#pragma once
// One exception type for every user-facing error: the message already says what was wrong
// and where (file:line, key, row); the CLI prints it and exits non-zero.
#include <stdexcept>
#include <string>

namespace lpbf {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace lpbf
