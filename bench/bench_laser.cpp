// Ray-traced laser deposition on the issue's ~280 k-particle plate (p = 5 um, 0.7 x 0.36 mm,
// 28 layers), next to a STREAM-like triad over the same particle count measured in the same run:
// the ratio deposit time / triad time is the figure that survives machine noise, and the
// fresnel / constant deposit-time ratio (same plate, same beam walk) the cost of multiple reflection.
// BM_IndexAroundTheBeam: the re-hash of such a step over every particle against the beam's footprint only.
// BM_MovingStep is what a step costs when particles move (melt_flow, grain_contact): index()
// and deposit() every step, so fresnel's colour-gradient normals of the hit particles are
// computed afresh each time.
//   rays_per_s              rays traced per second
//   particle_updates_per_s  particles of the system per second of deposit (comparable with a step)
//   triad_bytes_per_s       baseline: 3 arrays of n doubles read/written per triad
#include <benchmark/benchmark.h>
#include <omp.h>

#include <string>
#include <vector>

#include "solver/laser/ray_tracer.hpp"

using namespace lpbf::laser;

namespace {

constexpr double kP = 5e-6;

struct Plate {
  std::vector<double> x, y, z;
  explicit Plate(int nx = 140, int ny = 72) {
    for (int k = 0; k < 28; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          x.push_back((i + 0.5) * kP);
          y.push_back((j + 0.5) * kP);
          z.push_back(-(k + 0.5) * kP);
        }
  }
  std::size_t n() const { return x.size(); }
};

const Plate& plate() {
  static const Plate p;
  return p;
}
// The reference scene's 1 x 1 mm tile, 28 layers (1.12 M particles).
const Plate& tile() {
  static const Plate p(200, 200);
  return p;
}

void BM_Triad(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(0)));
  const auto n = static_cast<std::int64_t>(plate().n());
  std::vector<double> a(n, 1.0), b(n, 2.0), c(n, 3.0);
  for (auto _ : state) {
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < n; ++i) a[i] = b[i] + 0.5 * c[i];
    benchmark::DoNotOptimize(a.data());
    benchmark::ClobberMemory();
  }
  state.counters["particles"] = static_cast<double>(n);
  state.counters["triad_bytes_per_s"] =
      benchmark::Counter(static_cast<double>(3 * sizeof(double) * n), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["particle_updates_per_s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
}

// Arg 0: threads; arg 1: 0 = laser.absorption "constant", 1 = "fresnel" (multiple reflection).
void BM_Deposit(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(0)));
  const Plate& p = plate();
  RayGridOptions o{kP};
  if (state.range(1) == 1) o.absorption = Absorption::fresnel;
  RayTracer rt(Beam{114.0, 75e-6, 0.35}, o);
  rt.index(p.x.data(), p.y.data(), p.z.data(), p.n());
  std::vector<double> q(p.n(), 0.0);
  // The beam walks along the plate's centreline as in a track (0.6 m/s, 0.1 us steps).
  double x = 0.25e-3;
  std::size_t hits = 0, rays = 0;
  for (auto _ : state) {
    const auto r = rt.deposit({x, 0.18e-3}, q.data());
    benchmark::DoNotOptimize(r);
    hits += r.hits;
    rays += r.rays;
    x += 0.6e-7;
    if (x > 0.45e-3) x = 0.25e-3;
  }
  state.SetLabel(state.range(1) == 1 ? "fresnel" : "constant");
  state.counters["particles"] = static_cast<double>(p.n());
  state.counters["rays"] = static_cast<double>(rt.ray_count());
  if (rays) state.counters["hits_per_ray"] = static_cast<double>(hits) / static_cast<double>(rays);
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(rt.ray_count()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["particle_updates_per_s"] =
      benchmark::Counter(static_cast<double>(p.n()), benchmark::Counter::kIsIterationInvariantRate);
}

// Arg: 0 = constant (column hash), 1 = fresnel (3-D grid and the centre grid of the normals;
// the normals themselves are computed at the first hit of each particle, in deposit()).
void BM_Index(benchmark::State& state) {
  omp_set_num_threads(1);
  const Plate& p = plate();
  RayGridOptions o{kP};
  if (state.range(0) == 1) o.absorption = Absorption::fresnel;
  RayTracer rt(Beam{114.0, 75e-6, 0.35}, o);
  // Warm-up: a run indexes every step into storage allocated at the first call.
  rt.index(p.x.data(), p.y.data(), p.z.data(), p.n());
  for (auto _ : state) rt.index(p.x.data(), p.y.data(), p.z.data(), p.n());
  state.SetLabel(state.range(0) == 1 ? "fresnel" : "constant");
  state.counters["particle_updates_per_s"] =
      benchmark::Counter(static_cast<double>(p.n()), benchmark::Counter::kIsIterationInvariantRate);
}

// The re-hash of a moving-geometry step, constant absorption: arg 0: 0 = the plate, 1 = the 1 mm
// tile; arg 1: 0 = index() (every particle), 1 = index_near() (the beam's footprint; a margin of p).
void BM_IndexAroundTheBeam(benchmark::State& state) {
  omp_set_num_threads(1);
  const Plate& p = state.range(0) == 1 ? tile() : plate();
  RayTracer rt(Beam{114.0, 75e-6, 0.35}, RayGridOptions{kP});
  const Point2 centre{0.35e-3, 0.18e-3};
  const auto hash = [&] {
    if (state.range(1) == 1) rt.index_near(p.x.data(), p.y.data(), p.z.data(), p.n(), centre, kP);
    else rt.index(p.x.data(), p.y.data(), p.z.data(), p.n());
  };
  hash();   // warm-up, as in BM_Index
  for (auto _ : state) hash();
  state.SetLabel(std::string(state.range(0) == 1 ? "tile" : "plate") + (state.range(1) == 1 ? ", near" : ", whole"));
  state.counters["particles"] = static_cast<double>(p.n());
  state.counters["hashed"] = static_cast<double>(rt.indexed_particles());
  state.counters["particle_updates_per_s"] =
      benchmark::Counter(static_cast<double>(p.n()), benchmark::Counter::kIsIterationInvariantRate);
}

// Arg 0: threads; arg 1: absorption as in BM_Deposit. index() + deposit() per iteration.
void BM_MovingStep(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(0)));
  const Plate& p = plate();
  RayGridOptions o{kP};
  if (state.range(1) == 1) o.absorption = Absorption::fresnel;
  RayTracer rt(Beam{114.0, 75e-6, 0.35}, o);
  std::vector<double> q(p.n(), 0.0);
  rt.index(p.x.data(), p.y.data(), p.z.data(), p.n());   // warm-up, as in BM_Index
  benchmark::DoNotOptimize(rt.deposit({0.25e-3, 0.18e-3}, q.data()));
  double x = 0.25e-3;
  for (auto _ : state) {
    rt.index(p.x.data(), p.y.data(), p.z.data(), p.n());
    const auto r = rt.deposit({x, 0.18e-3}, q.data());
    benchmark::DoNotOptimize(r);
    x += 0.6e-7;
    if (x > 0.45e-3) x = 0.25e-3;
  }
  state.SetLabel(state.range(1) == 1 ? "fresnel" : "constant");
  state.counters["particle_updates_per_s"] =
      benchmark::Counter(static_cast<double>(p.n()), benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

BENCHMARK(BM_Triad)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_Deposit)->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_Index)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_IndexAroundTheBeam)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_MovingStep)->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
