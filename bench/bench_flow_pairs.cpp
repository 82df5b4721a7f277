// melt_flow's region maintenance (solver/sph/flow_pairs.hpp) on a scene like the p = 5 um
// track's pool: a 64^3 bed (262 144 particles, p = 5 um, the flow's pair radius 2.6 p + skin
// 0.3 p) with a melt pool of ~9 400 fluid particles under the top surface, each drifting at its own
// velocity of up to 0.04 p per step, 20 droplets flying at 0.4 p per step over the surface, and
// every step 30 solids at the pool's edge melting and 30 fluid particles freezing, so the region
// changes every step (as during a laser exposure).
//   incremental : sph::RegionUpdates (numerics.flow_region_updates = "incremental")
//   rebuild     : sph::RegionRebuild, the region from scratch (the baseline)
// Both follow the same cloud in the same loop, each update timed on its own (order alternating),
// and their rows and pair counts are compared every step.
// particle_updates_per_s = particles / (seconds per region update).
// Arguments: `bench_flow_pairs [THREADS [STEPS]]` (default 2 threads, 40 steps). Last line: JSON.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/lattice_block.hpp"
#include "solver/core/particles.hpp"
#include "solver/sph/flow_pairs.hpp"

using namespace lpbf;
using clk = std::chrono::steady_clock;

namespace {
constexpr double kP = 5e-6;
using bench::seconds_since;
}  // namespace

int main(int argc, char** argv) {
  const int threads = argc > 1 ? std::atoi(argv[1]) : 2;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 40;
  omp_set_num_threads(threads);
  const int side = 64;
  auto [x, y, z] = bench::lattice_block(side, kP);
  std::vector<std::int32_t> grain(x.size(), core::kPlateGrain);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double cx = 32 * kP, cy = 32 * kP, top = (side - 1) * kP;
  const auto ellipsoid = [&](std::size_t i) {
    const double ex = (x[i] - cx) / (30 * kP), ey = (y[i] - cy) / (15 * kP), ez = (z[i] - top) / (10 * kP);
    return ex * ex + ey * ey + ez * ez;
  };
  std::vector<double> vx(x.size(), 0.0), vy(x.size(), 0.0), vz(x.size(), 0.0);
  std::vector<std::uint32_t> edge;   // solids just outside the pool: they melt, in random order
  std::size_t pool = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double e = ellipsoid(i);
    if (e < 1.0) {
      grain[i] = core::kLiquidGrain;
      ++pool;
    } else if (e < 1.4) {
      edge.push_back(static_cast<std::uint32_t>(i));
    }
  }
  std::shuffle(edge.begin(), edge.end(), rng);
  for (int d = 0; d < 20; ++d) {
    x.push_back(cx + 2 * kP * u(rng));
    y.push_back(cy + 2 * kP * u(rng));
    z.push_back(top + 2 * kP);
    grain.push_back(core::kLiquidGrain);
    const double a = 0.3 * M_PI * d;
    vx.push_back(0.4 * kP * std::cos(a));
    vy.push_back(0.4 * kP * std::sin(a));
    vz.push_back(0.05 * kP);
  }
  const std::size_t N = x.size();
  const auto drift_velocity = [&](std::size_t i) {
    vx[i] = 0.023 * kP * u(rng);
    vy[i] = 0.023 * kP * u(rng);
    vz[i] = 0.023 * kP * u(rng);
  };
  for (std::size_t i = 0; i + 20 < N; ++i)
    if (grain[i] == core::kLiquidGrain) drift_velocity(i);
  const neighbors::Box box = neighbors::bounding_box({x.data(), y.data(), z.data(), N}, 12 * kP);
  const double radius = 2.6 * kP + 0.3 * kP, skin = 0.3 * kP;
  const sph::RegionSource src{x.data(), y.data(), z.data(), grain.data(), N};

  sph::RegionUpdates kept(radius, skin);
  sph::RegionRebuild rebuild;
  std::vector<std::uint32_t> gk, gr, fluid;
  std::size_t nfk = 0, nfr = 0;
  neighbors::PairList pk, pr;
  const auto fluid_now = [&] {
    fluid.clear();
    for (std::size_t i = 0; i < N; ++i)
      if (grain[i] == core::kLiquidGrain) fluid.push_back(static_cast<std::uint32_t>(i));
  };
  fluid_now();
  const auto tf = clk::now();
  kept.update(src, box, fluid, {gk, nfk, pk});
  const double first_s = seconds_since(tf);
  rebuild.build(src, box, fluid, radius, {gr, nfr, pr});
  double kept_s = 0.0, rebuild_s = 0.0;
  std::size_t kept_rows = 0, rebuild_rows = 0, melted = 0, frozen = 0, edge_next = 0, fresh0 = kept.fresh_builds();
  bool same = true;
  for (int s = 0; s < steps; ++s) {
    for (std::size_t i = 0; i < N; ++i)
      if (grain[i] == core::kLiquidGrain) {
        x[i] += vx[i];
        y[i] += vy[i];
        z[i] += vz[i];
      }
    // 30 melt at the edge, 30 freeze (not the droplets).
    for (int k = 0; k < 30 && edge_next < edge.size(); ++k, ++melted) {
      const std::uint32_t i = edge[edge_next++];
      grain[i] = core::kLiquidGrain;
      drift_velocity(i);
    }
    fluid_now();
    std::shuffle(fluid.begin(), fluid.end(), rng);
    for (std::size_t k = 0, f = 0; f < 30 && k < fluid.size(); ++k)
      if (fluid[k] + 20 < N) {
        grain[fluid[k]] = core::kPlateGrain;
        ++f;
        ++frozen;
      }
    fluid_now();
    for (int k = 0; k < 2; ++k) {
      const auto t0 = clk::now();
      if ((k + s) % 2) {
        rebuild.build(src, box, fluid, radius, {gr, nfr, pr});
        rebuild_s += seconds_since(t0);
        rebuild_rows += gr.size();
      } else {
        kept.update(src, box, fluid, {gk, nfk, pk});
        kept_s += seconds_since(t0);
        kept_rows += kept.last_searched();
      }
    }
    same = same && gk == gr && nfk == nfr && pk.nnz() == pr.nnz();
  }
  kept_s /= steps;
  rebuild_s /= steps;
  const nlohmann::json r = {{"threads", threads},
                            {"particles", N},
                            {"pool_particles", pool},
                            {"steps", steps},
                            {"melted_per_step", double(melted) / steps},
                            {"frozen_per_step", double(frozen) / steps},
                            {"region_rows", gk.size()},
                            {"fluid_rows", nfk},
                            {"pairs", pk.nnz()},
                            {"same_rows_and_pair_counts", same},
                            {"first_build_incremental_ms", 1e3 * first_s},
                            {"incremental_fresh_builds_in_steps", kept.fresh_builds() - fresh0},
                            {"incremental_ms_per_update", 1e3 * kept_s},
                            {"rebuild_ms_per_update", 1e3 * rebuild_s},
                            {"incremental_rows_searched_per_update", double(kept_rows) / steps},
                            {"rebuild_rows_searched_per_update", double(rebuild_rows) / steps},
                            {"incremental_particle_updates_per_s", double(N) / kept_s},
                            {"rebuild_particle_updates_per_s", double(N) / rebuild_s},
                            {"speedup_incremental_vs_rebuild", rebuild_s / kept_s}};
  std::fprintf(stderr,
               "flow region, %d thread(s), %zu particles, %zu region rows (%zu fluid), %zu pairs, %.0f melt + %.0f freeze "
               "per step: incremental %.2f ms per update (%.0f rows searched, %.1f M particle-updates/s), rebuild %.2f ms "
               "(%.0f rows, %.1f M particle-updates/s): %.2fx; same rows and pair counts: %s\n",
               threads, N, gk.size(), nfk, pk.nnz(), double(melted) / steps, double(frozen) / steps, 1e3 * kept_s,
               double(kept_rows) / steps, 1e-6 * double(N) / kept_s, 1e3 * rebuild_s, double(rebuild_rows) / steps,
               1e-6 * double(N) / rebuild_s, rebuild_s / kept_s, same ? "yes" : "NO");
  std::printf("%s\n", r.dump().c_str());
  return same ? 0 : 1;
}
