#pragma once
// Rung 0 of the fidelity ladder: the Eagar-Tsai quasi-steady temperature field of a Gaussian
// surface source moving at constant speed over a semi-infinite body with constant properties
// (Eagar & Tsai 1983, Welding J. 62, 346; the point-source limit is Rosenthal 1946, physics.md
// section 11.1). In the frame moving with the beam centre (source at the origin, travelling +x,
// xi = x - v t, z down into the body):
//   T - T0 = A P / (pi rho c sqrt(pi alpha)) * integral_0^inf du
//            exp(-((xi + v u^2)^2 + y^2) / (4 alpha u^2 + 2 s^2) - z^2 / (4 alpha u^2)) / (2 alpha u^2 + s^2)
// with u^2 = time since emission and s = w / 2 the Gaussian's standard deviation (w the 1/e^2
// radius). The integral is evaluated by adaptive Gauss-Kronrod (7/15) on [0, u*] and [u*, u_max].
// No latent heat, no evaporation cap: the peak temperature can exceed boiling (5235 K for the
// reference 39.9 W, 75 um, 0.6 m/s case); the rung is a conduction-only reference.
// Summaries match the SPH metrics: melt pool = material whose peak T reached the solidus;
// cooling rates of the material points of the melted cross-section, by the same two definitions
// (every x-slice of a quasi-steady track sees the same history, with dt = -d(xi) / v).
#include <nlohmann/json.hpp>

#include "solver/metrics/summary.hpp"
#include "solver/metrics/thermal_history.hpp"

namespace lpbf::metrics {

struct EagarTsaiInputs {
  double absorbed_power_W;                 // A P
  double speed_m_per_s;                    // v
  double beam_radius_m;                    // 1/e^2 radius w > 0 (w -> 0: the Rosenthal point source)
  double conductivity_W_per_mK;            // k
  double volumetric_heat_J_per_m3K;        // rho c
  double ambient_T_K;                      // T0
};

struct EagarTsaiMeltPool {
  double width_m = 0.0, depth_m = 0.0, length_m = 0.0;   // at the solidus
  double max_T_K = 0.0, peak_xi_m = 0.0;                  // hottest surface point (centreline)
  double cross_section_m2 = 0.0;                          // melted area of a transverse slice
};

class EagarTsai {
 public:
  explicit EagarTsai(const EagarTsaiInputs& inputs);   // throws lpbf::Error on non-physical inputs

  // Quasi-steady temperature at (xi, y, z), z >= 0 depth below the surface.
  double temperature_K(double xi_m, double y_m, double z_m) const;
  // dT/dt seen by the material at (xi, y, z): -v dT/dxi.
  double heating_rate_K_per_s(double xi_m, double y_m, double z_m) const;

  // Melt pool bounded by the isotherm T = melt_K (the solidus for the metrics).
  EagarTsaiMeltPool melt_pool(double melt_K) const;

  // Trailing-centreline (y = z = 0) position where T falls to T_K, and the instantaneous cooling
  // rate there (for the Rosenthal comparison: 2 pi k v (T - T0)^2 / (A P) as w -> 0).
  double trailing_xi_m(double T_K, double y_m = 0.0, double z_m = 0.0) const;
  double centreline_cooling_rate_K_per_s(double T_K) const;

  // Both cooling-rate definitions over a grid of grid x grid material points of the melted half
  // cross-section (y >= 0, z >= 0; equal areas, so plain order statistics).
  CoolingRates cooling_rates(const ThermalThresholds& thresholds, int grid = 16) const;

  // The summary.json melt_pool and cooling_rate_K_per_s blocks for a straight track of
  // track_length_m (melted volume = cross-section x track length), regime by the SPH criterion.
  nlohmann::json summary(const ThermalThresholds& thresholds, double track_length_m,
                         const MeltPoolOptions& options = {}) const;

  const EagarTsaiInputs& inputs() const { return in_; }
  double diffusivity_m2_per_s() const { return alpha_; }

 private:
  double peak_xi_m(double y_m, double z_m) const;   // where the material at (y, z) is hottest
  double half_extent_m(double xi_m, double melt_K, bool depth) const;
  double trailing_from(double T_K, double y_m, double z_m, double peak_xi_m) const;

  EagarTsaiInputs in_;
  double alpha_, sigma2_, prefactor_;
};

}  // namespace lpbf::metrics
