// Verlet-list maintenance in moving geometry: a 64^3 block (262 144 particles, p = 5 um, the
// conduction's search radius 2.6 p + skin 0.3 p, a carried per-pair float cache as the moving
// conduction keeps) where a melt pool of ~9 000 particles drifts every step, each at its own
// velocity of up to 0.04 p per step (below skin / 2 = 0.15 p: ~1 m/s at 0.15 us steps), and
// 20 spatter droplets fly at 0.4 p per step over the surface, so the list is updated every step
// (as on the p = 5 um full-physics track, where a droplet triggers nearly every step).
//   reference : VerletList::Research::past_half_skin, the list kept on per-particle reference
//               positions (only the droplets and the drifters past skin / 2 of their own
//               reference are searched again)
//   moved     : VerletList::Research::moved, the previous partial rebuild (every particle whose
//               position changed at all is searched again), the baseline
// Both lists follow the same cloud in the same loop, each update timed on its own, so the ratio
// survives machine noise; the full build is timed once in the same run as a third reference.
// particle_updates_per_s = particles / (seconds per list update).
// Arguments: `bench_verlet [THREADS [STEPS [LISTS]]]` (default 2 threads, 40 steps, LISTS both;
// `reference` or `moved` updates that list only, for a profile). Last line: JSON.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/lattice_block.hpp"
#include "solver/neighbors/cell_list.hpp"

using namespace lpbf;
using clk = std::chrono::steady_clock;

namespace {
constexpr double kP = 5e-6;
using bench::seconds_since;
}  // namespace

int main(int argc, char** argv) {
  const int threads = argc > 1 ? std::atoi(argv[1]) : 2;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 40;
  const std::string lists = argc > 3 ? argv[3] : "both";
  omp_set_num_threads(threads);
  const int side = 64;
  auto [x, y, z] = bench::lattice_block(side, kP);
  const std::size_t n = x.size();
  const neighbors::Positions pos{x.data(), y.data(), z.data(), n};
  const neighbors::Box box = neighbors::bounding_box(pos, 8 * kP);
  const double radius = 2.6 * kP, skin = 0.3 * kP;
  // The pool: a half-ellipsoid under the top surface (semi-axes 30 p, 15 p, 10 p: ~9 400
  // particles); the droplets start 2 p over the surface.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> vx(n, 0.0), vy(n, 0.0), vz(n, 0.0);
  std::size_t pool = 0;
  const double cx = 32 * kP, cy = 32 * kP, top = (side - 1) * kP;
  for (std::size_t i = 0; i < n; ++i) {
    const double ex = (x[i] - cx) / (30 * kP), ey = (y[i] - cy) / (15 * kP), ez = (z[i] - top) / (10 * kP);
    if (ex * ex + ey * ey + ez * ez < 1.0) {
      vx[i] = 0.023 * kP * u(rng);
      vy[i] = 0.023 * kP * u(rng);
      vz[i] = 0.023 * kP * u(rng);
      ++pool;
    }
  }
  for (int d = 0; d < 20; ++d) {
    x.push_back(cx + 2 * kP * u(rng));
    y.push_back(cy + 2 * kP * u(rng));
    z.push_back(top + 2 * kP);
    const double a = 0.3 * M_PI * d;
    vx.push_back(0.4 * kP * std::cos(a));
    vy.push_back(0.4 * kP * std::sin(a));
    vz.push_back(0.05 * kP);
  }
  const std::size_t N = x.size();
  const neighbors::Positions all{x.data(), y.data(), z.data(), N};

  using neighbors::VerletList;
  VerletList ref(radius, skin, VerletList::Research::past_half_skin), moved(radius, skin, VerletList::Research::moved);
  std::vector<float> cache_ref, cache_moved;
  ref.carry(&cache_ref);
  moved.carry(&cache_moved);
  const auto tf = clk::now();
  ref.update(all, box);
  const double full_s = seconds_since(tf);
  moved.update(all, box);
  const std::size_t searched_ref0 = ref.rows_searched(), searched_moved0 = moved.rows_searched();
  double ref_s = 0.0, moved_s = 0.0;
  std::size_t ref_rebuilds = 0, moved_rebuilds = 0;
  for (int s = 0; s < steps; ++s) {
    for (std::size_t i = 0; i < N; ++i) {
      x[i] += vx[i];
      y[i] += vy[i];
      z[i] += vz[i];
    }
    // Alternate which list goes first, so neither always finds the caches warm.
    for (int k = 0; k < 2; ++k) {
      VerletList& list = (k + s) % 2 ? moved : ref;
      if (lists != "both" && lists != (&list == &ref ? "reference" : "moved")) continue;
      const auto t0 = clk::now();
      const bool rebuilt = list.update(all, box);
      const double dt = seconds_since(t0);
      (&list == &ref ? ref_s : moved_s) += dt;
      (&list == &ref ? ref_rebuilds : moved_rebuilds) += rebuilt;
    }
  }
  ref_s /= steps;
  moved_s /= steps;
  const double ref_rows = double(ref.rows_searched() - searched_ref0) / steps;
  const double moved_rows = double(moved.rows_searched() - searched_moved0) / steps;
  const nlohmann::json r = {{"threads", threads},
                            {"particles", N},
                            {"pool_particles", pool},
                            {"steps", steps},
                            {"pairs", ref.pairs().nnz()},
                            {"full_build_ms", 1e3 * full_s},
                            {"reference_ms_per_update", 1e3 * ref_s},
                            {"moved_ms_per_update", 1e3 * moved_s},
                            {"reference_rebuilds", ref_rebuilds},
                            {"moved_rebuilds", moved_rebuilds},
                            {"reference_partial_rebuilds", ref.partial_rebuilds()},
                            {"moved_partial_rebuilds", moved.partial_rebuilds()},
                            {"reference_rows_searched_per_update", ref_rows},
                            {"moved_rows_searched_per_update", moved_rows},
                            {"reference_particle_updates_per_s", double(N) / ref_s},
                            {"moved_particle_updates_per_s", double(N) / moved_s},
                            {"speedup_reference_vs_moved", moved_s / ref_s}};
  std::fprintf(stderr,
               "Verlet maintenance, %d thread(s), %zu particles (%zu pool + 20 droplets), %zu pairs: full build %.1f ms; "
               "per update: reference %.2f ms (%.0f rows searched, %.1f M particle-updates/s), moved %.2f ms (%.0f rows, "
               "%.1f M particle-updates/s): %.2fx\n",
               threads, N, pool, ref.pairs().nnz(), 1e3 * full_s, 1e3 * ref_s, ref_rows, 1e-6 * double(N) / ref_s,
               1e3 * moved_s, moved_rows, 1e-6 * double(N) / moved_s, moved_s / ref_s);
  std::printf("%s\n", r.dump().c_str());
  return 0;
}
