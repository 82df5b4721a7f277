#pragma once
// The flowing part of the particles as `melt_flow` holds it between thermal steps: the liquid and
// mushy particles (rows [0, n_fluid)) and every solid particle within the kernel support plus
// the Verlet skin of one of them (the walls), gathered into a compact block with its pair
// list. Published through SimulationState::flow for the modules that act on the melt (recoil)
// or on what the melt touches (grain_contact), and for the melt-pool metrics. Valid between
// thermal steps: positions are those of the end of the last step.
#include <cstdint>
#include <vector>

#include "solver/core/particles.hpp"
#include "solver/neighbors/cell_list.hpp"
#include "solver/sph/wcsph.hpp"

namespace lpbf::core {
struct SimulationState;
}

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

// Particle g takes block row `row`'s position and velocity, and the other way round.
inline void store_kinematics(const FlowBlock& b, std::size_t row, core::ParticleStore& p, std::uint32_t g) {
  p.x_m[g] = b.x[row];
  p.y_m[g] = b.y[row];
  p.z_m[g] = b.z[row];
  p.vx_m_per_s[g] = b.vx[row];
  p.vy_m_per_s[g] = b.vy[row];
  p.vz_m_per_s[g] = b.vz[row];
}
inline void load_kinematics(const core::ParticleStore& p, std::uint32_t g, FlowBlock& b, std::size_t row) {
  b.x[row] = p.x_m[g];
  b.y[row] = p.y_m[g];
  b.z[row] = p.z_m[g];
  b.vx[row] = p.vx_m_per_s[g];
  b.vy[row] = p.vy_m_per_s[g];
  b.vz[row] = p.vz_m_per_s[g];
}

// Solids the melt moves (grain_contact). melt_flow advances them inside every flow sub-step,
// right after the fluid's drift, so the melt and the grains it pushes exchange momentum at the
// flow rate: a melt force averaged over a thermal step and held over the next one lets a grain
// run ahead of the melt that pushes it, and bounded the thermal step to a fraction of the skin
// per grain move (docs/melt-flow.md).
class FlowSolids {
 public:
  virtual ~FlowSolids() = default;
  // Once per thermal step with melt, the region built, before its first sub-step: which solids
  // move this step and their contact candidates.
  virtual void begin_flow(core::SimulationState& s) = 0;
  // Advance the moving solids by dt under the melt's force on their wall rows at the sub-step's
  // start (block mass * a of the wall rows) and their contacts; their particles' positions and
  // velocities go to the store and to the block's wall rows. Returns the largest distance a
  // moving particle went [m] (the region's rebuild criterion counts it).
  virtual double advance_with_flow(core::SimulationState& s, FlowRegion& region, double dt_s) = 0;
};

// Forces that act on the melt at the flow rate (surface_tension). melt_flow calls the published
// hook at every evaluation of the momentum rates -- after each sub-step's drift and before the
// first -- on the region's current positions: a capillary force changes with the surface over a
// few flow sub-steps, so holding it over a thermal step (as recoil's force is) would not do.
class FlowForces {
 public:
  virtual ~FlowForces() = default;
  // Add the force / mass of every fluid row to the block's ext_a (melt_flow has reset it to the
  // force held over the thermal step); the pair list is current.
  virtual void add_accelerations(const core::SimulationState& s, FlowRegion& region) = 0;
  // The hook's bound on the next sub-step from its last evaluation [s] (infinity: none).
  virtual double sub_step_bound_s() const = 0;
  // melt_flow took a sub-step; `limited`: the hook's bound set its length.
  virtual void count_sub_step(bool limited) = 0;
};

}  // namespace lpbf::sph
