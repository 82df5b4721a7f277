#include "solver/core/lattice.hpp"

#include <stdexcept>

#include <cmath>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "solver/base/error.hpp"

namespace lpbf::core {

std::size_t add_lattice_block(ParticleStore& s, const LatticeBlock& b) {
  const std::size_t first = s.n;
  const double p = b.spacing_m;
  const double mass = b.density_kg_per_m3 * p * p * p;
  const std::size_t count = b.cells[0] * b.cells[1] * b.cells[2];
  s.x_m.reserve(first + count);
  s.y_m.reserve(first + count);
  s.z_m.reserve(first + count);
  s.mass_kg.reserve(first + count);
  s.grain_id.reserve(first + count);
  s.flags.reserve(first + count);
  for (std::size_t k = 0; k < b.cells[2]; ++k)
    for (std::size_t j = 0; j < b.cells[1]; ++j)
      for (std::size_t i = 0; i < b.cells[0]; ++i) {
        s.x_m.push_back(b.lo_m[0] + (static_cast<double>(i) + 0.5) * p);
        s.y_m.push_back(b.lo_m[1] + (static_cast<double>(j) + 0.5) * p);
        s.z_m.push_back(b.lo_m[2] + (static_cast<double>(k) + 0.5) * p);
        s.mass_kg.push_back(mass);
        s.grain_id.push_back(b.grain);
        s.flags.push_back(b.flags);
      }
  s.n = first + count;
  if (s.spacing_m == 0.0) s.spacing_m = p;
  s.resize_geometry_registry();
  return first;
}

std::size_t PlateLayout::particles() const {
  std::size_t n = 0;
  for (const auto& l : layers) n += l.particles();
  return n;
}

double PlateLayout::spacing_at(double z) const {
  for (const auto& l : layers)
    if (z < l.z_hi_m) return l.spacing_m;
  return spacing_m;
}

PlateGrading PlateGrading::from_scene(const nlohmann::json& scene) {
  // A resolved scene has every key; a hand-built state (tests) may lack them: uniform.
  PlateGrading g;
  if (!scene.is_object() || !scene.contains("domain")) return g;
  const auto& d = scene.at("domain");
  if (d.contains("plate_graded_depth_m") && d.at("plate_graded_depth_m").is_string())
    throw std::logic_error("plate grading: domain.plate_graded_depth_m = \"auto\" must be resolved first "
                           "(core::resolve_plate_grading, solver/run/geometry.hpp)");
  g.depth_m = d.value("plate_graded_depth_m", g.depth_m);
  g.levels = static_cast<int>(d.value("plate_graded_levels", static_cast<long long>(g.levels)));
  g.layer_cells = static_cast<std::size_t>(d.value("plate_graded_layer_cells", static_cast<long long>(g.layer_cells)));
  return g;
}

PlateLayout plate_layout(const nlohmann::json& scene, const RunConfig& c) {
  return plate_layout(c, PlateGrading::from_scene(scene));
}

PlateLayout plate_layout(const RunConfig& c, const PlateGrading& grading) {
  PlateLayout out;
  const double p = c.spacing_m;
  out.spacing_m = p;
  const auto nx = static_cast<std::size_t>(std::llround(c.size_x_m / p));
  const auto ny = static_cast<std::size_t>(std::llround(c.size_y_m / p));
  const auto nz = static_cast<std::size_t>(std::llround(c.plate_thickness_m / p));
  if (nz == 0) return out;
  const auto uniform = [&](std::size_t fine_cells, double z_lo) {
    out.layers.push_back({z_lo, z_lo + double(fine_cells) * p, p, {nx, ny, fine_cells}});
  };
  if (!(grading.depth_m > 0.0)) {
    uniform(nz, -double(nz) * p);
    return out;
  }
  // Whole cells of p down to at least the graded depth (a hair of tolerance for a depth
  // written as a multiple of p).
  const auto fine = static_cast<std::size_t>(std::ceil(grading.depth_m / p - 1e-9));
  const std::size_t m = grading.layer_cells;
  const std::size_t below = fine < nz ? nz - fine : 0;   // in cells of p
  for (int K = grading.levels; K >= 1; --K) {
    const std::size_t f = std::size_t{1} << K;
    if (nx % f || ny % f) continue;
    std::size_t upper = 0;   // cells of p taken by the layers 2p .. 2^(K-1) p
    for (int k = 1; k < K; ++k) upper += m << k;
    if (below < upper + m * f) continue;
    // The coarsest layer takes whole cells of 2^K p; what is left over stays at p (the fine
    // layer reaches a little deeper than asked).
    const std::size_t coarse = (below - upper) / f;
    const std::size_t extra = below - upper - coarse * f;
    double z = -double(nz) * p;
    out.layers.push_back({z, z + double(coarse * f) * p, double(f) * p, {nx / f, ny / f, coarse}});
    z += double(coarse * f) * p;
    for (int k = K - 1; k >= 1; --k) {
      const std::size_t fk = std::size_t{1} << k;
      out.layers.push_back({z, z + double(m * fk) * p, double(fk) * p, {nx / fk, ny / fk, m}});
      z += double(m * fk) * p;
    }
    uniform(fine + extra, z);
    out.layers.back().z_hi_m = 0.0;   // the plate top, exactly
    return out;
  }
  throw Error(fmt::format(
      "scene: domain.plate_graded_depth_m = {:g} m: no 2p layer fits: the plate (domain.plate_thickness_m = {:g} m) "
      "needs at least {:g} m below the graded depth for domain.plate_graded_layer_cells = {} cells of 2p, and "
      "domain.size_m must hold an even number of cells of p along x and y ({} x {} here); lower the graded depth, "
      "thicken the plate or set domain.plate_graded_depth_m = 0 (uniform)",
      grading.depth_m, c.plate_thickness_m, double(2 * m) * p, m, nx, ny));
}

}  // namespace lpbf::core
