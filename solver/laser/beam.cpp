#include "solver/laser/beam.hpp"

#include <cmath>
#include <numbers>

namespace lpbf::laser {

Beam Beam::from_scene(const nlohmann::json& scene) {
  return {scene.at("laser").at("power_W").get<double>(), 0.5 * scene.at("laser").at("spot_diameter_m").get<double>(),
          scene.at("material").at("absorptivity").get<double>()};
}

double Beam::peak_intensity_W_per_m2() const { return 2.0 * power_W / (std::numbers::pi * radius_m * radius_m); }

double Beam::intensity_W_per_m2(double r_m) const {
  return peak_intensity_W_per_m2() * std::exp(-2.0 * r_m * r_m / (radius_m * radius_m));
}

double Beam::power_within_W(double r_m) const {
  return power_W * -std::expm1(-2.0 * r_m * r_m / (radius_m * radius_m));
}

}  // namespace lpbf::laser
