#pragma once
// Bed making, part 2: spreading a heap with a recoater (reference paper section 3.1).
//
// The paper's machine: a heap raked across the plate at 0.23 m/s by a double-toothed
// recoater, two rakes 2.5 mm apart, each with 750 um teeth and 250 um gaps, periodic across
// the width. Scaled down here to one tile: the domain is periodic in y (the width; a
// toothed rake needs a whole number of tooth periods across it), the tile x in [0, Lx] is
// where the layer is kept, the heap is rained into a box just before it (x < 0), the rakes
// start behind the heap and move in +x; their teeth end at the layer height above the plate.
// The second rake's teeth are shifted by half a period so that they sweep the first rake's
// gaps (the paper does not say how the two rakes are staggered). Grains pushed more than
// three diameters past the tile fall into an overflow and are removed. When the second rake
// has passed, the rakes are withdrawn and the layer settles; grains centred on the tile are
// kept. Teeth are boxes (contact_geometry.hpp box_contact), moving at constant speed.
#include <string>

#include "solver/dem/deposition.hpp"

namespace lpbf::dem {

struct RakeSpec {
  std::string recoater = "double_toothed";  // double_toothed | blade (one plain blade)
  double speed_m_per_s = 0.23;
  double spacing_m = 2.5e-3;        // between the two rakes
  double tooth_width_m = 750e-6;
  double tooth_gap_m = 250e-6;
  double thickness_m = 200e-6;      // blade thickness along x (not stated in the paper)
  double heap_factor = 2.0;         // heap powder / powder of a full layer on the tile
};

// Spreads a layer over the tile of `base.domain` (x extent = the tile; y becomes periodic).
// `base` supplies powder, layer height, seed, contact law and settling rule.
World rake(const RainSpec& base, const RakeSpec& spec, BuildReport& report);

}  // namespace lpbf::dem
