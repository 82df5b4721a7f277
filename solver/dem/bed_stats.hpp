#pragma once
// Summary numbers of a bed: how full the layer is and how clean the contacts are.
#include <array>
#include <cstddef>

#include "solver/io/bed_file.hpp"

namespace lpbf::dem {

// Grain volume inside the window [x0, x1] x [y0, y1] x [z0, z1], divided by the window's
// volume. A grain wholly inside counts its exact volume; a grain cut by the window counts
// V times the fraction of a 24^3 body-frame midpoint lattice inside the window (error
// ~1e-3 of that grain). With periodic sides the window wraps with the tile.
double packing_fraction(const io::Bed& bed, std::array<double, 2> x, std::array<double, 2> y, std::array<double, 2> z);

// The layer's packing fraction: the whole tile, z in [0, layer height].
double layer_packing_fraction(const io::Bed& bed);

struct Extent {
  double lowest_m = 0, highest_m = 0;      // lowest / highest grain surface point
  double highest_center_m = 0;
};
Extent vertical_extent(const io::Bed& bed);

// Largest overlap between two grains or a grain and the plate, divided by
// the equivalent radius of the smaller grain, from the DEM contact geometry.
double max_overlap_rel(const io::Bed& bed);

}  // namespace lpbf::dem
