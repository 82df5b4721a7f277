#include "solver/neighbors/cell_list.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/core.h>

#include "solver/base/parallel.hpp"
#include "solver/base/error.hpp"

namespace lpbf::neighbors {

Box bounding_box(const Positions& p, double pad) {
  Box b;
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = std::numeric_limits<double>::max();
    b.hi[a] = std::numeric_limits<double>::lowest();
  }
  const double* c[3] = {p.x, p.y, p.z};
  for (std::size_t i = 0; i < p.n; ++i)
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = std::min(b.lo[a], c[a][i]);
      b.hi[a] = std::max(b.hi[a], c[a][i]);
    }
  for (int a = 0; a < 3; ++a) {
    if (p.n == 0) b.lo[a] = b.hi[a] = 0.0;
    b.lo[a] -= pad;
    b.hi[a] += pad;
  }
  return b;
}

void CellIndex::set(const Box& b, double cell_m, int reach) {
  box = b;
  for (int a = 0; a < 3; ++a) {
    const double L = b.length(a);
    long d = std::max(1L, static_cast<long>(std::floor(L / cell_m)));
    if (b.periodic[a] && d < 2 * reach + 1)
      throw Error(fmt::format("periodic axis {} of length {:g} m is shorter than 3 neighbour-search radii ({:g} m)",
                              "xyz"[a], L, (2 * reach + 1) * cell_m));
    // Bound the cell count: a box much larger than the particle cloud only wastes cells.
    dims[a] = std::min(d, 1L << 20);
    inv_cell[a] = static_cast<double>(dims[a]) / std::max(L, 1e-300);
  }
}

long CellIndex::coord(int axis, double v) const {
  const long c = static_cast<long>(std::floor((v - box.lo[axis]) * inv_cell[axis]));
  if (box.periodic[axis]) return ((c % dims[axis]) + dims[axis]) % dims[axis];
  return std::clamp(c, 0L, dims[axis] - 1);
}

std::size_t CellIndex::cell(double x, double y, double z) const {
  return static_cast<std::size_t>((coord(2, z) * dims[1] + coord(1, y)) * dims[0] + coord(0, x));
}

std::size_t CellGrid::cell_of(double x, double y, double z) const { return idx_.cell(x, y, z); }

void CellGrid::build(const Positions& p, double cell_m, const Box& box, int reach) {
  idx_.set(box, cell_m, reach);
  reach_ = reach;
  const std::size_t ncell = idx_.cells();
  cell_start_.assign(ncell + 1, 0);
  cell_id_.resize(p.n);
  order_.resize(p.n);
  for (std::size_t i = 0; i < p.n; ++i) {
    const std::size_t c = cell_of(p.x[i], p.y[i], p.z[i]);
    cell_id_[i] = static_cast<std::uint32_t>(c);
    ++cell_start_[c + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  // Stable: within a cell, particles keep their index order.
  for (std::size_t i = 0; i < p.n; ++i) order_[fill_[cell_id_[i]]++] = static_cast<std::uint32_t>(i);
  const double* c[3] = {p.x, p.y, p.z};
  for (int a = 0; a < 3; ++a) {
    sorted_[a].resize(p.n);
    for (std::size_t k = 0; k < p.n; ++k) sorted_[a][k] = c[a][order_[k]];
  }
}

int CellGrid::runs(double x, double y, double z, Run* out) const {
  const long c[3] = {idx_.coord(0, x), idx_.coord(1, y), idx_.coord(2, z)};
  const long R = reach_;
  int n = 0;
  for (long dz = -R; dz <= R; ++dz) {
    long iz = c[2] + dz;
    double sz = 0.0;
    if (iz < 0 || iz >= idx_.dims[2]) {
      if (!idx_.box.periodic[2]) continue;
      sz = iz < 0 ? -idx_.box.length(2) : idx_.box.length(2);
      iz = (iz + idx_.dims[2]) % idx_.dims[2];
    }
    for (long dy = -R; dy <= R; ++dy) {
      long iy = c[1] + dy;
      double sy = 0.0;
      if (iy < 0 || iy >= idx_.dims[1]) {
        if (!idx_.box.periodic[1]) continue;
        sy = iy < 0 ? -idx_.box.length(1) : idx_.box.length(1);
        iy = (iy + idx_.dims[1]) % idx_.dims[1];
      }
      const std::size_t row = static_cast<std::size_t>((iz * idx_.dims[1] + iy) * idx_.dims[0]);
      long x0 = c[0] - R, x1 = c[0] + R;
      if (idx_.box.periodic[0]) {
        // The part inside [0, dims) plus the wrapped cells at either end.
        if (x0 < 0) {
          out[n++] = {cell_start_[row + idx_.dims[0] + x0], cell_start_[row + idx_.dims[0]], {-idx_.box.length(0), sy, sz}};
          x0 = 0;
        }
        if (x1 >= idx_.dims[0]) {
          out[n++] = {cell_start_[row], cell_start_[row + x1 - idx_.dims[0] + 1], {idx_.box.length(0), sy, sz}};
          x1 = idx_.dims[0] - 1;
        }
      } else {
        x0 = std::max(x0, 0L);
        x1 = std::min(x1, idx_.dims[0] - 1);
      }
      out[n++] = {cell_start_[row + x0], cell_start_[row + x1 + 1], {0.0, sy, sz}};
    }
  }
  return n;
}

std::vector<std::uint32_t> cell_order(const Positions& p, double cell_m, const Box& box) {
  CellGrid g;
  g.build(p, cell_m, box);
  return g.order();
}

namespace {
// Bits of a 21-bit integer spread to every third bit of a 63-bit word.
std::uint64_t spread3(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}
}  // namespace

std::vector<std::uint32_t> morton_order(const Positions& p, double cell_m, const Box& box) {
  std::vector<std::uint64_t> code(p.n);
  const double* c[3] = {p.x, p.y, p.z};
  for (std::size_t i = 0; i < p.n; ++i) {
    std::uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const double cell = std::floor((c[a][i] - box.lo[a]) / cell_m);
      key |= spread3(static_cast<std::uint64_t>(std::clamp(cell, 0.0, double(0x1fffff)))) << a;
    }
    code[i] = key;
  }
  std::vector<std::uint32_t> order(p.n);
  for (std::size_t i = 0; i < p.n; ++i) order[i] = static_cast<std::uint32_t>(i);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t i, std::uint32_t j) { return code[i] < code[j]; });
  return order;
}

namespace {
// Two passes over the rows `ids` (nullptr: every particle 0..nrows-1): count, then fill, each
// row the neighbours closer than `radius` found by scanning the contiguous slot runs of `grid`.
void search_rows(const Positions& p, double radius, const CellGrid& grid, const GroupFilter& filter,
                 const std::uint32_t* ids, std::size_t nrows, PairList& out) {
  const double R2 = radius * radius;
  const double C2 = filter.cross_radius * filter.cross_radius;
  const std::int32_t* group = filter.group;
  const double* sx = grid.sorted(0);
  const double* sy = grid.sorted(1);
  const double* sz = grid.sorted(2);
  const std::uint32_t* order = grid.order().data();
  const auto scan = [&](std::size_t i, auto&& emit) {
    CellGrid::Run run[CellGrid::kMaxRuns];
    const int nr = grid.runs(p.x[i], p.y[i], p.z[i], run);
    const double xi = p.x[i], yi = p.y[i], zi = p.z[i];
    for (int r = 0; r < nr; ++r) {
      const double ox = xi - run[r].shift[0], oy = yi - run[r].shift[1], oz = zi - run[r].shift[2];
      for (std::uint32_t t = run[r].begin; t < run[r].end; ++t) {
        const double dx = ox - sx[t], dy = oy - sy[t], dz = oz - sz[t];
        const double r2 = dx * dx + dy * dy + dz * dz;
        if (r2 >= R2 || order[t] == i) continue;
        if (group && group[i] != group[order[t]] && r2 > C2) continue;
        emit(t);
      }
    }
  };
  const auto id = [&](std::size_t k) -> std::size_t { return ids ? ids[k] : k; };
  out.row_end.clear();
  out.row_start.resize(nrows + 1);
  out.row_start[0] = 0;
#pragma omp parallel for schedule(dynamic, 2048) if (nrows >= kParallelMin)
  for (std::size_t k = 0; k < nrows; ++k) {
    std::size_t count = 0;
    scan(id(k), [&](std::uint32_t) { ++count; });
    out.row_start[k + 1] = count;
  }
  for (std::size_t k = 0; k < nrows; ++k) out.row_start[k + 1] += out.row_start[k];
  if (out.col.capacity() < out.row_start[nrows]) out.col.reserve(out.row_start[nrows] + out.row_start[nrows] / 4);
  out.col.resize(out.row_start[nrows]);
#pragma omp parallel for schedule(dynamic, 2048) if (nrows >= kParallelMin)
  for (std::size_t k = 0; k < nrows; ++k) {
    std::uint32_t* c = out.col.data() + out.row_start[k];
    std::size_t m = 0;
    scan(id(k), [&](std::uint32_t t) { c[m++] = order[t]; });
  }
}
}  // namespace

void build_pairs(const Positions& p, double radius, const Box& box, CellGrid& grid, PairList& out,
                 const GroupFilter& filter) {
  grid.build(p, 0.5 * radius, box, 2);
  search_rows(p, radius, grid, filter, nullptr, p.n, out);
}

bool VerletList::update(const Positions& p, const Box& box, const GroupFilter& filter) {
  bool full = x0_.size() != p.n;
  std::size_t nsearch = p.n;
  if (!full) {
    // A particle past skin / 2 of its reference triggers the update; which particles it searches
    // again depends on the policy (past skin / 2, or moved at all).
    const double half_skin2 = 0.25 * skin_ * skin_;
    const bool moved_at_all = research_ == Research::moved;
    moved_.resize(p.n);
    std::size_t past = 0;
    nsearch = 0;
#pragma omp parallel for reduction(+ : past, nsearch) if (p.n >= kParallelMin)
    for (std::size_t i = 0; i < p.n; ++i) {
      const double dx = box.wrap(0, p.x[i] - x0_[i]), dy = box.wrap(1, p.y[i] - y0_[i]), dz = p.z[i] - z0_[i];
      const bool beyond = dx * dx + dy * dy + dz * dz > half_skin2;
      const bool search = moved_at_all ? p.x[i] != x0_[i] || p.y[i] != y0_[i] || p.z[i] != z0_[i] : beyond;
      moved_[i] = search ? kSearched : kKept;
      past += beyond;
      nsearch += search;
    }
    if (past == 0) return false;
    // Past a quarter of the particles the full search is as cheap as patching the rows.
    full = filter.group != nullptr || 4 * nsearch > p.n;
  }
  ++rebuilds_;
  if (full) {
    GroupFilter f = filter;
    f.cross_radius += skin_;
    build_pairs(p, radius_ + skin_, box, grid_, pairs_, f);
    if (carried_) carried_->assign(pairs_.nnz(), std::numeric_limits<float>::quiet_NaN());
    if (research_ == Research::past_half_skin) lay_out_slots();
    x0_.assign(p.x, p.x + p.n);
    y0_.assign(p.y, p.y + p.n);
    z0_.assign(p.z, p.z + p.n);
    rows_searched_ += p.n;
    last_partial_ = false;
  } else {
    search_moved(p, box);
    if (research_ == Research::moved)
      splice_compact();
    else
      patch_slots();
    ++partial_rebuilds_;
    rows_searched_ += nsearch;
    last_partial_ = true;
  }
  return true;
}

void VerletList::carry(std::vector<float>* values) {
  carried_ = values;
  if (carried_) carried_->assign(pairs_.col.size(), std::numeric_limits<float>::quiet_NaN());
}

void VerletList::search_moved(const Positions& p, const Box& box) {
  const std::size_t n = p.n;
  moved_ids_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (moved_[i] == kSearched) moved_ids_.push_back(static_cast<std::uint32_t>(i));
  // The searched particles' old neighbours lose a pair each (the list is symmetric): only their
  // rows need filtering, every other unsearched row stays as it is.
  const PairList& old = pairs_;
  const std::size_t* end = old.ends();
  touched_ids_.clear();
  for (const std::uint32_t b : moved_ids_) {
    x0_[b] = p.x[b];
    y0_[b] = p.y[b];
    z0_[b] = p.z[b];
    for (std::size_t j = old.row_start[b]; j < end[b]; ++j)
      if (moved_[old.col[j]] == kKept) {
        moved_[old.col[j]] = kTouched;
        touched_ids_.push_back(old.col[j]);
      }
  }
  const double R = radius_ + skin_;
  const Positions ref{x0_.data(), y0_.data(), z0_.data(), n};
  grid_.build(ref, 0.5 * R, box, 2);
  search_rows(ref, R, grid_, {}, moved_ids_.data(), moved_ids_.size(), moved_rows_);
}

void VerletList::splice_compact() {
  const std::size_t n = moved_.size();
  // New row lengths: a searched row is its fresh search; any other row keeps its pairs with
  // unsearched particles (their references did not change) and gains every searched particle
  // whose fresh row holds it — the mirror of the search.
  const PairList& old = pairs_;
  const std::uint8_t* flag = moved_.data();
  std::vector<std::size_t>& len = row_len_;
  len.resize(n);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t a = 0; a < n; ++a) {
    std::size_t keep = 0;
    if (flag[a] == kKept) {
      keep = old.row_start[a + 1] - old.row_start[a];
    } else if (flag[a] == kTouched) {
      for (std::size_t j = old.row_start[a]; j < old.row_start[a + 1]; ++j) keep += flag[old.col[j]] != kSearched;
    }
    len[a] = keep;
  }
  for (std::size_t k = 0; k < moved_ids_.size(); ++k) {
    len[moved_ids_[k]] = moved_rows_.row_start[k + 1] - moved_rows_.row_start[k];
    for (std::size_t j = moved_rows_.row_start[k]; j < moved_rows_.row_start[k + 1]; ++j)
      len[moved_rows_.col[j]] += flag[moved_rows_.col[j]] != kSearched;
  }
  std::vector<std::size_t>& start = row_start_next_;
  start.resize(n + 1);
  start[0] = 0;
  for (std::size_t a = 0; a < n; ++a) start[a + 1] = start[a] + len[a];
  if (col_next_.capacity() < start[n]) col_next_.reserve(start[n] + start[n] / 4);
  col_next_.resize(start[n]);
  extra_fill_.resize(n);
  constexpr float stale = std::numeric_limits<float>::quiet_NaN();
  if (carried_) {
    if (carried_next_.capacity() < start[n]) carried_next_.reserve(col_next_.capacity());
    carried_next_.resize(start[n]);
  }
  const float* carried_old = carried_ ? carried_->data() : nullptr;
  float* carried_new = carried_ ? carried_next_.data() : nullptr;
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t a = 0; a < n; ++a) {
    if (flag[a] == kSearched) continue;
    const std::size_t b0 = old.row_start[a], b1 = old.row_start[a + 1];
    std::size_t m = start[a];
    if (flag[a] == kKept) {
      std::copy(old.col.data() + b0, old.col.data() + b1, col_next_.data() + m);
      if (carried_new) std::copy(carried_old + b0, carried_old + b1, carried_new + m);
      m += b1 - b0;
    } else {
      for (std::size_t j = b0; j < b1; ++j)
        if (flag[old.col[j]] != kSearched) {
          if (carried_new) carried_new[m] = carried_old[j];
          col_next_[m++] = old.col[j];
        }
    }
    extra_fill_[a] = static_cast<std::uint32_t>(m - start[a]);
  }
  for (std::size_t k = 0; k < moved_ids_.size(); ++k) {
    const std::uint32_t b = moved_ids_[k];
    std::size_t m = start[b];
    for (std::size_t j = moved_rows_.row_start[k]; j < moved_rows_.row_start[k + 1]; ++j) {
      const std::uint32_t a = moved_rows_.col[j];
      if (carried_new) carried_new[m] = stale;   // every pair with a searched end is new to the list
      col_next_[m++] = a;
      if (flag[a] != kSearched) {
        const std::size_t e = start[a] + extra_fill_[a]++;
        if (carried_new) carried_new[e] = stale;
        col_next_[e] = b;
      }
    }
  }
  pairs_.col.swap(col_next_);
  pairs_.row_start.swap(start);
  if (carried_) carried_->swap(carried_next_);
}

namespace {
// Room a slot leaves a row of `len` pairs to grow: a drifting melt pool changes a row by a few
// pairs, a row that outgrew its slot moves to a roomier one.
std::size_t slot_room(std::size_t len) { return len + len / 16 + 4; }
std::size_t grown_room(std::size_t len) { return len + len / 4 + 8; }
}  // namespace

void VerletList::lay_out_slots() {
  const PairList& old = pairs_;
  const std::size_t n = old.rows();
  const std::size_t* end = old.ends();
  std::vector<std::size_t>& start = row_start_next_;
  start.resize(n + 1);
  start[0] = 0;
  slot_cap_.resize(n);
  std::size_t live = 0;
  for (std::size_t a = 0; a < n; ++a) {
    const std::size_t len = end[a] - old.row_start[a];
    live += len;
    slot_cap_[a] = static_cast<std::uint32_t>(slot_room(len));
    start[a + 1] = start[a] + slot_cap_[a];
  }
  // Spare capacity for the slots of rows that outgrow theirs (they move to the end).
  const std::size_t size = start[n], spare = size / 8;
  if (col_next_.capacity() < size) col_next_.reserve(size + spare);
  col_next_.resize(size);
  if (carried_) {
    if (carried_next_.capacity() < size) carried_next_.reserve(size + spare);
    carried_next_.resize(size);
  }
  row_len_.resize(n);   // the new row ends
  const float* carried_old = carried_ ? carried_->data() : nullptr;
  float* carried_new = carried_ ? carried_next_.data() : nullptr;
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t a = 0; a < n; ++a) {
    const std::size_t b0 = old.row_start[a], b1 = end[a];
    std::copy(old.col.data() + b0, old.col.data() + b1, col_next_.data() + start[a]);
    if (carried_new) std::copy(carried_old + b0, carried_old + b1, carried_new + start[a]);
    row_len_[a] = start[a] + (b1 - b0);
  }
  pairs_.col.swap(col_next_);
  pairs_.row_start.swap(start);
  pairs_.row_end.swap(row_len_);
  pairs_.slotted_pairs = live;
  if (carried_) carried_->swap(carried_next_);
  unused_ = 0;
  ++layouts_;
}

void VerletList::relocate(std::uint32_t a, std::size_t need, bool keep) {
  std::vector<std::uint32_t>& col = pairs_.col;
  const std::size_t room = grown_room(need), at = col.size();
  // Grow by an eighth, not the vector's doubling: the list is the largest array of the run.
  if (col.capacity() < at + room) col.reserve(at + room + at / 8);
  col.resize(at + room);
  if (carried_) {
    if (carried_->capacity() < at + room) carried_->reserve(col.capacity());
    carried_->resize(at + room);
  }
  const std::size_t b0 = pairs_.row_start[a], b1 = keep ? pairs_.row_end[a] : b0;
  std::copy(col.data() + b0, col.data() + b1, col.data() + at);
  if (carried_) std::copy(carried_->data() + b0, carried_->data() + b1, carried_->data() + at);
  unused_ += slot_cap_[a];
  pairs_.row_start[a] = at;
  pairs_.row_end[a] = at + (b1 - b0);
  pairs_.row_start.back() = col.size();
  slot_cap_[a] = static_cast<std::uint32_t>(room);
  ++slot_moves_;
}

void VerletList::patch_slots() {
  constexpr float stale = std::numeric_limits<float>::quiet_NaN();
  const std::uint8_t* flag = moved_.data();
  std::size_t* rs = pairs_.row_start.data();
  std::size_t* re = pairs_.row_end.data();
  // The touched rows drop their pairs with searched particles, in place (kept pairs keep their
  // carried value).
  std::uint32_t* col = pairs_.col.data();
  float* w = carried_ ? carried_->data() : nullptr;
  const std::uint32_t* touched = touched_ids_.data();
  const std::size_t ntouched = touched_ids_.size();
  std::size_t removed = 0;
#pragma omp parallel for schedule(static) reduction(+ : removed) if (ntouched >= kParallelMin)
  for (std::size_t t = 0; t < ntouched; ++t) {
    const std::uint32_t a = touched[t];
    std::size_t m = rs[a];
    for (std::size_t j = rs[a]; j < re[a]; ++j)
      if (flag[col[j]] != kSearched) {
        if (w) w[m] = w[j];
        col[m++] = col[j];
      }
    removed += re[a] - m;
    re[a] = m;
  }
  std::size_t live = pairs_.slotted_pairs - removed;
  // The searched rows take their fresh search (every pair with a searched end is new to the
  // list), then the others gain their mirror. Serial: a row that outgrows its slot moves to the
  // end of col. Few rows, ~100 pairs each.
  for (std::size_t k = 0; k < moved_ids_.size(); ++k) {
    const std::uint32_t b = moved_ids_[k];
    const std::size_t f0 = moved_rows_.row_start[k], need = moved_rows_.row_start[k + 1] - f0;
    live += need;
    live -= pairs_.row_end[b] - pairs_.row_start[b];
    if (need > slot_cap_[b]) relocate(b, need, false);
    const std::size_t at = pairs_.row_start[b];
    std::copy(moved_rows_.col.data() + f0, moved_rows_.col.data() + f0 + need, pairs_.col.data() + at);
    if (carried_) std::fill(carried_->data() + at, carried_->data() + at + need, stale);
    pairs_.row_end[b] = at + need;
  }
  for (std::size_t k = 0; k < moved_ids_.size(); ++k) {
    const std::uint32_t b = moved_ids_[k];
    for (std::size_t j = moved_rows_.row_start[k]; j < moved_rows_.row_start[k + 1]; ++j) {
      const std::uint32_t a = moved_rows_.col[j];
      if (flag[a] == kSearched) continue;
      const std::size_t len = pairs_.row_end[a] - pairs_.row_start[a];
      if (len == slot_cap_[a]) relocate(a, len + 1, true);
      const std::size_t e = pairs_.row_end[a]++;
      pairs_.col[e] = b;
      if (carried_) (*carried_)[e] = stale;
      ++live;
    }
  }
  pairs_.slotted_pairs = live;
  // Abandoned slots past an eighth of the array: lay the rows out afresh.
  if (unused_ > pairs_.col.size() / 8) lay_out_slots();
}

}  // namespace lpbf::neighbors
