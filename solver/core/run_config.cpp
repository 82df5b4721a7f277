#include "solver/core/run_config.hpp"

#include <nlohmann/json.hpp>

namespace lpbf::core {

RunConfig RunConfig::from_scene(const nlohmann::json& s) {
  RunConfig c;
  const auto& n = s.at("numerics");
  c.spacing_m = n.at("spacing_m").get<double>();
  c.smoothing_ratio = n.at("smoothing_ratio").get<double>();
  c.kernel = sph::kernel_from_string(n.at("kernel").get<std::string>());
  c.laplacian_correction = n.at("laplacian_correction").get<bool>();
  c.conduction_dt_factor = n.at("conduction_dt_factor").get<double>();
  c.laser_step_fraction = n.at("laser_step_fraction").get<double>();
  c.active_set = n.at("active_set").get<bool>();
  c.active_threshold_K = n.at("active_threshold_K").get<double>();
  const auto mode = n.at("neighbour_mode").get<std::string>();
  c.neighbour_mode = mode == "frozen" ? NeighbourMode::frozen : mode == "moving" ? NeighbourMode::moving
                                                                                  : NeighbourMode::automatic;
  c.verlet_skin_ratio = n.at("verlet_skin_ratio").get<double>();
  c.contact_distance_ratio = n.at("contact_distance_ratio").get<double>();
  c.max_steps = n.at("max_steps").get<long long>();
  c.radiation_rays = static_cast<int>(n.at("radiation_rays").get<long long>());
  c.initial_T_K = n.at("initial_T_K").get<double>();
  const auto& d = s.at("domain");
  c.size_x_m = d.at("size_m")[0].get<double>();
  c.size_y_m = d.at("size_m")[1].get<double>();
  c.plate_thickness_m = d.at("plate_thickness_m").get<double>();
  c.plate_bottom = d.at("plate_bottom").get<std::string>();
  c.periodic_sides = d.at("sides").get<std::string>() == "periodic";
  c.ambient_T_K = d.at("ambient_T_K").get<double>();
  c.plate_T_K = d.at("plate_T_K").get<double>();
  const auto& o = s.at("output");
  c.snapshots_s = o.at("snapshots_s").get<std::vector<double>>();
  c.output_interval_s = o.at("interval_s").get<double>();
  c.write_fields = o.at("fields").get<bool>();
  return c;
}

}  // namespace lpbf::core
