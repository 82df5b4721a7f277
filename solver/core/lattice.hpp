#pragma once
// Particles on a simple cubic lattice of spacing p: the SPH-resolved build plate and the
// analytic test bodies. Particle centres sit at lo + (i + 1/2) p, so a block of n cells spans
// exactly [lo, lo + n p] and each particle stands for a cube of volume p^3.
#include <array>
#include <cstddef>
#include <cstdint>

#include "solver/core/particles.hpp"

namespace lpbf::core {

struct LatticeBlock {
  std::array<double, 3> lo_m{0, 0, 0};
  std::array<std::size_t, 3> cells{1, 1, 1};
  double spacing_m = 0.0;
  double density_kg_per_m3 = 0.0;   // mass = density p^3
  std::int32_t grain = kPlateGrain;
  std::uint8_t flags = 0;
};

// Append the block's particles (x fastest) to the store's geometry; returns the first new index.
std::size_t add_lattice_block(ParticleStore& s, const LatticeBlock& b);

}  // namespace lpbf::core
