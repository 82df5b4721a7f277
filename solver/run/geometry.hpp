#pragma once
// The particles of a scene: the SPH-resolved build plate (a lattice of spacing p filling
// [0, Lx] x [0, Ly] x [-plate_thickness, 0]) and, with [powder], the bed's grains discretised on
// the same world lattice (solver/dem/discretise.hpp) above it. Flags: plate particles, and the
// sink faces (the layer touching the semi-infinite plate: the plate's bottom layer, or with no
// resolved plate the grain particles of the lowest lattice layer). Particles end up in cell order.
#include <filesystem>

#include <nlohmann/json.hpp>

#include "solver/core/material.hpp"
#include "solver/core/particles.hpp"
#include "solver/core/run_config.hpp"
#include "solver/neighbors/cell_list.hpp"

namespace lpbf::core {

struct SceneGeometry {
  neighbors::Box box;          // for the neighbour search (periodic x, y with domain.sides = periodic)
  double z_surface_m = 0.0;    // original top surface
  double z_bottom_m = 0.0;     // bottom of the resolved part
  double size_x_m = 0.0, size_y_m = 0.0;   // tile actually laid out (whole lattice cells)
  std::size_t grains = 0;
  std::size_t plate_particles = 0;
  // Where the grains came from, for summary provenance: {method, grains, packing_fraction} and,
  // for a bed file, its resolved path and SHA-256 (a rebuilt or edited file changes the hash).
  nlohmann::json bed_provenance;
};

// domain.plate_graded_depth_m = "auto" replaced by its depth: twice the Eagar-Tsai pool depth of
// the scene's laser (metrics::analytic_inputs: A P, v, the spot, the preset's effective k and
// rho c over [T0, solidus]) in whole cells of p, or 0 (uniform) where the plate has no room
// for a 2p layer below it. Returns the Eagar-Tsai depth [m] (0 when the key was a number).
double resolve_plate_grading(nlohmann::json& resolved_scene);

// `base_dir`: where relative paths in the scene (powder.bed_file) are resolved from.
SceneGeometry build_particles(const nlohmann::json& scene, const RunConfig& config, const Material& material,
                              const std::filesystem::path& base_dir, ParticleStore& particles);

}  // namespace lpbf::core
