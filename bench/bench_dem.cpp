// DEM throughput on the lattice bed the LIGGGHTS figures in bench/README.md were taken on:
// 20 x 20 x 20 = 8 000 grains of semi-axes 20 um on a simple cubic lattice of pitch 39.6 um
// (0.4 um initial overlap; the bottom layer 0.2 um into the plate), periodic in x and y, gravity,
// e_n = 0.5, mu = 0.5, rho = 4430 kg/m^3, dt = 5e-8 s; 2 000 steps timed after 2 000 warm-up
// steps, per shape and thread count. LIGGGHTS used Hertz with E = 50 MPa, nu = 0.34; our law is
// linear, with the stiffness of that Hertz contact at the lattice overlap (k = 2 E* sqrt(R* d),
// 113 N/m). Shapes: `sphere` (a = b = c, m = 2: our closed-form sphere path), `m2` (ellipsoid
// 20 x 20 x 19.8 um: the general Newton narrow phase at m = 2), `m3`, `m4`, `m8` (axis-aligned
// super-quadric cubes, face-to-face contacts). Also times the 1 mm reference bed
// (designs/reference-bed.toml, the issue's < 60 s target) unless --no-reference.
// The last line printed is one JSON object:
//   {"grain_steps_per_s": {shape: 1-thread rate}, "by_threads": [...], "reference_bed_s": s}
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/dem/bed_builder.hpp"
#include "solver/dem/contact_law.hpp"
#include "solver/dem/world.hpp"
#include "solver/io/scene.hpp"

using namespace lpbf;
using clk = std::chrono::steady_clock;

namespace {

constexpr int kSide = 20;
constexpr double kA = 20e-6, kPitch = 39.6e-6, kDt = 5e-8;

dem::World lattice_bed(const dem::Superquadric& shape) {
  dem::Domain d;
  d.x = {0.0, kSide * kPitch, true};
  d.y = {0.0, kSide * kPitch, true};
  d.plate_z = 0.0;
  dem::ContactLaw law;
  const double E_star = 50e6 / (2 * (1 - 0.34 * 0.34));   // two equal bodies
  law.stiffness_N_per_m = 2 * E_star * std::sqrt(0.5 * kA * (2 * kA - kPitch));
  law.friction = 0.5;
  law.damping_ratio = dem::damping_ratio_for_restitution(0.5, law.clamp_tension);
  dem::World w(d, law, 4430.0);
  for (int k = 0; k < kSide; ++k)
    for (int j = 0; j < kSide; ++j)
      for (int i = 0; i < kSide; ++i)
        w.add({shape, Eigen::Vector3d((i + 0.5) * kPitch, (j + 0.5) * kPitch, (k + 0.5) * kPitch),
               Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), k * kSide * kSide + j * kSide + i});
  w.set_time_step(kDt);
  return w;
}

double seconds_since(clk::time_point t0) { return std::chrono::duration<double>(clk::now() - t0).count(); }

}  // namespace

int main(int argc, char** argv) {
  int steps = 2000;
  bool reference = true;
  std::vector<int> thread_counts{1, 2};
  std::string only_shape;   // --shape NAME: one shape alone, e.g. under `perf record`
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--no-reference")) reference = false;
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) thread_counts = {std::atoi(argv[++i])};
    else if (!std::strcmp(argv[i], "--steps") && i + 1 < argc) steps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--shape") && i + 1 < argc) only_shape = argv[++i];
    else {
      std::fprintf(stderr, "usage: bench_dem [--steps N] [--threads N] [--shape sphere|m2|m3|m4|m8] [--no-reference]\n");
      return 2;
    }
  }
  const std::pair<const char*, dem::Superquadric> shapes[] = {
      {"sphere", {kA, kA, kA, 2.0}}, {"m2", {kA, kA, 0.99 * kA, 2.0}}, {"m3", {kA, kA, kA, 3.0}},
      {"m4", {kA, kA, kA, 4.0}},     {"m8", {kA, kA, kA, 8.0}}};
  nlohmann::json out, by_threads = nlohmann::json::array();
  for (int threads : thread_counts) {
    omp_set_num_threads(threads);
    for (const auto& [name, shape] : shapes) {
      if (!only_shape.empty() && only_shape != name) continue;
      dem::World w = lattice_bed(shape);
      w.set_parallel_min_grains(threads > 1 ? 1 : SIZE_MAX);
      w.step(steps);   // warm-up: contacts form, histories and warm starts fill
      const auto evals0 = w.contact_evaluations();
      const auto iters0 = w.narrow_stats().iterations, calls0 = w.narrow_stats().calls;
      const auto t0 = clk::now();
      w.step(steps);
      const double s = seconds_since(t0);
      const double grain_steps = double(w.size()) * steps / s;
      const double evals = double(w.contact_evaluations() - evals0) / s;
      const auto calls = w.narrow_stats().calls - calls0;
      const double iters = calls ? double(w.narrow_stats().iterations - iters0) / double(calls) : 0.0;
      std::fprintf(stderr, "%-6s %d thread(s): %6.2f M grain-steps/s  %6.2f M contact evaluations/s  %4.1f Newton iterations each  max overlap %.3g of a radius\n",
                   name, threads, 1e-6 * grain_steps, 1e-6 * evals, iters, w.max_overlap_rel());
      by_threads.push_back({{"shape", name}, {"threads", threads}, {"grain_steps_per_s", grain_steps},
                            {"contact_evaluations_per_s", evals}, {"newton_iterations_per_evaluation", iters}, {"grains", w.size()}, {"steps", steps}});
      if (threads == 1) out["grain_steps_per_s"][name] = grain_steps;
    }
  }
  out["by_threads"] = by_threads;
  out["reference_bed_s"] = nullptr;
  if (reference) {
    omp_set_num_threads(2);
    const std::filesystem::path scene_file = std::filesystem::path(LPBF_SOURCE_DIR) / "designs/reference-bed.toml";
    const auto settings = dem::bed_settings(io::load_scene(scene_file), scene_file.parent_path());
    const auto t0 = clk::now();
    const auto bed = dem::build_bed(settings);
    out["reference_bed_s"] = seconds_since(t0);
    out["reference_bed_grains"] = bed.bed.size();
    std::fprintf(stderr, "reference bed (designs/reference-bed.toml, 2 threads): %zu grains in %.1f s\n", bed.bed.size(),
                 out["reference_bed_s"].get<double>());
  }
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
