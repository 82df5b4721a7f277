// Whole-case throughput of each fidelity rung and how a case scales with its particle count.
// A case is a real solve (lpbf solve's Simulation: setup, laser, every enabled module, metrics,
// ledger) on a bare Ti-6Al-4V plate, p = 10 um, 10 layers deep, a 150 W / 100 um / 0.8 m/s track,
// run for a fixed number of thermal steps with the active set off, so every particle is updated
// every step (the active set makes real cases cheaper; this is the full-array cost).
//   rungs   : N = 1e5, rungs 1 (conduction), 2 (+ phase change, radiation, sink, kinetics),
//             3 (+ melt flow, recoil) on 1 and 2 threads; rung 0 (analytic) is a closed form
//             whose cost does not depend on N and is timed as such.
//   scaling : rung 2, N = 1e4 .. 1e6, 2 threads: wall per simulated ms and the fitted exponent
//             of wall-per-step against N (1 = linear).
// particle_updates_per_s = N x steps / wall of the time loop (setup, in the constructor, apart); ratio_to_triad = that over the triad's
// element rate (triad bytes/s / 24 B) measured in the same run, so a noisy machine's drift
// divides out. `bench_case [STEPS] [rungs|scaling]`; the last line printed is JSON.
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "bench/triad.hpp"
#include "solver/run/simulation.hpp"
#include "solver/io/scene.hpp"
#include "solver/metrics/analytic_case.hpp"

using namespace lpbf;

namespace {

constexpr double kP = 10e-6;
constexpr int kLayers = 10;

const char* physics_of(int rung) {
  switch (rung) {
    case 0: return R"(["analytic"])";
    case 1: return R"(["conduction"])";
    case 2: return R"(["conduction", "phase_change", "radiation", "plate_sink", "kinetics"])";
    default: return R"(["conduction", "phase_change", "radiation", "plate_sink", "kinetics", "melt_flow", "recoil"])";
  }
}

// A square plate of about `particles` particles with a track along its middle.
std::string scene(double particles, int rung) {
  const double side = kP * std::round(std::sqrt(particles / kLayers));
  return fmt::format(R"([domain]
size_m = [{0}, {0}]
plate_thickness_m = {1}
[laser]
power_W = 150.0
spot_diameter_m = 100e-6
speed_m_per_s = 0.8
path = [[{2}, {3}], [{4}, {3}]]
cool_down_s = 0.0
[numerics]
spacing_m = {5}
active_set = false
sound_speed_m_per_s = 100.0
[physics]
enable = {6}
[output]
snapshots_s = []
fields = false
)",
                     side, kLayers * kP, 0.2 * side, 0.5 * side, 0.8 * side, kP, physics_of(rung));
}

struct Result {
  nlohmann::json row;
  double per_step_s = 0.0;
};

Result run(double particles, int rung, int threads, int steps, double triad_elements_per_s) {
  omp_set_num_threads(threads);
  core::Simulation sim(io::load_scene_string(scene(particles, rung), "bench_case.toml",
                                             {fmt::format("numerics.max_steps={}", steps)}));
  const auto t0 = std::chrono::steady_clock::now();
  const auto s = sim.run();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double n = s["counts"]["particles"].get<double>();
  const double done = s["counts"]["steps"].get<double>();
  const double stepping = wall;   // the constructor did the setup (timing.setup_s), outside this clock
  Result r;
  r.per_step_s = done > 0 ? stepping / done : 0.0;
  const double updates = done > 0 ? n * done / stepping : 0.0;
  r.row = {{"rung", rung},
           {"threads", threads},
           {"particles", n},
           {"steps", done},
           {"simulated_s", s["simulated_s"]},
           {"wall_s", wall},
           {"setup_s", s["timing"]["setup_s"]},
           {"wall_per_simulated_ms_s", s["simulated_s"].get<double>() > 0 ? wall / (1e3 * s["simulated_s"].get<double>()) : 0.0},
           {"particle_updates_per_s", updates},
           {"ratio_to_triad", updates / triad_elements_per_s},
           {"status", s["status"]}};
  if (s["modules"].contains("melt_flow")) r.row["flow_sub_steps"] = s["modules"]["melt_flow"]["sub_steps"];
  std::fprintf(stderr, "rung %d  %d thr  N %9.0f  %5.0f steps  wall %7.2f s  %7.3f ms/step  %6.2f M updates/s  %.3f of triad\n",
               rung, threads, n, done, wall, 1e3 * r.per_step_s, updates / 1e6, updates / triad_elements_per_s);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const int steps = argc > 1 ? std::atoi(argv[1]) : 200;
  const std::string only = argc > 2 ? argv[2] : "";   // "rungs" or "scaling": one part only
  nlohmann::json out = {{"bench", "case"}, {"spacing_m", kP}, {"steps", steps}};
  double triad[3] = {0, 0, 0};
  for (int t : {1, 2}) {
    triad[t] = bench::triad_bytes_per_s(t);
    std::fprintf(stderr, "triad %d thread(s): %.1f GB/s\n", t, triad[t] / 1e9);
    out["triad_bytes_per_s"][std::to_string(t)] = triad[t];
  }
  const auto elements = [&](int t) { return triad[t] / 24.0; };

  // Scaling first, rung 3 last: in one run every case after rung 3 was ~10x slower per step, in
  // another the first 1e4 case was (20 ms instead of 2 ms per step) — not understood yet; read
  // the triad next to the figures.
  // Scaling: least-squares slope of log(wall per step) against log(N).
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int m = 0;
  for (double n : {1e4, 3e4, 1e5, 3e5, 1e6}) {
    if (only == "rungs") break;
    const auto r = run(n, 2, 2, steps, elements(2));
    out["scaling"].push_back(r.row);
    const double x = std::log(r.row["particles"].get<double>()), y = std::log(r.per_step_s);
    sx += x, sy += y, sxx += x * x, sxy += x * y, ++m;
  }
  if (m > 1) {
    const double exponent = (m * sxy - sx * sy) / (m * sxx - sx * sx);
    out["scaling_exponent"] = exponent;
    std::fprintf(stderr, "scaling, rung 2, 2 threads: wall per step ~ N^%.3f (1 = linear)\n", exponent);
  }
  // Rung 0 is closed-form: its time does not grow with N or steps.
  if (only != "scaling") {
    omp_set_num_threads(1);
    const auto t0 = std::chrono::steady_clock::now();
    const auto s = metrics::solve_analytic(io::load_scene_string(scene(1e5, 0), "bench_case.toml", {}));
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out["rungs"].push_back({{"rung", 0}, {"threads", 1}, {"wall_s", wall}, {"status", s["status"]}});
    std::fprintf(stderr, "rung 0  analytic  wall %.4f s for the whole case\n", wall);
  }
  for (int rung : {1, 2, 3}) {
    if (only == "scaling") break;
    const auto one = run(1e5, rung, 1, steps, elements(1));
    const auto two = run(1e5, rung, 2, steps, elements(2));
    auto row = two.row;
    row["speedup_2_over_1_thread"] = one.per_step_s / two.per_step_s;
    out["rungs"].push_back(one.row);
    out["rungs"].push_back(row);
  }
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
