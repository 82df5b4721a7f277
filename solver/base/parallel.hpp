#pragma once
// Parallel-loop conventions of the solver.
//  - Below kParallelMin items a loop runs on one thread: a parallel region costs more than it
//    saves on small bodies (tests, small grains), and on a shared machine idle threads spin.
//  - Sums that end up in results (energies) use ordered_sum: a fixed static partition whose
//    per-thread partials are added in thread order, so a run is bit-identical for a given thread
//    count (an OpenMP reduction combines partials in whatever order threads finish).
#include <omp.h>

#include <array>
#include <cstddef>
#include <stdexcept>

namespace lpbf {

inline constexpr std::size_t kParallelMin = 16384;
inline constexpr int kMaxThreads = 256;

// Per-thread accumulators: slot t belongs to thread t of the enclosing parallel region.
template <class T>
struct ThreadSlots {
  std::array<T, kMaxThreads> slot{};
  int used = 1;
  T& mine() {
    const int t = omp_get_thread_num();
    if (t >= kMaxThreads) throw std::runtime_error("more OpenMP threads than lpbf::kMaxThreads");
    return slot[static_cast<std::size_t>(t)];
  }
  void note_team() {
#pragma omp single nowait
    used = omp_get_num_threads();
  }
};

// sum of f(i) for i in [0, n), bit-identical for a given thread count.
template <class F>
double ordered_sum(std::size_t n, F&& f) {
  ThreadSlots<double> acc;
#pragma omp parallel if (n >= kParallelMin)
  {
    acc.note_team();
    double s = 0.0;
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) s += f(i);
    acc.mine() = s;
  }
  double total = 0.0;
  for (int t = 0; t < acc.used; ++t) total += acc.slot[static_cast<std::size_t>(t)];
  return total;
}

}  // namespace lpbf
