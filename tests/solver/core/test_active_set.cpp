// The active set after a partial Verlet update: walking only the searched rows
// (ActiveSet::note_new_pairs) must give the same members as walking every hot row again
// (ActiveSet::set_pairs), since every pair the update added has a searched end.
#include <algorithm>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "solver/core/active_set.hpp"
#include "solver/neighbors/cell_list.hpp"

using lpbf::core::ActiveSet;
using lpbf::neighbors::VerletList;

TEST(ActiveSet, NewPairsOfAPartialUpdateJoinTheSameMembersAsAFullWalk) {
  std::mt19937 rng(4);
  const int side = 12;
  std::vector<double> x, y, z;
  for (int k = 0; k < side; ++k)
    for (int j = 0; j < side; ++j)
      for (int i = 0; i < side; ++i) {
        x.push_back(i);
        y.push_back(j);
        z.push_back(k);
      }
  const std::size_t n = x.size();
  const lpbf::neighbors::Positions pos{x.data(), y.data(), z.data(), n};
  const lpbf::neighbors::Box box = lpbf::neighbors::bounding_box(pos, 4.0);
  VerletList list(2.6, 0.3);
  list.update(pos, box);
  ActiveSet walked, noted;
  walked.reset_tracking(n, &list.pairs(), 300.0, 1.0);
  noted.reset_tracking(n, &list.pairs(), 300.0, 1.0);
  for (std::uint32_t i : {100u, 700u, 1200u}) {
    walked.activate(i);
    noted.activate(i);
  }
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::size_t partial = 0;
  for (int step = 0; step < 12; ++step) {
    // A few particles jump by up to a spacing (into and out of the hot regions); some more get hot.
    for (int m = 0; m < 20; ++m) {
      const std::size_t i = pick(rng);
      x[i] += u(rng);
      y[i] += u(rng);
      z[i] += u(rng);
    }
    ASSERT_TRUE(list.update(pos, box));
    ASSERT_TRUE(list.last_partial());
    ++partial;
    walked.set_pairs(&list.pairs());
    noted.note_new_pairs(list.searched().data(), list.searched().size());
    std::vector<std::uint32_t> a(walked.rows(), walked.rows() + walked.size()), b(noted.rows(), noted.rows() + noted.size());
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    ASSERT_EQ(a, b) << "step " << step;
    const std::uint32_t hot = static_cast<std::uint32_t>(pick(rng));
    walked.activate(hot);
    noted.activate(hot);
  }
  EXPECT_EQ(partial, 12u);
  EXPECT_LT(walked.size(), n) << "the set must not have filled the block (the test would be empty)";
}
