#pragma once
// Gaussian beam (physics.md section 8): I(r) = 2P/(pi w^2) exp(-2 r^2 / w^2), w the 1/e^2 radius,
// i.e. laser.spot_diameter_m is read as the 1/e^2 (= D4sigma) diameter: w = spot_diameter / 2.
#include <nlohmann/json.hpp>

namespace lpbf::laser {

struct Beam {
  double power_W;        // incident power P
  double radius_m;       // 1/e^2 radius w
  double absorptivity;   // A: fraction of an intercepted ray's power that is absorbed

  // laser.power_W, laser.spot_diameter_m, material.absorptivity.
  static Beam from_scene(const nlohmann::json& resolved_scene);

  double peak_intensity_W_per_m2() const;
  double intensity_W_per_m2(double r_m) const;
  // Incident power inside radius r: P (1 - exp(-2 r^2 / w^2)).
  double power_within_W(double r_m) const;
};

}  // namespace lpbf::laser
