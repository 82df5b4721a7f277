#pragma once
// Bed making, part 1: releasing grains and letting them come to rest.
//
// Release: the grains (drawn from the population) start at rest on a jittered cubic lattice
// of pitch 2 r_bound,max + 10 % of the largest diameter filling a region above the plate
// from the bottom up, each offset randomly within its lattice cell and turned to its random
// orientation. The lattice spacing leaves no overlap; the jitter and the spread of sizes and
// shapes break the lattice order as the grains fall and collide.
//
// Rest: the system is "settled" when the mean kinetic energy per grain is below
// kinetic_energy_rel x (mean grain weight x mean diameter), i.e. grains move by a small
// fraction of their size per free-fall time.
#include <cstdint>

#include "solver/dem/population.hpp"
#include "solver/dem/world.hpp"

namespace lpbf::dem {

struct SettleRule {
  double kinetic_energy_rel = 1e-5;
  double max_time_s = 0.05;  // give up (report unsettled) after this much simulated time
};

struct BuildReport {
  std::size_t released = 0;      // grains put into the system
  std::size_t steps = 0;
  double simulated_s = 0;
  double time_step_s = 0;
  double stiffness_N_per_m = 0;
  bool settled = true;           // every settling phase reached the threshold
  double kinetic_energy_rel = 0; // at the end, in units of the threshold's reference
  std::uint64_t contact_evaluations = 0, narrow_fallbacks = 0;
};

struct ReleaseRegion {
  double x0, x1, y0, y1;  // lateral extent the lattice fills
  double z0;              // lowest lattice plane's bottom (above the plate)
};

// Draws n grains from `spec` with `rng` and places them (see above). Returns the height of
// the top of the lattice.
double release_grains(World& w, const PowderSpec& spec, std::size_t n, const ReleaseRegion& region, Rng& rng,
                      std::int64_t first_id);

// Pitch of the release lattice for grains drawn from spec.
double release_pitch(const PowderSpec& spec);

// Reference energy of the settling threshold: mean grain weight x mean diameter.
double settle_energy_scale(const World& w);

// Steps until settled (not before min_time_s of simulated time from now). Returns whether the
// threshold was reached before settle.max_time_s.
bool settle(World& w, const SettleRule& rule, double min_time_s, BuildReport& report);

// Stiffness from the allowed overlap (physics.md 9.1): k_n = m (v / delta_max)^2 for the
// heaviest grain of the population meeting the plate at speed v, delta_max =
// max_overlap_rel x its equivalent radius. Undamped bound: the damped overlap is smaller.
double stiffness_for_overlap(const PowderSpec& spec, double density_kg_per_m3, double impact_speed_m_per_s,
                             double max_overlap_rel);

// Rain bed: grains released over the tile, settled onto the plate, everything whose centre is
// above the layer height removed, settled again.
struct RainSpec {
  PowderSpec powder;
  double layer_height_m = 50e-6;
  std::uint64_t seed = 1;
  ContactLaw law;              // stiffness_N_per_m = 0: from max_overlap_rel and the drop height
  double max_overlap_rel = 0.01;
  double steps_per_contact = 20;
  double density_kg_per_m3 = 4420;
  SettleRule settle;
  Domain domain;               // the tile: x, y axes (walls or periodic), plate at z = 0
  std::size_t parallel_min_grains = 1000;  // World::set_parallel_min_grains
};

World rain(const RainSpec& spec, BuildReport& report);

}  // namespace lpbf::dem
