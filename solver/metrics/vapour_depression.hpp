#pragma once
// Vapour-depression (keyhole) depth: the lowest point of the gas/liquid interface below the
// original surface, sampled after every thermal step that has melt and averaged (time-weighted)
// over the steady part of the exposure (docs/design.md melt_pool.keyhole_depth_m).
//
// Interface particles: flowing particles whose colour gradient (wcsph.hpp colour_gradient, over
// all metal neighbours) satisfies |grad c| h >= kInterfaceGradient. On a flat surface the top
// layer has 0.60 and the layer below 0.035, so 0.2 picks the top layer only. The interface of a
// particle lies half a particle side out along its outward normal n = -grad c / |grad c|:
// z_if = z + s n_z with s = cbrt(V)/2, so a flat, undisturbed surface gives depth 0 exactly.
// depth = max(0, z_surface - min z_if). Only melt inside the domain's footprint counts: a
// refrozen dimple is not a vapour depression, nor is a droplet that left the domain.
//
// Steady part: samples with t in [steady_from * t_exposure, t_exposure], steady_from = 0.5 (the
// second half of the laser-on time: on a single track the first half holds the start-up
// transient, a pool needs ~ a few spot diameters of travel to settle).
#include <cstddef>

#include <nlohmann/json.hpp>

#include "solver/core/footprint.hpp"

namespace lpbf::metrics {

using core::Footprint;

inline constexpr double kInterfaceGradient = 0.2;   // |grad c| h of an interface particle

struct InterfaceRows {
  const double* x_m;
  const double* y_m;
  const double* z_m;
  const double* volume_m3;   // per row (mass / density)
  const double* gx;          // colour gradient [1/m]
  const double* gy;
  const double* gz;
  std::size_t n;
  double h_m;
  Footprint footprint;       // melt outside it (thrown over a truncated side) is not the pool's
};

// Depth of the lowest interface point below z_surface_m (>= 0), and how many rows are interface.
struct DepressionSample {
  double depth_m = 0.0;
  std::size_t interface_rows = 0;
};
DepressionSample vapour_depression(const InterfaceRows& rows, double z_surface_m);

class DepressionTrack {
 public:
  DepressionTrack(double exposure_end_s, double steady_from = 0.5)
      : end_s_(exposure_end_s), start_s_(steady_from * exposure_end_s) {}
  // The sample at the end of a step [t_s - dt_s, t_s].
  void add(double t_s, double dt_s, const DepressionSample& s);
  double steady_mean_m() const { return weight_s_ > 0.0 ? sum_m_s_ / weight_s_ : 0.0; }
  double max_m() const { return max_m_; }
  nlohmann::json to_json() const;

 private:
  double end_s_, start_s_;
  double sum_m_s_ = 0.0, weight_s_ = 0.0, max_m_ = 0.0, max_at_s_ = 0.0;
  std::size_t samples_ = 0, steady_samples_ = 0;
};

}  // namespace lpbf::metrics
