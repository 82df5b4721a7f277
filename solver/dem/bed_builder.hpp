#pragma once
// Scene -> bed: reads the [powder] table (and domain, material density), runs the chosen
// method (rain, rake, file) and fills the bed's summary statistics. What `lpbf bed` runs,
// and what `lpbf solve` can call for a scene whose bed is not a file.
#include <filesystem>

#include <nlohmann/json_fwd.hpp>

#include "solver/dem/deposition.hpp"
#include "solver/dem/recoater.hpp"
#include "solver/io/bed_file.hpp"

namespace lpbf::dem {

struct BedSettings {
  std::string method;               // rain | rake | file
  RainSpec rain;                    // powder, layer, contact law, settling, tile domain
  RakeSpec rake;                    // recoater geometry and motion (method = rake)
  std::filesystem::path bed_file;   // method = file (resolved against the scene's folder)
};

// Ti-6Al-4V at 298 K (physics.md section 4) unless material.density_kg_per_m3 pins it.
constexpr double kTi64RoomDensity_kg_per_m3 = 4420.0;

// Throws lpbf::Error if the scene has no [powder] table or a value is unusable.
BedSettings bed_settings(const nlohmann::json& scene, const std::filesystem::path& base_dir);

struct BedResult {
  io::Bed bed;          // with grain_count, packing_fraction, layer height, max overlap filled in
  BuildReport report;   // DEM run facts (empty for method = file)
  double wall_s = 0;
};

BedResult build_bed(const BedSettings& settings);

// Fills packing_fraction and max_overlap_rel of `bed` from its grains (layer_height_m set).
void fill_bed_stats(io::Bed& bed);

}  // namespace lpbf::dem
