#include "solver/metrics/level_crossing.hpp"

#include <cmath>
#include <limits>

#include "solver/core/particles.hpp"

namespace lpbf::metrics {

namespace {
// The conduction's contact rule (conduction_operator.hpp, MovingConduction): bodies exchange heat
// within the contact distance, flowing melt with every neighbour, departed melt with none.
bool connected(const NeighbourView& v, std::size_t a, std::uint32_t b, double r2) {
  if (!v.grain) return true;
  const std::int32_t ga = v.grain[a], gb = v.grain[b];
  if (ga == core::kDepartedGrain || gb == core::kDepartedGrain) return false;
  return ga == gb || ga == core::kLiquidGrain || gb == core::kLiquidGrain || r2 <= v.contact_m * v.contact_m;
}
}  // namespace

Partners partners(const ParticleGeometry& g, const Footprint& footprint, std::size_t a) {
  Partners p;
  p.index.fill(kNoPartner);
  p.ahead_m.fill(0.0);
  std::array<double, kDirections> best_r2;
  best_r2.fill(std::numeric_limits<double>::infinity());
  const NeighbourView& v = g.neighbours;
  if (!v.pairs) return p;
  const double R2 = v.radius_m * v.radius_m;
  const auto& rs = v.pairs->row_start;
  const std::size_t* re = v.pairs->ends();
  const auto& col = v.pairs->col;
  for (std::size_t j = rs[a]; j < re[a]; ++j) {
    const std::uint32_t b = col[j];
    const double d[3] = {v.box.wrap(0, g.x_m[b] - g.x_m[a]), v.box.wrap(1, g.y_m[b] - g.y_m[a]), g.z_m[b] - g.z_m[a]};
    const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if (r2 > R2 || !connected(v, a, b, r2) || !footprint.contains(g.x_m[b], g.y_m[b], g.z_m[b])) continue;
    for (int axis = 0; axis < 3; ++axis) {
      const double delta = std::abs(d[axis]);
      // Inside the 30-degree cone: off-axis distance^2 <= delta^2 tan^2(30deg) = delta^2 / 3.
      if (delta == 0.0 || 3.0 * (r2 - delta * delta) > delta * delta) continue;
      const int k = direction(axis, d[axis] > 0.0 ? 1 : -1);
      if (r2 < best_r2[k]) {
        best_r2[k] = r2;
        p.index[k] = b;
        p.ahead_m[k] = delta;
      }
    }
  }
  return p;
}

double crossing(const ParticleGeometry& g, const Partners& p, const double* f, double level, std::size_t a,
                int direction) {
  const int axis = direction / 2;
  const double sign = direction % 2 ? 1.0 : -1.0;
  const double* coord = axis == 0 ? g.x_m : axis == 1 ? g.y_m : g.z_m;
  const std::uint32_t b = p.index[direction];
  if (b == kNoPartner) return coord[a] + sign * 0.5 * std::cbrt(g.volume_m3[a]);
  if (f[b] >= level) return std::numeric_limits<double>::quiet_NaN();
  return coord[a] + sign * p.ahead_m[direction] * (f[a] - level) / (f[a] - f[b]);
}

}  // namespace lpbf::metrics
