#pragma once
// A synthetic "solver" for calibration tests: the melt-pool half-width of the Rosenthal moving
// point source on a semi-infinite body (Rosenthal 1946; physics.md section 11.1),
//   T - T0 = Q / (2 pi k R) exp(-v (xi + R) / (2 alpha)),  Q = A P,  alpha = k / (rho c).
// On the isotherm T = Tm, xi(R) = -R - (2 alpha / v) ln(2 pi k R (Tm - T0) / Q) for
// 0 < R <= R_max = Q / (2 pi k (Tm - T0)); the half-width is max_R sqrt(R^2 - xi(R)^2)
// (golden-section search; the source on the surface makes depth = half-width).
#include <cmath>
#include <numbers>

namespace lpbf::calibrate::testing {

struct RosenthalInputs {
  double absorptivity, power_W, speed_m_per_s;
  double conductivity_W_per_mK = 25.0, volumetric_heat_J_per_m3K = 2.8e6;  // physics.md section 11.1
  double ambient_K = 300.0, melt_K = 1933.0;
};

inline double rosenthal_half_width_m(const RosenthalInputs& in) {
  const double pi = std::numbers::pi;
  const double Q = in.absorptivity * in.power_W, k = in.conductivity_W_per_mK;
  const double alpha = k / in.volumetric_heat_J_per_m3K, dT = in.melt_K - in.ambient_K;
  const double r_max = Q / (2 * pi * k * dT);
  const auto y2 = [&](double R) {
    const double xi = -R - (2 * alpha / in.speed_m_per_s) * std::log(2 * pi * k * R * dT / Q);
    return R * R - xi * xi;
  };
  const double g = (std::sqrt(5.0) - 1) / 2;
  double a = 1e-9 * r_max, b = r_max;
  double c = b - g * (b - a), d = a + g * (b - a);
  for (int i = 0; i < 200 && b - a > 1e-14 * r_max; ++i) {
    if (y2(c) > y2(d))
      b = d;
    else
      a = c;
    c = b - g * (b - a);
    d = a + g * (b - a);
  }
  return std::sqrt(std::max(0.0, y2(0.5 * (a + b))));
}

}  // namespace lpbf::calibrate::testing
