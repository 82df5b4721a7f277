#include "solver/core/lattice.hpp"

namespace lpbf::core {

std::size_t add_lattice_block(ParticleStore& s, const LatticeBlock& b) {
  const std::size_t first = s.n;
  const double p = b.spacing_m;
  const double mass = b.density_kg_per_m3 * p * p * p;
  const std::size_t count = b.cells[0] * b.cells[1] * b.cells[2];
  s.x_m.reserve(first + count);
  s.y_m.reserve(first + count);
  s.z_m.reserve(first + count);
  s.mass_kg.reserve(first + count);
  s.grain_id.reserve(first + count);
  s.flags.reserve(first + count);
  for (std::size_t k = 0; k < b.cells[2]; ++k)
    for (std::size_t j = 0; j < b.cells[1]; ++j)
      for (std::size_t i = 0; i < b.cells[0]; ++i) {
        s.x_m.push_back(b.lo_m[0] + (static_cast<double>(i) + 0.5) * p);
        s.y_m.push_back(b.lo_m[1] + (static_cast<double>(j) + 0.5) * p);
        s.z_m.push_back(b.lo_m[2] + (static_cast<double>(k) + 0.5) * p);
        s.mass_kg.push_back(mass);
        s.grain_id.push_back(b.grain);
        s.flags.push_back(b.flags);
      }
  s.n = first + count;
  if (s.spacing_m == 0.0) s.spacing_m = p;
  s.resize_geometry_registry();
  return first;
}

}  // namespace lpbf::core
