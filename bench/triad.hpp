#pragma once
// The in-run memory-bandwidth baseline the whole-step benchmarks report their throughput
// against: a STREAM triad a = b + s c over 3 x 2^24 doubles (384 MB, far beyond the caches),
// best of 10, on `threads` OpenMP threads. Measured in the same run as the kernel, so the ratio
// survives a shared machine's drift.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

namespace lpbf::bench {

inline double triad_bytes_per_s(int threads) {
  using clk = std::chrono::steady_clock;
  omp_set_num_threads(threads);
  const std::size_t n = std::size_t(1) << 24;
  std::vector<double> a(n), b(n), c(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) a[i] = 0.0, b[i] = 1.0, c[i] = 2.0;
  double best = 1e30;
  for (int rep = 0; rep < 10; ++rep) {
    const auto t0 = clk::now();
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) a[i] = b[i] + 0.5 * c[i];
    best = std::min(best, std::chrono::duration<double>(clk::now() - t0).count());
  }
  if (a[n / 2] != 2.0) std::fprintf(stderr, "triad check failed\n");
  return 3.0 * sizeof(double) * double(n) / best;
}

}  // namespace lpbf::bench
