#pragma once
// Bed -> SPH particles: every grain becomes a rigid cluster of particles on one world-aligned
// cubic lattice of pitch p, points ((i + 1/2) p, (j + 1/2) p, (k + 1/2) p) — the same lattice
// for every grain, so particles of neighbouring grains are never closer than p and the
// substrate below z = 0 can continue it. A lattice point belongs to a grain when it lies
// inside the grain's surface; a point inside two overlapping grains goes to the one it is
// deeper in (smaller gauge g), ties to the lower index. Volume is conserved per grain:
// every particle of grain i carries V_i / n_i (V_i the exact super-quadric volume).
// Deterministic: depends only on the bed and p. With periodic sides, positions wrap into
// the tile.
#include <cstdint>
#include <vector>

#include "solver/io/bed_file.hpp"

namespace lpbf::dem {

struct ParticleCloud {
  std::vector<double> x_m, y_m, z_m;
  std::vector<std::int32_t> grain;       // index into the bed's grain arrays
  std::vector<double> volume_m3;         // V_grain / particles of that grain
  std::vector<std::int32_t> per_grain;   // particle count of each grain
  std::size_t size() const { return x_m.size(); }
};

// Throws lpbf::Error if p is not positive or a grain receives no particle (p too coarse).
ParticleCloud discretise(const io::Bed& bed, double spacing_m);

// Particle count only (same rule, no positions kept): what `lpbf bed` reports.
std::size_t count_particles(const io::Bed& bed, double spacing_m);

}  // namespace lpbf::dem
