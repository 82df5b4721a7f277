// Scan paths: time <-> position along a polyline at constant speed, and the reference paper's
// square-sawtooth exposure (Cummins et al. 2021: 15 segments, 0.6 m/s, 14 ms).
#include <gtest/gtest.h>

#include <cmath>

#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "solver/laser/scan_path.hpp"

using lpbf::laser::Point2;
using lpbf::laser::ScanPath;

TEST(ScanPath, PolylinePositionAndTime) {
  // Two legs: 0.3 mm along x, then 0.4 mm along y, at 0.5 m/s: 0.6 ms + 0.8 ms.
  const ScanPath path({{0.0, 0.0}, {0.3e-3, 0.0}, {0.3e-3, 0.4e-3}}, 0.5, 2e-3);
  EXPECT_EQ(path.segments().size(), 2u);
  EXPECT_NEAR(path.end_s(), 1.4e-3, 1e-18);
  EXPECT_NEAR(path.total_s(), 3.4e-3, 1e-18);
  EXPECT_NEAR(path.length_m(), 0.7e-3, 1e-18);
  const Point2 a = path.position(0.3e-3);   // 0.15 mm along the first leg
  EXPECT_NEAR(a.x, 0.15e-3, 1e-18);
  EXPECT_NEAR(a.y, 0.0, 1e-18);
  const Point2 b = path.position(1.0e-3);   // 0.2 mm up the second leg
  EXPECT_NEAR(b.x, 0.3e-3, 1e-18);
  EXPECT_NEAR(b.y, 0.2e-3, 1e-18);
  EXPECT_NEAR(path.direction(1.0e-3).y, 1.0, 1e-15);
  EXPECT_NEAR(path.direction(0.1e-3).x, 1.0, 1e-15);
  // Clamped outside the exposure; the laser is off there.
  EXPECT_NEAR(path.position(-1.0).x, 0.0, 1e-18);
  EXPECT_NEAR(path.position(5e-3).y, 0.4e-3, 1e-18);
  EXPECT_TRUE(path.on(0.0));
  EXPECT_TRUE(path.on(1.39e-3));
  EXPECT_FALSE(path.on(1.4e-3));
  EXPECT_FALSE(path.on(-1e-9));
  // Partial steps at the end are booked by their on-time.
  EXPECT_NEAR(path.on_time_s(1.3e-3, 1.5e-3), 0.1e-3, 1e-18);
  EXPECT_NEAR(path.on_time_s(-1e-4, 1e-4), 1e-4, 1e-18);
  EXPECT_EQ(path.on_time_s(2e-3, 3e-3), 0.0);
}

TEST(ScanPath, BadPathsAreRejected) {
  EXPECT_THROW(ScanPath({{0.0, 0.0}}, 0.6, 0.0), lpbf::Error);
  EXPECT_THROW(ScanPath({{0.0, 0.0}, {1e-3, 0.0}}, 0.0, 0.0), lpbf::Error);
  try {
    ScanPath({{0.0, 0.0}, {1e-3, 0.0}, {1e-3, 0.0}}, 0.6, 0.0);
    FAIL();
  } catch (const lpbf::Error& e) {
    EXPECT_NE(std::string(e.what()).find("points 1 and 2 coincide"), std::string::npos) << e.what();
  }
}

TEST(ScanPath, SquareSawtoothMatchesThePaperTimings) {
  const double s = 0.6e-3, v = 0.6;
  const Point2 o{0.2e-3, 0.2e-3};
  const ScanPath path = ScanPath::square_sawtooth(o, s, v, 8e-3);
  const auto& seg = path.segments();
  ASSERT_EQ(seg.size(), 15u);
  EXPECT_NEAR(path.length_m(), 8.4e-3, 1e-12 * 8.4e-3);
  EXPECT_NEAR(path.end_s(), 14e-3, 1e-12 * 14e-3);
  EXPECT_NEAR(path.total_s(), 22e-3, 1e-12 * 22e-3);   // the paper's 22 ms simulation
  // The first four segments are the outer square, 1 ms per side (paper: point 1 at 1 ms, the
  // square done at 4 ms), closing on itself.
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(seg[k].end_s - seg[k].start_s, 1e-3, 1e-15) << k;
    const double len = std::hypot(seg[k].to.x - seg[k].from.x, seg[k].to.y - seg[k].from.y);
    EXPECT_NEAR(len, s, 1e-15) << k;
  }
  EXPECT_NEAR(seg[3].to.x, seg[0].from.x, 1e-18);
  EXPECT_NEAR(seg[3].to.y, seg[0].from.y, 1e-18);
  // The eleven sawtooth legs stay inside the square, advance s/11 each from the left side to the
  // right side, and alternate direction in y.
  for (int k = 4; k < 15; ++k) {
    for (const Point2 p : {seg[k].from, seg[k].to}) {
      EXPECT_GE(p.x, o.x - 1e-15);
      EXPECT_LE(p.x, o.x + s + 1e-15);
      EXPECT_GE(p.y, o.y - 1e-15);
      EXPECT_LE(p.y, o.y + s + 1e-15);
    }
    EXPECT_NEAR(seg[k].to.x - seg[k].from.x, s / 11, 1e-15) << k;
    if (k > 4) {
      EXPECT_LT((seg[k].to.y - seg[k].from.y) * (seg[k - 1].to.y - seg[k - 1].from.y), 0.0) << k;
    }
  }
  EXPECT_NEAR(seg[4].from.x, o.x, 1e-18);
  EXPECT_NEAR(seg[14].to.x, o.x + s, 1e-15);
  // Paper time marks: six segments done at ~6 ms, laser on the sawtooth's second half after 9 ms.
  EXPECT_NEAR(seg[5].end_s, 6e-3, 0.25e-3);
  EXPECT_GT(path.position(9.1e-3).x, o.x + 0.5 * s);
}

TEST(ScanPath, FromSceneReadsPathOrPattern) {
  auto scene = lpbf::io::load_scene_string(
      "[laser]\npath = [[1e-4, 1e-4], [5e-4, 1e-4]]\nspeed_m_per_s = 0.8\ncool_down_s = 1e-3\n", "t.toml");
  const ScanPath line = ScanPath::from_scene(scene);
  EXPECT_NEAR(line.end_s(), 0.5e-3, 1e-15);
  EXPECT_NEAR(line.total_s(), 1.5e-3, 1e-15);
  // The pattern is centred in the tile unless an origin is given.
  scene = lpbf::io::load_scene_string("[domain]\nsize_m = [1e-3, 1e-3]\n[laser]\npattern = \"square_sawtooth\"\n", "t.toml");
  const ScanPath saw = ScanPath::from_scene(scene);
  EXPECT_EQ(saw.segments().size(), 15u);
  EXPECT_NEAR(saw.position(1e-3).x, 0.2e-3, 1e-15);   // end of segment 1: lower-left corner
  EXPECT_NEAR(saw.position(1e-3).y, 0.2e-3, 1e-15);
  lpbf::io::apply_override(scene, "laser.pattern_origin_m=[0.1e-3, 0.3e-3]");
  lpbf::io::apply_override(scene, "laser.pattern_size_m=0.5e-3");
  const ScanPath moved = ScanPath::from_scene(scene);
  EXPECT_NEAR(moved.length_m(), 14 * 0.5e-3, 1e-15);
  EXPECT_NEAR(moved.position(0.5e-3 / 0.6).x, 0.1e-3, 1e-15);
  EXPECT_NEAR(moved.position(0.5e-3 / 0.6).y, 0.3e-3, 1e-15);
}
