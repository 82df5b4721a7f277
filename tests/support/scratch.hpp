#pragma once
// Scratch paths for tests. ctest runs tests in parallel, one process per test, so a fixed
// name under /tmp is a race between tests; the pid makes every path private to one test.
#include <unistd.h>

#include <filesystem>
#include <string>

namespace lpbf::test {

inline std::filesystem::path scratch_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("lpbf_test_" + std::to_string(::getpid()) + "_" + name);
}

}  // namespace lpbf::test
