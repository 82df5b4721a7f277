#pragma once
// Below this many items a loop runs on one thread: a parallel region costs more than it saves
// on small bodies (tests, small grains), and on a shared machine idle OpenMP threads spin.
#include <cstddef>

namespace lpbf {
inline constexpr std::size_t kParallelMin = 16384;
}  // namespace lpbf
