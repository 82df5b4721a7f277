#pragma once
// The block the neighbour-maintenance benches (bench_verlet, bench_flow_pairs) start from: a
// side^3 simple-cubic lattice of spacing p, x fastest, and their wall-clock timer.
#include <chrono>
#include <vector>

namespace lpbf::bench {

struct LatticeBlock {
  std::vector<double> x, y, z;
};

inline LatticeBlock lattice_block(int side, double spacing_m) {
  LatticeBlock b;
  for (int k = 0; k < side; ++k)
    for (int j = 0; j < side; ++j)
      for (int i = 0; i < side; ++i) {
        b.x.push_back(i * spacing_m);
        b.y.push_back(j * spacing_m);
        b.z.push_back(k * spacing_m);
      }
  return b;
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace lpbf::bench
