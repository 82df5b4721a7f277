#include "solver/neighbors/cell_list.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/core.h>

#include "solver/core/parallel.hpp"
#include "solver/core/error.hpp"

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

long CellGrid::coord(int axis, double v) const {
  const long c = static_cast<long>(std::floor((v - box_.lo[axis]) * inv_cell_[axis]));
  if (box_.periodic[axis]) return ((c % dims_[axis]) + dims_[axis]) % dims_[axis];
  return std::clamp(c, 0L, dims_[axis] - 1);
}

std::size_t CellGrid::cell_of(double x, double y, double z) const {
  return static_cast<std::size_t>((coord(2, z) * dims_[1] + coord(1, y)) * dims_[0] + coord(0, x));
}

void CellGrid::build(const Positions& p, double cell_m, const Box& box, int reach) {
  box_ = box;
  reach_ = reach;
  for (int a = 0; a < 3; ++a) {
    const double L = box.length(a);
    long d = std::max(1L, static_cast<long>(std::floor(L / cell_m)));
    if (box.periodic[a] && d < 2 * reach + 1)
      throw Error(fmt::format("periodic axis {} of length {:g} m is shorter than 3 neighbour-search radii ({:g} m)",
                              "xyz"[a], L, (2 * reach + 1) * cell_m));
    // Bound the cell count: a box much larger than the particle cloud only wastes cells.
    dims_[a] = std::min(d, 1L << 20);
    inv_cell_[a] = static_cast<double>(dims_[a]) / std::max(L, 1e-300);
  }
  const std::size_t ncell = static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]);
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
  const long c[3] = {coord(0, x), coord(1, y), coord(2, z)};
  const long R = reach_;
  int n = 0;
  for (long dz = -R; dz <= R; ++dz) {
    long iz = c[2] + dz;
    double sz = 0.0;
    if (iz < 0 || iz >= dims_[2]) {
      if (!box_.periodic[2]) continue;
      sz = iz < 0 ? -box_.length(2) : box_.length(2);
      iz = (iz + dims_[2]) % dims_[2];
    }
    for (long dy = -R; dy <= R; ++dy) {
      long iy = c[1] + dy;
      double sy = 0.0;
      if (iy < 0 || iy >= dims_[1]) {
        if (!box_.periodic[1]) continue;
        sy = iy < 0 ? -box_.length(1) : box_.length(1);
        iy = (iy + dims_[1]) % dims_[1];
      }
      const std::size_t row = static_cast<std::size_t>((iz * dims_[1] + iy) * dims_[0]);
      long x0 = c[0] - R, x1 = c[0] + R;
      if (box_.periodic[0]) {
        // The part inside [0, dims) plus the wrapped cells at either end.
        if (x0 < 0) {
          out[n++] = {cell_start_[row + dims_[0] + x0], cell_start_[row + dims_[0]], {-box_.length(0), sy, sz}};
          x0 = 0;
        }
        if (x1 >= dims_[0]) {
          out[n++] = {cell_start_[row], cell_start_[row + x1 - dims_[0] + 1], {box_.length(0), sy, sz}};
          x1 = dims_[0] - 1;
        }
      } else {
        x0 = std::max(x0, 0L);
        x1 = std::min(x1, dims_[0] - 1);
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

void build_pairs(const Positions& p, double radius, const Box& box, CellGrid& grid, PairList& out,
                 const GroupFilter& filter) {
  grid.build(p, 0.5 * radius, box, 2);
  const double R2 = radius * radius;
  const double C2 = filter.cross_radius * filter.cross_radius;
  const std::int32_t* group = filter.group;
  const double* sx = grid.sorted(0);
  const double* sy = grid.sorted(1);
  const double* sz = grid.sorted(2);
  const std::uint32_t* order = grid.order().data();
  // Scan the contiguous slot runs around particle i; emit(slot) for every neighbour.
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
  const std::size_t n = p.n;
  out.row_start.resize(n + 1);
  out.row_start[0] = 0;
#pragma omp parallel for schedule(dynamic, 2048) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t count = 0;
    scan(i, [&](std::uint32_t) { ++count; });
    out.row_start[i + 1] = count;
  }
  for (std::size_t i = 0; i < n; ++i) out.row_start[i + 1] += out.row_start[i];
  if (out.col.capacity() < out.row_start[n]) out.col.reserve(out.row_start[n] + out.row_start[n] / 4);
  out.col.resize(out.row_start[n]);
#pragma omp parallel for schedule(dynamic, 2048) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t* c = out.col.data() + out.row_start[i];
    std::size_t k = 0;
    scan(i, [&](std::uint32_t t) { c[k++] = order[t]; });
  }
}

bool VerletList::update(const Positions& p, const Box& box, const GroupFilter& filter) {
  bool rebuild = x0_.size() != p.n;
  if (!rebuild) {
    double max_d2 = 0.0;
#pragma omp parallel for reduction(max : max_d2) if (p.n >= kParallelMin)
    for (std::size_t i = 0; i < p.n; ++i) {
      const double dx = box.wrap(0, p.x[i] - x0_[i]), dy = box.wrap(1, p.y[i] - y0_[i]), dz = p.z[i] - z0_[i];
      max_d2 = std::max(max_d2, dx * dx + dy * dy + dz * dz);
    }
    rebuild = 2.0 * std::sqrt(max_d2) > skin_;
  }
  if (!rebuild) return false;
  GroupFilter f = filter;
  f.cross_radius += skin_;
  build_pairs(p, radius_ + skin_, box, grid_, pairs_, f);
  x0_.assign(p.x, p.x + p.n);
  y0_.assign(p.y, p.y + p.n);
  z0_.assign(p.z, p.z + p.n);
  ++rebuilds_;
  return true;
}

}  // namespace lpbf::neighbors
