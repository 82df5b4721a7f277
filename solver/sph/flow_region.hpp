#pragma once
// The flowing part of the particles as `melt_flow` holds it between thermal steps: the liquid and
// mushy particles (rows [0, n_fluid)) and every solid particle within the kernel support plus
// the Verlet skin of one of them (the walls), gathered into a compact block with its pair
// list. Published through SimulationState::flow for the modules that act on the melt (recoil)
// or on what the melt touches (grain_contact), and for the melt-pool metrics. Valid between
// thermal steps: positions are those of the end of the last step.
#include <cstdint>
#include <vector>

#include "solver/neighbors/cell_list.hpp"
#include "solver/sph/wcsph.hpp"

namespace lpbf::sph {

struct FlowRegion {
  std::vector<std::uint32_t> global;   // row -> particle index
  FlowBlock block;
  neighbors::PairList pairs;           // radius 2h + skin; fluid rows list all, wall rows fluid only
  FlowConstants constants;
  Periodicity periodicity;
  // Colour gradient of the fluid rows at the end of the last thermal step (wcsph.hpp
  // colour_gradient): the free surface recoil acts on and the vapour-depression metric reads.
  std::vector<double> colour_gx, colour_gy, colour_gz;

  std::size_t rows() const { return block.n; }
  std::size_t fluid_rows() const { return block.n_fluid; }
};

}  // namespace lpbf::sph
