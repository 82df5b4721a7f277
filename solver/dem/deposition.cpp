#include "solver/dem/deposition.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::dem {

namespace {
Superquadric largest_grain(const PowderSpec& spec) {
  const double a = 0.5 * spec.diameter_max_m;
  const double b = a * spec.aspect_max;
  return {a, b, b, spec.shape_max};
}
}  // namespace

double release_pitch(const PowderSpec& spec) {
  // r_bound grows with every semi-axis and with m: the largest grain bounds them all.
  return 2 * bounding_radius(largest_grain(spec)) + 0.1 * spec.diameter_max_m * std::max(1.0, spec.aspect_max);
}

double release_grains(World& w, const PowderSpec& spec, std::size_t n, const ReleaseRegion& r, Rng& rng,
                      std::int64_t first_id) {
  const double pitch = release_pitch(spec);
  const int nx = static_cast<int>(std::floor((r.x1 - r.x0) / pitch));
  const int ny = static_cast<int>(std::floor((r.y1 - r.y0) / pitch));
  if (nx < 1 || ny < 1)
    throw Error(fmt::format("bed: the release region {:.3g} x {:.3g} m is narrower than one grain slot ({:.3g} m)",
                            r.x1 - r.x0, r.y1 - r.y0, pitch));
  const double px = (r.x1 - r.x0) / nx, py = (r.y1 - r.y0) / ny;
  const std::size_t per_layer = static_cast<std::size_t>(nx) * ny;
  std::vector<std::size_t> slots(per_layer);
  double top = r.z0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t layer = k / per_layer, in_layer = k % per_layer;
    if (in_layer == 0) {
      std::iota(slots.begin(), slots.end(), 0);
      for (std::size_t s = per_layer; s > 1; --s)  // Fisher-Yates with our own uniform draws
        std::swap(slots[s - 1], slots[static_cast<std::size_t>(rng.uniform() * s)]);
    }
    const SampledGrain g = sample_grain(spec, rng);
    const double rb = bounding_radius(g.shape);
    const std::size_t slot = slots[in_layer];
    const double cx = r.x0 + (static_cast<double>(slot % nx) + 0.5) * px;
    const double cy = r.y0 + (static_cast<double>(slot / nx) + 0.5) * py;
    const double cz = r.z0 + (static_cast<double>(layer) + 0.5) * pitch;
    // jitter within the cell's slack (a lattice cell is at least 2 r_bound wide)
    const double jx = std::max(0.0, 0.5 * px - rb), jy = std::max(0.0, 0.5 * py - rb), jz = std::max(0.0, 0.5 * pitch - rb);
    const Eigen::Vector3d c(cx + jx * rng.uniform(-1, 1), cy + jy * rng.uniform(-1, 1), cz + jz * rng.uniform(-1, 1));
    w.add({g.shape, c, g.orientation, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
           first_id + static_cast<std::int64_t>(k)});
    top = std::max(top, r.z0 + static_cast<double>(layer + 1) * pitch);
  }
  return top;
}

double settle_energy_scale(const World& w) {
  if (w.size() == 0) return 0;
  double m = 0, d = 0;
  for (std::size_t i = 0; i < w.size(); ++i) m += w.mass[i], d += 2 * w.r_eq[i];
  const double n = static_cast<double>(w.size());
  return (m / n) * w.domain().gravity.norm() * (d / n);
}

bool settle(World& w, const SettleRule& rule, double min_time_s, BuildReport& report) {
  const double t0 = w.time();
  const double scale = std::max(settle_energy_scale(w), 1e-300);
  constexpr int kCheckEvery = 200;  // steps between kinetic-energy checks
  auto ke_rel = [&] { return w.size() ? w.kinetic_energy() / static_cast<double>(w.size()) / scale : 0.0; };
  bool done = false;
  while (true) {
    w.step(kCheckEvery);
    report.steps += kCheckEvery;
    const double t = w.time() - t0;
    const double e = ke_rel();
    if (!std::isfinite(e)) throw Error(fmt::format("bed: DEM diverged at t = {:.4g} s (kinetic energy not finite)", w.time()));
    if (t >= min_time_s && e < rule.kinetic_energy_rel) {
      done = true;
      break;
    }
    if (t >= rule.max_time_s) break;
  }
  report.simulated_s = w.time();
  report.kinetic_energy_rel = ke_rel();
  report.settled = report.settled && done;
  report.contact_evaluations = w.contact_evaluations();
  report.narrow_fallbacks = w.narrow_stats().fallbacks;
  return done;
}

double stiffness_for_overlap(const PowderSpec& spec, double density, double v, double rel) {
  const Superquadric big = largest_grain(spec);
  const double m = density * volume(big);
  const double delta = rel * equivalent_radius(big);
  return m * (v / delta) * (v / delta);
}

World rain(const RainSpec& spec, BuildReport& report) {
  const Domain& d = spec.domain;
  const double H = spec.layer_height_m;
  const double area = d.x.length() * d.y.length();
  // Enough grains for a deposit half a largest diameter thicker than the layer at a packing of
  // 0.6: the top grains then sit with their centres around the layer height, and the layer is
  // full after those centred above it are taken away.
  const double v_mean = mean_grain_volume(spec.powder);
  const auto n = static_cast<std::size_t>(std::ceil(0.6 * area * (H + 0.5 * spec.powder.diameter_max_m) / v_mean));
  Rng rng(spec.seed);
  // Lattice inside the walls (or the period) with the bottom plane one gap above the plate.
  const double gap = 0.05 * spec.powder.diameter_max_m;
  const ReleaseRegion region{d.x.lo, d.x.hi, d.y.lo, d.y.hi, d.plate_z + gap};
  // The drop height sets the impact speed and with it the stiffness: place first with a
  // provisional law, then set the real one (stiffness does not change the placement).
  ContactLaw law = spec.law;
  if (!(law.stiffness_N_per_m > 0)) law.stiffness_N_per_m = 1;
  World w(d, law, spec.density_kg_per_m3);
  w.set_parallel_min_grains(spec.parallel_min_grains);
  const double top = release_grains(w, spec.powder, n, region, rng, 0);
  const double g = d.gravity.norm();
  const double v_impact = std::sqrt(2 * g * (top - d.plate_z));
  if (!(spec.law.stiffness_N_per_m > 0)) {
    law.stiffness_N_per_m = stiffness_for_overlap(spec.powder, spec.density_kg_per_m3, v_impact, spec.max_overlap_rel);
    World placed(d, law, spec.density_kg_per_m3);
    placed.set_parallel_min_grains(spec.parallel_min_grains);
    for (std::size_t i = 0; i < w.size(); ++i)
      placed.add({w.shape[i], w.x[i], w.q[i], Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), w.id[i]});
    w = std::move(placed);
  }
  w.set_time_step(w.stable_time_step(spec.steps_per_contact));
  report.released = n;
  report.time_step_s = w.time_step();
  report.stiffness_N_per_m = law.stiffness_N_per_m;
  // Fall: nothing can be at rest before the top grain has dropped to the plate.
  const double t_fall = std::sqrt(2 * (top - d.plate_z) / g);
  settle(w, spec.settle, t_fall, report);
  w.remove_if([&](std::size_t i) { return w.x[i].z() - d.plate_z > H; });
  // The trimmed bed relaxes within a few contact times; give it 0.5 ms.
  settle(w, spec.settle, 5e-4, report);
  return w;
}

}  // namespace lpbf::dem
