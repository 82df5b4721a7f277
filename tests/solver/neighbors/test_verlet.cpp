// The Verlet list against a fresh all-pairs search: after every update it must hold exactly the
// pairs a full build at the reference positions gives (as sets per row), whether the update was
// a full rebuild or the partial one that re-searches only the particles past skin / 2 of their
// reference, and in between every pair within the radius at the current positions. With the
// `moved` policy (every particle that moved at all is searched again) the references are the
// current positions after every update.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "solver/neighbors/cell_list.hpp"

using lpbf::neighbors::Box;
using lpbf::neighbors::CellGrid;
using lpbf::neighbors::PairList;
using lpbf::neighbors::Positions;
using lpbf::neighbors::VerletList;

namespace {
constexpr double kP = 1.0;   // lattice spacing; the list does not care about units

struct Cloud {
  std::vector<double> x, y, z;
  Positions pos() const { return {x.data(), y.data(), z.data(), x.size()}; }
};

// A jittered n^3 lattice.
Cloud lattice(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> J(-0.05 * kP, 0.05 * kP);
  Cloud c;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        c.x.push_back(i * kP + J(rng));
        c.y.push_back(j * kP + J(rng));
        c.z.push_back(k * kP + J(rng));
      }
  return c;
}

std::vector<std::vector<std::uint32_t>> sorted_rows(const PairList& pl) {
  std::vector<std::vector<std::uint32_t>> rows(pl.rows());
  for (std::size_t a = 0; a < pl.rows(); ++a) {
    rows[a].assign(pl.col.begin() + static_cast<long>(pl.row_start[a]),
                   pl.col.begin() + static_cast<long>(pl.ends()[a]));
    std::sort(rows[a].begin(), rows[a].end());
  }
  return rows;
}

// Does `list` hold exactly the pairs closer than `radius` at positions `at`?
void expect_exact(const VerletList& list, const Positions& at, double radius, const Box& box) {
  PairList fresh;
  CellGrid grid;
  lpbf::neighbors::build_pairs(at, radius, box, grid, fresh);
  ASSERT_EQ(list.pairs().rows(), fresh.rows());
  EXPECT_EQ(list.pairs().nnz(), fresh.nnz());
  EXPECT_EQ(sorted_rows(list.pairs()), sorted_rows(fresh));
}

Positions references(const VerletList& list, std::size_t n) {
  return {list.reference(0), list.reference(1), list.reference(2), n};
}

// Does `list` hold every pair closer than `radius` at the cloud's current positions?
void expect_holds(const VerletList& list, const Cloud& c, double radius, const Box& box) {
  PairList within;
  CellGrid grid;
  lpbf::neighbors::build_pairs(c.pos(), radius, box, grid, within);
  const auto have = sorted_rows(list.pairs()), need = sorted_rows(within);
  ASSERT_EQ(have.size(), need.size());
  for (std::size_t a = 0; a < need.size(); ++a)
    ASSERT_TRUE(std::includes(have[a].begin(), have[a].end(), need[a].begin(), need[a].end())) << "row " << a;
}

// Largest distance of a particle from its reference (minimum image).
double max_drift(const VerletList& list, const Cloud& c, const Box& box) {
  double d2 = 0.0;
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    const double dx = box.wrap(0, c.x[i] - list.reference(0)[i]), dy = box.wrap(1, c.y[i] - list.reference(1)[i]);
    const double dz = c.z[i] - list.reference(2)[i];
    d2 = std::max(d2, dx * dx + dy * dy + dz * dz);
  }
  return std::sqrt(d2);
}
}  // namespace

TEST(VerletList, PartialRebuildGivesTheFullSearchPairs) {
  std::mt19937 rng(11);
  Cloud c = lattice(16, rng);   // 4096 particles
  const double radius = 2.6 * kP, skin = 0.3 * kP;
  const Box box = lpbf::neighbors::bounding_box(c.pos(), 4.0 * kP);
  // Every moved particle searched again: after each rebuild the list is the full search's at the
  // current positions.
  VerletList list(radius, skin, VerletList::Research::moved);
  ASSERT_TRUE(list.update(c.pos(), box));
  expect_exact(list, c.pos(), radius + skin, box);
  // A blob of "melt" (a sphere of ~180 particles) moves in random steps; the rest rests.
  std::vector<std::size_t> blob;
  for (std::size_t i = 0; i < c.x.size(); ++i)
    if (std::hypot(c.x[i] - 8.0, c.y[i] - 8.0, c.z[i] - 8.0) < 3.5) blob.push_back(i);
  ASSERT_GT(blob.size(), 100u);
  std::normal_distribution<double> step(0.0, 0.12 * kP);
  std::size_t rebuilt = 0;
  for (int n = 0; n < 60; ++n) {
    for (std::size_t i : blob) {
      c.x[i] += step(rng);
      c.y[i] += step(rng);
      c.z[i] += step(rng);
    }
    if (list.update(c.pos(), box)) {
      ++rebuilt;
      expect_exact(list, c.pos(), radius + skin, box);
    }
    // Between rebuilds the list still holds every pair within the radius (the Verlet guarantee).
    expect_holds(list, c, radius, box);
  }
  EXPECT_GT(rebuilt, 10u);
  EXPECT_EQ(list.partial_rebuilds(), rebuilt);   // a 5 % blob never needs the full search
  EXPECT_EQ(list.rebuilds(), rebuilt + 1);
}

// A box periodic in x and y around an n^3 lattice of spacing kP (z padded, not periodic).
Box periodic_box(int n) {
  Box box;
  for (int a = 0; a < 2; ++a) {
    box.lo[a] = -0.5 * kP;
    box.hi[a] = (n - 0.5) * kP;
    box.periodic[a] = true;
  }
  box.lo[2] = -4.0 * kP;
  box.hi[2] = (n + 4.0) * kP;
  return box;
}

double wrap_into(const Box& box, int axis, double v) {
  const double L = box.length(axis);
  return v < box.lo[axis] ? v + L : v >= box.hi[axis] ? v - L : v;
}

TEST(VerletList, PeriodicAndMostlyMovingCloudsStayExact) {
  // Across a periodic side, and with more than a quarter of the particles moving (the full search).
  for (const auto research : {VerletList::Research::moved, VerletList::Research::past_half_skin}) {
    std::mt19937 rng(3);
    Cloud c = lattice(12, rng);
    const Box box = periodic_box(12);
    const double radius = 2.6 * kP, skin = 0.3 * kP;
    VerletList list(radius, skin, research);
    list.update(c.pos(), box);
    std::normal_distribution<double> step(0.0, 0.2 * kP);
    for (int n = 0; n < 20; ++n) {
      // Odd rounds: a slab at the x = 0 face (crosses the periodic side); even rounds: everyone.
      for (std::size_t i = 0; i < c.x.size(); ++i) {
        if (n % 2 == 1 && c.x[i] > 1.5 * kP) continue;
        c.x[i] = wrap_into(box, 0, c.x[i] + step(rng));
        c.y[i] = wrap_into(box, 1, c.y[i] + step(rng));
        c.z[i] += 0.2 * step(rng);
      }
      if (list.update(c.pos(), box)) {
        expect_exact(list, references(list, c.x.size()), radius + skin, box);
        if (research == VerletList::Research::moved) expect_exact(list, c.pos(), radius + skin, box);
      }
      expect_holds(list, c, radius, box);
    }
    EXPECT_GT(list.partial_rebuilds(), 0u);
    EXPECT_GT(list.rebuilds(), list.partial_rebuilds() + 1);
  }
}

TEST(VerletList, FewFastMoversAmongManySlowDriftersSearchOnlyTheirOwnRows) {
  // A melt pool: the upper half of a periodic block drifts every update, each particle at its
  // own velocity below skin / 2 per update, and six droplets fly at 0.45 p per update across the
  // periodic sides, so every update rebuilds. The list must stay the exact pair set of the
  // reference positions and hold every pair within the radius at the current ones, while only the
  // droplets and the drifters that have gone past skin / 2 of their own reference are searched.
  std::mt19937 rng(5);
  const int side = 12;
  Cloud c = lattice(side, rng);
  const std::size_t n = c.x.size();
  const Box box = periodic_box(side);
  const double radius = 2.6 * kP, skin = 0.3 * kP;
  std::uniform_real_distribution<double> slow(-0.025 * kP, 0.025 * kP);
  std::vector<double> vx(n, 0.0), vy(n, 0.0), vz(n, 0.0);
  std::size_t drifters = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (c.z[i] > 0.5 * side * kP) {
      vx[i] = slow(rng);
      vy[i] = slow(rng);
      vz[i] = 0.25 * slow(rng);
      ++drifters;
    }
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  for (int d = 0; d < 6; ++d) {
    const std::size_t i = pick(rng);
    vx[i] = (d % 2 ? -0.3 : 0.3) * kP;
    vy[i] = 0.3 * kP;
    vz[i] = (d % 3 - 1) * 0.05 * kP;
  }
  VerletList list(radius, skin);
  ASSERT_TRUE(list.update(c.pos(), box));
  const std::size_t searched0 = list.rows_searched();
  const int updates = 30;
  for (int u = 0; u < updates; ++u) {
    for (std::size_t i = 0; i < n; ++i) {
      c.x[i] = wrap_into(box, 0, c.x[i] + vx[i]);
      c.y[i] = wrap_into(box, 1, c.y[i] + vy[i]);
      c.z[i] += vz[i];
    }
    ASSERT_TRUE(list.update(c.pos(), box)) << "a droplet is past skin / 2 after every update";
    EXPECT_LE(max_drift(list, c, box), 0.5 * skin * (1 + 1e-12));
    expect_exact(list, references(list, n), radius + skin, box);
    expect_holds(list, c, radius, box);
  }
  EXPECT_EQ(list.partial_rebuilds(), std::size_t(updates));
  // The `moved` policy would search every drifter every update; the reference list searches each
  // about once per skin / 2 of its own travel (<= 0.036 p per update: one update in four).
  const double searched_per_update = double(list.rows_searched() - searched0) / updates;
  EXPECT_LT(searched_per_update, 0.3 * double(drifters));
  EXPECT_GT(searched_per_update, 6.0);
  std::printf("searched %.1f rows per update of %zu drifters; %zu slot moves, %zu layouts\n", searched_per_update, drifters,
              list.slot_moves(), list.layouts());
  EXPECT_GT(list.slot_moves(), 0u) << "the droplets' rows outgrew their slots";
}
