// The Verlet list against a fresh all-pairs search: after every update it must hold exactly the
// pairs a full build at the current positions gives (as sets per row), whether the update was a
// full rebuild or the partial one that re-searches only the particles that moved.
#include <algorithm>
#include <cmath>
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
                   pl.col.begin() + static_cast<long>(pl.row_start[a + 1]));
    std::sort(rows[a].begin(), rows[a].end());
  }
  return rows;
}

// Does `list` hold exactly the pairs closer than `radius` at the cloud's positions?
void expect_exact(const VerletList& list, const Cloud& c, double radius, const Box& box) {
  PairList fresh;
  CellGrid grid;
  lpbf::neighbors::build_pairs(c.pos(), radius, box, grid, fresh);
  ASSERT_EQ(list.pairs().rows(), fresh.rows());
  EXPECT_EQ(list.pairs().nnz(), fresh.nnz());
  EXPECT_EQ(sorted_rows(list.pairs()), sorted_rows(fresh));
}
}  // namespace

TEST(VerletList, PartialRebuildGivesTheFullSearchPairs) {
  std::mt19937 rng(11);
  Cloud c = lattice(16, rng);   // 4096 particles
  const double radius = 2.6 * kP, skin = 0.3 * kP;
  const Box box = lpbf::neighbors::bounding_box(c.pos(), 4.0 * kP);
  VerletList list(radius, skin);
  ASSERT_TRUE(list.update(c.pos(), box));
  expect_exact(list, c, radius + skin, box);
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
      expect_exact(list, c, radius + skin, box);
    }
    // Between rebuilds the list still holds every pair within the radius (the Verlet guarantee).
    PairList within;
    CellGrid grid;
    lpbf::neighbors::build_pairs(c.pos(), radius, box, grid, within);
    const auto have = sorted_rows(list.pairs()), need = sorted_rows(within);
    for (std::size_t a = 0; a < need.size(); ++a)
      ASSERT_TRUE(std::includes(have[a].begin(), have[a].end(), need[a].begin(), need[a].end())) << "row " << a;
  }
  EXPECT_GT(rebuilt, 10u);
  EXPECT_EQ(list.partial_rebuilds(), rebuilt);   // a 5 % blob never needs the full search
  EXPECT_EQ(list.rebuilds(), rebuilt + 1);
}

TEST(VerletList, PeriodicAndMostlyMovingCloudsStayExact) {
  // Across a periodic side, and with more than a quarter of the particles moving (the full search).
  std::mt19937 rng(3);
  Cloud c = lattice(12, rng);
  Box box;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = -0.5 * kP;
    box.hi[a] = 11.5 * kP;
  }
  box.periodic[0] = box.periodic[1] = true;
  const double radius = 2.6 * kP, skin = 0.3 * kP;
  VerletList list(radius, skin);
  list.update(c.pos(), box);
  std::normal_distribution<double> step(0.0, 0.2 * kP);
  const auto wrap = [&](double v) { return v < box.lo[0] ? v + 12.0 * kP : v >= box.hi[0] ? v - 12.0 * kP : v; };
  for (int n = 0; n < 20; ++n) {
    // Odd rounds: a slab at the x = 0 face (crosses the periodic side); even rounds: everyone.
    for (std::size_t i = 0; i < c.x.size(); ++i) {
      if (n % 2 == 1 && c.x[i] > 1.5 * kP) continue;
      c.x[i] = wrap(c.x[i] + step(rng));
      c.y[i] = wrap(c.y[i] + step(rng));
      c.z[i] += 0.2 * step(rng);
    }
    if (list.update(c.pos(), box)) expect_exact(list, c, radius + skin, box);
  }
  EXPECT_GT(list.partial_rebuilds(), 0u);
  EXPECT_GT(list.rebuilds(), list.partial_rebuilds() + 1);
}
