#pragma once
// Where a per-particle field crosses a level between particles: the sub-particle extent of the
// region {f >= level} along a coordinate axis (the melt-pool width, depth and length of
// summary.hpp are those of the peak or current temperature at the solidus).
//
// From a particle a inside the region (f_a >= level), looking along the signed axis d, its
// partner b is the nearest neighbour within the kernel support that lies ahead of a inside a
// 30-degree cone around d:
//   delta = (r_b - r_a) . d > 0,   |(r_b - r_a) - delta d| <= delta tan 30deg.
// On the simple cubic lattice that is the next particle on the lattice line through a (every
// other lattice point in the cone is farther), so the crossing is the linear interpolation of f
// along that line, exact for a field linear along it and O(p^2) for a smooth one:
//   c = r_a . d + delta (f_a - level) / (f_a - f_b)     when f_b < level.
// Off the lattice (grains and melt the flow moved) the same formula interpolates along the
// segment a -> b and keeps its component along d: at the region's extreme along d the level
// surface is normal to d, so for a locally linear field an off-axis partner gives the same c.
// A partner inside the region (f_b >= level) means a is not on the boundary along d: no crossing.
// With no partner (a free surface, a gap between grains, the domain's side or bottom) the extent
// runs to a's face, r_a . d + cbrt(V_a) / 2, as a particle extent does.
// Partners follow the conduction's contact rule: two different solid bodies (grains, plate) only
// within the contact distance, flowing melt with anything in the support, and nothing outside
// the footprint (melt that left the domain).
#include <array>
#include <cstddef>
#include <cstdint>

#include "solver/core/footprint.hpp"
#include "solver/neighbors/cell_list.hpp"

namespace lpbf::metrics {

using core::Footprint;

// The pairs the crossings search: every particle's row lists its neighbours within radius_m
// (more is fine: a Verlet list's skin is cut off here). No pairs: no partners, so every extent
// runs to the faces (the particle extents).
struct NeighbourView {
  const neighbors::PairList* pairs = nullptr;
  neighbors::Box box;                        // minimum image across periodic sides
  double radius_m = 0.0;                     // the kernel support
  const std::int32_t* grain = nullptr;       // nullptr: one body
  double contact_m = 0.0;                    // different solid bodies are partners within this
};

struct ParticleGeometry {
  const double* x_m;
  const double* y_m;
  const double* z_m;
  const double* volume_m3;   // particle volume (its cube side cbrt(V) sets the face fallback)
  std::size_t n;
  NeighbourView neighbours;
};

// Signed axis: 2 axis + (dir > 0), i.e. 0 = -x, 1 = +x, 2 = -y, 3 = +y, 4 = -z, 5 = +z.
inline constexpr int kDirections = 6;
inline constexpr int direction(int axis, int dir) { return 2 * axis + (dir > 0 ? 1 : 0); }

// Each direction's partner of particle a (kNoPartner: none) and its distance ahead, delta.
inline constexpr std::uint32_t kNoPartner = 0xffffffffu;
struct Partners {
  std::array<std::uint32_t, kDirections> index;
  std::array<double, kDirections> ahead_m;
};
Partners partners(const ParticleGeometry& g, const Footprint& footprint, std::size_t a);

// The coordinate along the direction's axis where f crosses `level` beyond a (f[a] >= level),
// from a's partners; NaN when the partner is itself in the region.
double crossing(const ParticleGeometry& g, const Partners& p, const double* f, double level, std::size_t a, int direction);

}  // namespace lpbf::metrics
