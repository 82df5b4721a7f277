#include "solver/metrics/vapour_depression.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/core.h>

namespace lpbf::metrics {

DepressionSample vapour_depression(const InterfaceRows& r, double z_surface_m) {
  const double thr = kInterfaceGradient / r.h_m, thr2 = thr * thr;
  DepressionSample s;
  double z_low = z_surface_m;
  for (std::size_t a = 0; a < r.n; ++a) {
    const double g2 = r.gx[a] * r.gx[a] + r.gy[a] * r.gy[a] + r.gz[a] * r.gz[a];
    if (g2 < thr2 || !r.footprint.contains(r.x_m[a], r.y_m[a], r.z_m[a])) continue;
    ++s.interface_rows;
    const double n_z = -r.gz[a] / std::sqrt(g2);
    z_low = std::min(z_low, r.z_m[a] + 0.5 * std::cbrt(r.volume_m3[a]) * n_z);
  }
  s.depth_m = std::max(0.0, z_surface_m - z_low);
  return s;
}

void DepressionTrack::add(double t_s, double dt_s, const DepressionSample& s) {
  ++samples_;
  if (s.depth_m > max_m_) {
    max_m_ = s.depth_m;
    max_at_s_ = t_s;
  }
  // The part of the step inside the steady window, weighted by its length.
  const double w = std::min(t_s, end_s_) - std::max(t_s - dt_s, start_s_);
  if (w <= 1e-9 * dt_s) return;   // a step that only touches the window's edge (round-off)
  sum_m_s_ += w * s.depth_m;
  weight_s_ += w;
  ++steady_samples_;
}

nlohmann::json DepressionTrack::to_json() const {
  return {{"steady_mean_m", steady_mean_m()},
          {"max_m", max_m_},
          {"max_at_s", max_at_s_},
          {"samples", samples_},
          {"steady_samples", steady_samples_},
          {"steady_window_s", {start_s_, end_s_}},
          {"definition",
           fmt::format("lowest gas/liquid interface point below the original surface (flowing particles with "
                       "|grad c| h >= {:g}, half a particle side out along the normal), after every thermal step "
                       "with melt; keyhole_depth_m = its time mean over the steady window (second half of the "
                       "exposure); 0 when no melt was there",
                       kInterfaceGradient)}};
}

}  // namespace lpbf::metrics
