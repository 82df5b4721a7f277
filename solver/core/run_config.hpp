#pragma once
// The typed view of a resolved scene that the time loop and the modules read (numerics.*,
// output.*, domain.* and the laser's timing). Built once; a module reads the keys it owns
// (ModuleSpec::parameters) from the resolved JSON itself.
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "solver/core/kernels.hpp"

namespace lpbf::core {

enum class NeighbourMode { automatic, frozen, moving };

struct RunConfig {
  // numerics
  double spacing_m = 5e-6;
  double smoothing_ratio = 1.3;            // h / p
  sph::KernelKind kernel = sph::KernelKind::wendland_c2;
  bool laplacian_correction = true;
  double conduction_dt_factor = 0.1;       // C_d of physics.md 2.3
  double laser_step_fraction = 0.5;        // beam moves at most this many p per step
  bool active_set = true;
  double active_threshold_K = 1e-6;
  NeighbourMode neighbour_mode = NeighbourMode::automatic;
  double verlet_skin_ratio = 0.3;          // skin / p
  double contact_distance_ratio = 1.0;     // inter-grain pairs conduct within this many p
  long long max_steps = 0;                 // 0: no limit
  int radiation_rays = 32;
  double initial_T_K = 300.0;
  // domain
  double size_x_m = 0.7e-3, size_y_m = 0.36e-3;
  double plate_thickness_m = 160e-6;
  std::string plate_bottom = "sink";
  bool periodic_sides = false;
  double ambient_T_K = 300.0;
  double plate_T_K = 300.0;
  // output
  std::vector<double> snapshots_s;
  double output_interval_s = 1e-3;
  bool write_fields = true;

  double h_m() const { return smoothing_ratio * spacing_m; }
  static RunConfig from_scene(const nlohmann::json& resolved_scene);
};

}  // namespace lpbf::core
