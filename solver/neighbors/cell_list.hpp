#pragma once
// Neighbour search: a cell-linked list (cells of side >= the search radius, particles counting-
// sorted by linear cell index) and the pair lists built from it (CSR: one row per particle,
// columns in the scan order of the neighbouring cells, self excluded). Particles are stored in cell order (apply cell_order() to
// the ParticleStore once), so a row's neighbours are close in memory.
//
// Frozen geometry builds the pairs once; moving geometry uses a VerletList kept on reference
// positions: each particle has its own reference (where its row was last searched), and the list
// holds every pair whose references are closer than radius + skin. While every particle stays
// within skin / 2 of its own reference the list holds every pair within radius at the current
// positions; an update re-searches only the particles past skin / 2 (VerletList::update). Rebuilds
// reuse the arrays' capacity (no allocation in the time loop unless the pair count grows past the
// reserve). OpenMP over particles.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace lpbf::neighbors {

struct Positions {
  const double* x;
  const double* y;
  const double* z;
  std::size_t n;
};

// Axis-aligned box the particles live in. Periodic axes (x, y only) wrap with the minimum-image
// convention; their length must hold at least 3 cells of the search radius.
struct Box {
  double lo[3] = {0, 0, 0};
  double hi[3] = {0, 0, 0};
  bool periodic[3] = {false, false, false};
  double length(int axis) const { return hi[axis] - lo[axis]; }
  // Minimum-image separation component along `axis`.
  double wrap(int axis, double d) const {
    if (!periodic[axis]) return d;
    const double L = length(axis);
    if (d > 0.5 * L) return d - L;
    if (d < -0.5 * L) return d + L;
    return d;
  }
};

// Bounding box of the particles, padded by `pad` (non-periodic).
Box bounding_box(const Positions& p, double pad);

// Cells of side >= cell_m over a box, linear index (z * dims_y + y) * dims_x + x; periodic
// sides wrap. The indexing CellGrid sorts by, and that of grids which rebin particles one by one.
struct CellIndex {
  Box box;
  double inv_cell[3] = {0, 0, 0};
  long dims[3] = {1, 1, 1};
  // Throws if a periodic axis holds fewer than 2 reach + 1 cells.
  void set(const Box& b, double cell_m, int reach);
  long coord(int axis, double v) const;
  std::size_t cell(double x, double y, double z) const;
  std::size_t cells() const { return static_cast<std::size_t>(dims[0] * dims[1] * dims[2]); }
  // Call f(cell) for every cell within `reach` of the cell of (x, y, z) (each once).
  template <class F>
  void for_each_cell(double x, double y, double z, int reach, F&& f) const;
};

class CellGrid {
 public:
  // Counting sort of the particles into cells of side >= cell_m over `box`. `reach`: how many
  // cells either side runs() covers (1: cells of the search radius; 2: half-size cells, which
  // scan 15.6 r^3 instead of 27 r^3 around each particle).
  void build(const Positions& p, double cell_m, const Box& box, int reach = 1);
  // order()[k] = particle in sorted slot k; cells are contiguous ranges of slots.
  const std::vector<std::uint32_t>& order() const { return order_; }
  std::size_t cells() const { return cell_start_.empty() ? 0 : cell_start_.size() - 1; }
  long dims(int axis) const { return idx_.dims[axis]; }
  std::size_t cell_of(double x, double y, double z) const;

  // Call f(j) for every particle j in the cells within `reach` of the cell of (x, y, z) (the
  // particle there included).
  template <class F>
  void for_each_candidate(double x, double y, double z, F&& f) const;

  // The (2 reach + 1)^3-cell neighbourhood as contiguous runs of sorted slots: for each (y, z)
  // row, the slots of cells x-reach..x+reach, with the image shift to add to those particles'
  // coordinates (non-zero across a periodic side). Returns the number of runs (<= kMaxRuns).
  static constexpr int kMaxRuns = 50;
  struct Run {
    std::uint32_t begin, end;
    double shift[3];
  };
  int runs(double x, double y, double z, Run* out) const;
  // Coordinates in slot order (copied at build, for contiguous scans).
  const double* sorted(int axis) const { return sorted_[axis].data(); }

 private:
  CellIndex idx_;
  int reach_ = 1;
  std::vector<std::uint32_t> cell_start_, order_, cell_id_, fill_;
  std::vector<double> sorted_[3];
};

// Permutation that puts the particles in cell order (new i <- old order[i]); cell side `cell_m`.
std::vector<std::uint32_t> cell_order(const Positions& p, double cell_m, const Box& box);
// Permutation along the Morton (Z-order) curve over cells of side `cell_m` (within a cell,
// index order): a row's neighbours then lie in a few short index ranges on every axis, where
// the linear cell index puts the z-neighbours of a particle a whole xy-layer away.
std::vector<std::uint32_t> morton_order(const Positions& p, double cell_m, const Box& box);

// CSR, compact (row a is col[row_start[a], row_start[a + 1])) or, with row_end, in slots: row a
// is col[row_start[a], row_end[a]), each row in a slot of its own with room to grow, slots in any
// order, entries between slots unused (a VerletList updates its rows in place). Walk a row as
// [row_start[a], ends()[a]), which serves both.
struct PairList {
  std::vector<std::size_t> row_start;   // n + 1 (slots: row_start[n] = col.size())
  std::vector<std::size_t> row_end;     // empty (compact), or n
  std::vector<std::uint32_t> col;       // neighbour ids, in cell-scan order within a row
  std::size_t slotted_pairs = 0;        // stored pairs when in slots
  std::size_t rows() const { return row_start.empty() ? 0 : row_start.size() - 1; }
  const std::size_t* ends() const { return row_end.empty() ? row_start.data() + 1 : row_end.data(); }
  std::size_t nnz() const { return !row_end.empty() ? slotted_pairs : row_start.empty() ? 0 : row_start.back(); }
};

// Optional pair filter: particles of different groups (grains) are neighbours only within
// `cross_radius` (contact), particles of the same group within the full radius.
struct GroupFilter {
  const std::int32_t* group = nullptr;   // nullptr: no filter
  double cross_radius = 0.0;
};

// Every pair (i, j != i) closer than `radius` (minimum image on periodic axes).
void build_pairs(const Positions& p, double radius, const Box& box, CellGrid& scratch, PairList& out,
                 const GroupFilter& filter = {});

class VerletList {
 public:
  // The rows an update searches again once some particle is more than skin / 2 from its
  // reference: `past_half_skin`, only those particles (the others keep their reference and their
  // row); `moved`, every particle whose position changed at all since its reference (the list is
  // then the pair set within radius + skin of the current positions after every update, at a
  // cost that scales with everything moving; kept as the benchmarks' baseline).
  enum class Research { past_half_skin, moved };
  VerletList(double radius, double skin, Research research = Research::past_half_skin)
      : radius_(radius), skin_(skin), research_(research) {}
  // Rebuild if needed (first call, or a particle moved more than skin/2 from its reference).
  // Returns true if rebuilt. Without a group filter the rebuild is partial while at most a
  // quarter of the particles are to be searched: their references move to their current
  // positions, their rows are searched afresh against every other particle's reference, every
  // other row keeps its pairs with unsearched particles and gains the searched ones now in reach
  // (the mirror of their fresh rows, so the list stays symmetric). Afterwards the list is exactly
  // the pairs within radius + skin at the reference positions (row order may differ), which holds
  // every pair within radius at the current positions: a droplet in flight re-searches its own
  // rows, not the whole melt pool drifting below skin / 2.
  bool update(const Positions& p, const Box& box, const GroupFilter& filter = {});
  const PairList& pairs() const { return pairs_; }
  double radius() const { return radius_; }
  double skin() const { return skin_; }
  std::size_t rebuilds() const { return rebuilds_; }
  std::size_t partial_rebuilds() const { return partial_rebuilds_; }
  // The last update that rebuilt: partial, and the rows it searched (every pair it added has an
  // end among them); a full build searched every row.
  bool last_partial() const { return last_partial_; }
  const std::vector<std::uint32_t>& searched() const { return moved_ids_; }
  // Rows searched by all updates so far (a full build counts every particle).
  std::size_t rows_searched() const { return rows_searched_; }
  // `past_half_skin`: rows moved to a roomier slot, and layouts of every row afresh (each full
  // build, and whenever abandoned slots pass an eighth of the array).
  std::size_t slot_moves() const { return slot_moves_; }
  std::size_t layouts() const { return layouts_; }
  // Reference position of every particle along `axis` (valid after the first update).
  const double* reference(int axis) const { return axis == 0 ? x0_.data() : axis == 1 ? y0_.data() : z0_.data(); }
  // A per-pair array the list keeps aligned with its pairs (a cache of something computed per
  // pair): a partial rebuild moves each kept pair's value with it, a pair new to the list gets
  // NaN, a full build sets every value to NaN. A kept pair may have an end that moved (within
  // skin / 2 of its reference): the list does not say so, the cache's owner must compare
  // positions itself. nullptr detaches.
  void carry(std::vector<float>* values);

 private:
  // The searched particles' rows (moved_ids_, flags kSearched, their old neighbours kTouched):
  // references moved, rows searched again at the references, mirrored into the other rows.
  void search_moved(const Positions& p, const Box& box);
  // Past the search, `moved` policy: every row rewritten into a new compact CSR.
  void splice_compact();
  // Past the search, `past_half_skin` policy: the rows changed in place in their slots.
  void patch_slots();
  // Copy the list (compact or in slots) into fresh slots with room to grow, dropping the unused
  // entries between them.
  void lay_out_slots();
  // Move row a to a new slot at the end of col with room for `need` pairs (its pairs and
  // carried values kept when `keep`).
  void relocate(std::uint32_t a, std::size_t need, bool keep);
  double radius_, skin_;
  Research research_;
  PairList pairs_, moved_rows_;
  std::vector<std::uint32_t> col_next_, moved_ids_, extra_fill_;
  std::vector<float>* carried_ = nullptr;
  std::vector<float> carried_next_;
  std::vector<std::size_t> row_len_, row_start_next_;
  // Per particle: kKept, kSearched (re-searched by this update) or kTouched (keeps its row but
  // loses the pairs with searched particles).
  enum : std::uint8_t { kKept = 0, kSearched = 1, kTouched = 2 };
  std::vector<std::uint8_t> moved_;
  std::vector<std::uint32_t> touched_ids_;
  std::vector<std::uint32_t> slot_cap_;   // slots: room of each row's slot
  std::size_t unused_ = 0;                // slots: entries of col in no slot
  CellGrid grid_;
  std::vector<double> x0_, y0_, z0_;
  std::size_t rebuilds_ = 0, partial_rebuilds_ = 0, rows_searched_ = 0, slot_moves_ = 0, layouts_ = 0;
  bool last_partial_ = false;
};

template <class F>
void CellIndex::for_each_cell(double x, double y, double z, int reach, F&& f) const {
  const long c[3] = {coord(0, x), coord(1, y), coord(2, z)};
  long lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    if (box.periodic[a]) {
      lo[a] = c[a] - reach;
      hi[a] = c[a] + reach;
    } else {
      lo[a] = c[a] > reach ? c[a] - reach : 0;
      hi[a] = c[a] + reach < dims[a] ? c[a] + reach : dims[a] - 1;
    }
  }
  for (long iz = lo[2]; iz <= hi[2]; ++iz) {
    const long wz = (iz + dims[2]) % dims[2];
    for (long iy = lo[1]; iy <= hi[1]; ++iy) {
      const long wy = (iy + dims[1]) % dims[1];
      for (long ix = lo[0]; ix <= hi[0]; ++ix) {
        const long wx = (ix + dims[0]) % dims[0];
        f(static_cast<std::size_t>((wz * dims[1] + wy) * dims[0] + wx));
      }
    }
  }
}

template <class F>
void CellGrid::for_each_candidate(double x, double y, double z, F&& f) const {
  idx_.for_each_cell(x, y, z, reach_, [&](std::size_t cell) {
    for (std::uint32_t s = cell_start_[cell]; s < cell_start_[cell + 1]; ++s) f(order_[s]);
  });
}

}  // namespace lpbf::neighbors
