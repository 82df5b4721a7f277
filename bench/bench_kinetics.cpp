// Batch kinetics update (solver/kinetics): particle-updates per second for one SPH-like
// cooling step, murgau and nitzler, 1 and 2 OpenMP threads, against an in-run STREAM-like
// triad over the same number of particles (three doubles each) so that a ratio can be
// reported. On a shared machine read the CPU column (per thread) next to the real time.
//
// Workloads (2^20 particles, dt = 1e-6 s, a 1 K cooling step = 1e6 K/s, as in the SPH stage):
//   window : every particle in the diffusional window 900-1260 K, a beta/alpha mix growing
//            alpha_gb and alpha_wid (the worst common case);
//   track  : temperatures spread 300-1900 K (cold plate, heat-affected zone, Ms range, melt);
//            above the transus the material is beta, as it would be after heating.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cstdint>
#include <random>
#include <vector>

#include "solver/kinetics/kinetics.hpp"

namespace {

using namespace lpbf::kinetics;

constexpr std::size_t kParticles = std::size_t{1} << 20;
constexpr double kDt_s = 1e-6;

struct Workload {
  PhaseState state;
  std::vector<double> T_prev, T_new;
};

Workload make_workload(double T_lo, double T_hi) {
  Workload w;
  w.state.resize(kParticles, Initial::beta);
  w.T_prev.resize(kParticles);
  w.T_new.resize(kParticles);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> T(T_lo, T_hi), u(0, 1);
  for (std::size_t i = 0; i < kParticles; ++i) {
    w.T_prev[i] = T(rng);
    w.T_new[i] = w.T_prev[i] - 1.0;
    // a state part-way through cooling: some diffusional alpha, some martensite below Ms
    const bool above = w.T_prev[i] >= 1268;
    const double gb = above ? 0 : 0.02 * u(rng), wid = above ? 0 : 0.2 * u(rng);
    const double ms = w.T_prev[i] < 848 ? 0.5 * u(rng) : 0.0;
    w.state.alpha_gb[i] = gb;
    w.state.alpha_wid[i] = wid;
    w.state.alpha_ms[i] = ms;
    w.state.alpha_ms_at_decomp_start[i] = ms;
    w.state.beta[i] = 1 - gb - wid - ms;
    w.state.cooling_rate_K_per_s[i] = 1e6;
  }
  return w;
}

void run_update(benchmark::State& st, const char* model_name, double T_lo, double T_hi) {
  const int threads = static_cast<int>(st.range(0));
  omp_set_num_threads(threads);
  const auto model = make_phase_model(model_name, default_params());
  auto w = make_workload(T_lo, T_hi);
  for (auto _ : st) {
    model->update(w.state, w.T_prev.data(), w.T_new.data(), kDt_s, nullptr, kParticles);
    benchmark::DoNotOptimize(w.state.beta.data());
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(static_cast<int64_t>(st.iterations()) * static_cast<int64_t>(kParticles));
  st.counters["threads"] = threads;
}

void BM_murgau_window(benchmark::State& st) { run_update(st, "murgau", 900, 1260); }
void BM_murgau_track(benchmark::State& st) { run_update(st, "murgau", 300, 1900); }
void BM_nitzler_window(benchmark::State& st) { run_update(st, "nitzler", 900, 1260); }
void BM_nitzler_track(benchmark::State& st) { run_update(st, "nitzler", 300, 1900); }

// Baseline: a[i] = b[i] + s c[i] over kParticles elements, same thread count.
void BM_triad_baseline(benchmark::State& st) {
  const int threads = static_cast<int>(st.range(0));
  omp_set_num_threads(threads);
  std::vector<double> a(kParticles, 0.0), b(kParticles, 1.0), c(kParticles, 2.0);
  const double s = 3.0;
  const auto n = static_cast<std::ptrdiff_t>(kParticles);
  for (auto _ : st) {
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t i = 0; i < n; ++i) a[i] = b[i] + s * c[i];
    benchmark::DoNotOptimize(a.data());
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(static_cast<int64_t>(st.iterations()) * n);
  st.counters["threads"] = threads;
}

}  // namespace

BENCHMARK(BM_triad_baseline)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_murgau_window)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_murgau_track)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_nitzler_window)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_nitzler_track)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
