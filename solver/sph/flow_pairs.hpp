#pragma once
// The rows and pairs of melt_flow's region (flow_region.hpp): the fluid particles, every solid
// within `radius` (kernel support + skin) of one of them at the current positions (the walls),
// and the pairs within `radius` between them except wall-wall pairs, as a compact CSR with the
// fluid rows first (ascending particle index), then the walls (ascending particle index).
//
// Two ways to the same rows and pair sets (the order of a row's columns differs):
//  * RegionRebuild: from scratch, a cell grid over every particle, the walls gathered around
//    every fluid particle, a pair search of the whole block;
//  * RegionUpdates: a list kept between calls on per-particle reference positions (as
//    neighbors::VerletList keeps the conduction's), holding every non-wall-wall pair whose
//    references are closer than radius + skin. A call re-searches only the particles that
//    melted, came into reach or passed skin / 2 of their reference, patches the other rows in
//    place, and filters the list at `radius` on the current positions into the compact CSR: its
//    search work scales with what changed, the filter with the block's pairs (a pass over
//    memory, no search). Solids outside the list are found through a cell grid over every
//    particle kept up to date move by move (built once; again only when solids outside the
//    list may have moved more than skin / 2, which add_solid_motion counts).
#include <cstdint>
#include <vector>

#include "solver/neighbors/cell_list.hpp"

namespace lpbf::sph {

// The particle store as the region reads it.
struct RegionSource {
  const double* x;
  const double* y;
  const double* z;
  const std::int32_t* grain;   // core::kLiquidGrain: flowing; core::kDepartedGrain: out of the flow; else solid
  std::size_t n;
};

// The region's rows: global[row] = particle, rows [0, n_fluid) fluid; pairs over rows.
struct RegionRows {
  std::vector<std::uint32_t>& global;
  std::size_t& n_fluid;
  neighbors::PairList& pairs;
};

class RegionRebuild {
 public:
  // `fluid`: the flowing particles, ascending.
  void build(const RegionSource& p, const neighbors::Box& box, const std::vector<std::uint32_t>& fluid, double radius_m,
             RegionRows out);

 private:
  neighbors::CellGrid grid_, block_grid_;
  std::vector<std::uint8_t> mark_;
  std::vector<double> x_, y_, z_;
};

class RegionUpdates {
 public:
  RegionUpdates(double radius_m, double skin_m) : radius_(radius_m), skin_(skin_m) {}
  // Bring the rows up to date with the store. `fluid`: the flowing particles, ascending; every
  // other particle of the list is a wall while its grain id says solid, and leaves the list when
  // it says departed. The first call (and one after reset, or after solids outside the list moved
  // more than skin / 2) builds the list afresh.
  // `moved_solids`: every solid moved since the last update, if known; those outside the list
  // are probed where they are now. nullptr: not known, the solids' motion is bounded by
  // add_solid_motion instead (melt_flow: naming every particle of grain_contact's awake grains
  // cost more searches than the fresh builds it saves).
  void update(const RegionSource& p, const neighbors::Box& box, const std::vector<std::uint32_t>& fluid, RegionRows out,
              const std::vector<std::uint32_t>* moved_solids = nullptr);
  // Solids moved by up to `distance_m` (grain_contact); past skin / 2 in all since the last
  // fresh build, the next update without `moved_solids` builds afresh.
  void add_solid_motion(double distance_m) { solid_drift_m_ += distance_m; }
  void reset() { ready_ = false; }
  // The box has room for the cells the updates need (3 per periodic side).
  static bool fits(const neighbors::Box& box, double radius_m, double skin_m);

  std::size_t updates() const { return updates_; }
  std::size_t fresh_builds() const { return fresh_builds_; }
  std::size_t drift_fresh_builds() const { return drift_fresh_builds_; }   // ... of them for add_solid_motion
  std::size_t rows_searched() const { return rows_searched_; }   // all updates (a fresh build: every row)
  std::size_t last_searched() const { return last_searched_; }
  std::size_t members() const { return members_; }               // fluid + solids in the list
  // Particles of the list: for each, its reference and its listed neighbours as particle indices
  // (tests: the list against a search at the references).
  struct Entry {
    std::uint32_t particle;
    bool fluid;
    double x0, y0, z0;
    std::vector<std::uint32_t> neighbours;
  };
  std::vector<Entry> list() const;

 private:
  static constexpr std::uint32_t kNone = 0xffffffffu;
  static constexpr std::uint32_t kOutside = 0x80000000u;   // fresh-row entry: a particle not yet in the list
  enum : std::uint8_t { kKept = 0, kSearched = 1, kTouched = 2 };
  // Every particle binned in cells of side >= (the search radius + the slack a bin may lag its
  // particle by, skin / 2) / kReach, rebinned one by one as particles move; a search scans the
  // cells within kReach (half-size cells: 5^3 cells of r / 2 hold 2.7x fewer candidates than 3^3 of r).
  static constexpr int kReach = 2;
  struct Grid {
    neighbors::CellIndex index;
    std::vector<std::vector<std::uint32_t>> cells;
    std::vector<std::uint32_t> cell_of;   // per particle
    void build(const RegionSource& p, double cell_m, const neighbors::Box& b);
    void move(std::uint32_t i, double x, double y, double z);
  };
  double cell_m() const { return (radius_ + 1.5 * skin_) / kReach; }
  void fresh_start(const RegionSource& p, const neighbors::Box& box);
  std::uint32_t add_member(std::uint32_t particle, bool fluid, const RegionSource& p);
  void remove_member(std::uint32_t s);
  void erase_from(std::uint32_t row, std::uint32_t s);
  // The rows of `ids` searched afresh at their references, in place (a fluid row may meet solids
  // outside the list: entries kOutside | particle).
  void search(const RegionSource& p, const neighbors::Box& box, const std::vector<std::uint32_t>& ids);
  void assemble(const std::vector<std::uint32_t>& fluid, const neighbors::Box& box, RegionRows out);

  double radius_, skin_;
  bool ready_ = false;
  double solid_drift_m_ = 0.0;
  Grid grid_;
  std::vector<std::uint32_t> slot_of_;   // particle -> slot, kNone outside the list
  // Per slot (kNone particle: free).
  std::vector<std::uint32_t> particle_;
  std::vector<std::uint8_t> fluid_, state_, mark_;
  std::vector<double> x0_, y0_, z0_, xc_, yc_, zc_;   // reference and current positions
  std::vector<std::vector<std::uint32_t>> rows_;      // listed neighbours (slots); wall rows: fluid only
  std::vector<std::uint32_t> free_, searched_, searched2_, searched3_, touched_, drop_, frozen_, walls_;
  std::vector<std::int32_t> block_row_;
  std::vector<std::uint32_t> scratch_;
  std::vector<std::size_t> scratch_start_, scratch_len_;
  std::size_t members_ = 0, updates_ = 0, fresh_builds_ = 0, drift_fresh_builds_ = 0, rows_searched_ = 0, last_searched_ = 0;
};

}  // namespace lpbf::sph
