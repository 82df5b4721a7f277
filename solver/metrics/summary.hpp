#pragma once
// The melt_pool, cooling_rate_K_per_s and phases blocks of summary.json (docs/design.md data contract)
// from a ThermalHistory and the particle fields. Inputs are plain arrays of length n.
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/core/footprint.hpp"
#include "solver/metrics/level_crossing.hpp"
#include "solver/metrics/thermal_history.hpp"

namespace lpbf::metrics {

using core::Footprint;

struct MeltPoolOptions {
  double z_surface_m = 0.0;          // original surface: plate top (bare plate) or powder-layer top
  double z_plate_top_m = 0.0;        // top face of the plate (z = 0 in every scene)
  double z_bottom_m = -1e300;        // bottom face of the resolved plate (where the sink acts)
  double layer_thickness_m = 0.0;    // powder layer; 0 (bare plate): no lack-of-fusion criterion
  double keyhole_depth_to_width = 0.5;   // depth / width above this: keyhole (depth > half-width)
  Footprint footprint;                    // melted particles outside it are ejected, not pool
};

// Largest x-extent of the instantaneously molten region (T >= solidus) below the original
// surface, maximised over the times observe() is called: the melt-pool length along a track in x
// (the region whose PEAK T reached the solidus spans the whole track, so its x-extent is the
// trace length, not the pool's). Above the surface, molten particles are spatter in flight or
// droplets landed beside the track: one such droplet at the tile's edge would make the length
// the tile's, so the length is bounded, as width and depth are, by the original surface.
// length_m: between the solidus crossings of T along x (level_crossing.hpp); length_particles_m:
// between the faces of the extreme molten particles.
class PoolLengthTracker {
 public:
  explicit PoolLengthTracker(double solidus_K, Footprint footprint = {},
                             double z_surface_m = std::numeric_limits<double>::infinity())
      : solidus_K_(solidus_K), footprint_(footprint), z_surface_m_(z_surface_m) {}
  // The listed particles (unique indices) at temperatures T_K; partners outside the list are read too.
  void observe(const ParticleGeometry& geometry, const double* T_K, const std::uint32_t* index, std::size_t count);
  double length_m() const { return length_m_; }
  double length_particles_m() const { return length_particles_m_; }

 private:
  double solidus_K_;
  Footprint footprint_;
  double z_surface_m_;
  double length_m_ = 0.0, length_particles_m_ = 0.0;
};

struct MeltPool {
  // Between the solidus crossings of the peak-temperature field (level_crossing.hpp).
  double width_m = 0.0, depth_m = 0.0, length_m = 0.0;
  // Width of the melt in the plate (at and below its top face): under a powder layer, the fused
  // track a cross-section of the part shows, without the powder grains beside the track that
  // melted in the spot's flank and did not join it. Equal to width_m on a bare plate.
  double plate_width_m = 0.0;
  // The same extents to the faces of the extreme melted particles (steps of the spacing p).
  double width_particles_m = 0.0, depth_particles_m = 0.0, length_particles_m = 0.0, plate_width_particles_m = 0.0;
  double max_T_K = 0.0, melted_volume_m3 = 0.0;
  std::size_t melted_particles = 0;
  std::size_t ejected_particles = 0;   // melted and now outside the footprint (not in the extents)
  std::size_t moved_melted_particles = 0;   // counted at their melt site: moved > half a side since melting
  // Melt reached the resolved plate's bottom layer: the depth is cut off there, the sink's
  // one-dimensional solid below is wrong and melt_flow's single wall layer does not hold the
  // melt: deepen domain.plate_thickness_m.
  bool reached_domain_bottom = false;
  std::string regime, regime_criterion;
};

// Melted = peak T >= solidus. Width (y) and depth: extents of the region of melted particles
// below z_surface, to the solidus crossings of the peak T beyond its boundary particles
// (level_crossing.hpp); the *_particles_m values to the extreme particles' faces. Length from the
// tracker.
MeltPool melt_pool(const ParticleGeometry& geometry, const ThermalHistory& history, const MeltPoolOptions& options,
                   const PoolLengthTracker& length);

struct RateStats {
  double median = std::numeric_limits<double>::quiet_NaN();
  double p90 = std::numeric_limits<double>::quiet_NaN();
  double max = std::numeric_limits<double>::quiet_NaN();
  std::size_t count = 0;   // melted particles with a completed pass
};

struct CoolingRates {
  RateStats transus_to_ms;     // headline
  RateStats solidification;
  std::size_t melted_particles = 0;
  ThermalThresholds thresholds;   // the temperatures the definitions used
  std::string population = "melted particles";   // what the statistics run over
};

// Over melted particles; percentiles by linear interpolation between order statistics.
CoolingRates cooling_rates(const ThermalHistory& history);

// Median, p90 (type-7 quantiles) and max of the finite values (for models without particles).
RateStats rate_stats(std::vector<double> values);

// Sets m.regime and m.regime_criterion from m.width_m / m.depth_m by the stated criterion.
void classify_regime(MeltPool& m, bool melted_below_surface, const MeltPoolOptions& options);

struct PhaseFractions {
  const double* beta;
  const double* alpha_ms;
  const double* alpha_wid;
  const double* alpha_gb;
};

struct PhaseMeans {
  double beta = 0.0, alpha_ms = 0.0, alpha_wid = 0.0, alpha_gb = 0.0;
  double volume_m3 = 0.0;   // region volume the means are taken over
};

struct PhaseSummary {
  PhaseMeans melted, whole;
};

// Volume-weighted means of the fractions (volume fractions) over the melted region and all particles.
PhaseSummary phase_summary(const PhaseFractions& fractions, const double* volume_m3, std::size_t n,
                           const ThermalHistory& history);

// The summary.json blocks.
nlohmann::json to_json(const MeltPool& m);
nlohmann::json to_json(const CoolingRates& c);
nlohmann::json to_json(const PhaseSummary& p);

}  // namespace lpbf::metrics
