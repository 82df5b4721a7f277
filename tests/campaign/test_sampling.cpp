// Design expansion: counts, bounds, order, LHS stratification, Sobol net property, OAT shape,
// constraints, and determinism from the seed.
#include <algorithm>
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "campaign/design.hpp"
#include "campaign/plan.hpp"
#include "campaign/sampling.hpp"
#include "helpers.hpp"

using namespace lpbf::campaign;
using namespace lpbf::campaign::test;

namespace {

Design make(const std::string& name, const std::string& factors, const std::string& sampling, const std::string& more = "") {
  const auto dir = scratch(name);
  write_scene(dir);
  write(dir / "d.toml", "[campaign]\nname = \"x\"\nscene = \"scene.toml\"\n" + factors + "[sampling]\n" + sampling + more);
  return load_design(dir / "d.toml");
}

const std::string kPV =
    "[[factor]]\nkey = \"laser.power_W\"\nrange = [100.0, 300.0]\n[[factor]]\nkey = \"laser.speed_m_per_s\"\nrange = [0.4, 1.2]\n";

std::vector<double> column(const std::vector<Point>& pts, const std::string& key) {
  std::vector<double> v;
  for (const auto& p : pts) v.push_back(p.at(key).get<double>());
  return v;
}

}  // namespace

TEST(Sampling, GridIsTheCartesianProductFirstFactorOutermost) {
  const auto d = make("grid", "[[factor]]\nkey = \"laser.power_W\"\nlevels = [100, 150]\n[[factor]]\nkey = \"laser.speed_m_per_s\"\nrange = [0.4, 1.2]\ncount = 3\n",
                      "method = \"grid\"\n");
  const auto pts = sample_points(d);
  ASSERT_EQ(pts.size(), 6u);
  EXPECT_EQ(pts[0].at("laser.power_W"), 100.0);
  EXPECT_EQ(pts[2].at("laser.power_W"), 100.0);
  EXPECT_EQ(pts[3].at("laser.power_W"), 150.0);
  EXPECT_EQ(column(pts, "laser.speed_m_per_s"), (std::vector<double>{0.4, 0.8, 1.2, 0.4, 0.8, 1.2}));
}

TEST(Sampling, LogRangeIsGeometric) {
  const auto d = make("log", "[[factor]]\nkey = \"laser.speed_m_per_s\"\nrange = [0.1, 10.0]\ncount = 3\nscale = \"log\"\n", "method = \"grid\"\n");
  const auto v = column(sample_points(d), "laser.speed_m_per_s");
  EXPECT_DOUBLE_EQ(v[0], 0.1);
  EXPECT_NEAR(v[1], 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(v[2], 10.0);
}

TEST(Sampling, ListZipsLevelsAndReadsCsvPoints) {
  const auto dir = scratch("list");
  write_scene(dir);
  write(dir / "pts.csv", "laser.power_W,laser.speed_m_per_s\n120,0.5\n# comment\n130, 0.7\n");
  write(dir / "d.toml",
        "[campaign]\nname = \"x\"\nscene = \"scene.toml\"\n[[factor]]\nkey = \"laser.power_W\"\nlevels = [100, 200]\n"
        "[[factor]]\nkey = \"laser.speed_m_per_s\"\nlevels = [0.4, 0.9]\n[sampling]\nmethod = \"list\"\npoints = \"pts.csv\"\n");
  const auto pts = sample_points(load_design(dir / "d.toml"));
  ASSERT_EQ(pts.size(), 4u);
  EXPECT_EQ(column(pts, "laser.power_W"), (std::vector<double>{100, 200, 120, 130}));
  EXPECT_EQ(column(pts, "laser.speed_m_per_s"), (std::vector<double>{0.4, 0.9, 0.5, 0.7}));
}

TEST(Sampling, LhsPutsExactlyOnePointInEveryStratumOfEveryFactor) {
  const int n = 37;
  const auto d = make("lhs", kPV, "method = \"lhs\"\nsamples = 37\nseed = 11\n");
  const auto pts = sample_points(d);
  ASSERT_EQ(pts.size(), static_cast<std::size_t>(n));
  for (const auto& [key, lo, hi] : {std::tuple{"laser.power_W", 100.0, 300.0}, std::tuple{"laser.speed_m_per_s", 0.4, 1.2}}) {
    std::set<int> strata;
    for (double x : column(pts, key)) {
      EXPECT_GE(x, lo);
      EXPECT_LT(x, hi);
      strata.insert(static_cast<int>(std::floor((x - lo) / (hi - lo) * n)));
    }
    EXPECT_EQ(strata.size(), static_cast<std::size_t>(n)) << key;
  }
}

TEST(Sampling, LhsIsDeterministicFromTheSeedAndBatchesDiffer) {
  const auto a = sample_points(make("lhs1", kPV, "method = \"lhs\"\nsamples = 8\nseed = 5\n"));
  const auto b = sample_points(make("lhs2", kPV, "method = \"lhs\"\nsamples = 8\nseed = 5\n"));
  const auto c = sample_points(make("lhs3", kPV, "method = \"lhs\"\nsamples = 8\nseed = 6\n"));
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  const auto d = make("lhs4", kPV, "method = \"lhs\"\nsamples = 8\nseed = 5\n");
  EXPECT_NE(sample_points(d, 1), sample_points(d, 0));
}

TEST(Sampling, SobolMatchesTheSequenceAndKeepsTheNetPropertyWhenShifted) {
  // Joe-Kuo Sobol' in 2-D: 0,0; 1/2,1/2; 3/4,1/4; 1/4,3/4; ...
  const auto plain = sample_points(make("sob", "[[factor]]\nkey = \"material.absorptivity\"\nrange = [0.0, 1.0]\n"
                                             "[[factor]]\nkey = \"material.emissivity\"\nrange = [0.0, 1.0]\n",
                                        "method = \"sobol\"\nsamples = 16\n"));
  ASSERT_EQ(plain.size(), 16u);
  EXPECT_EQ(column(plain, "material.absorptivity")[0], 0.0);
  EXPECT_EQ(column(plain, "material.absorptivity")[1], 0.5);
  EXPECT_EQ(column(plain, "material.absorptivity")[2], 0.75);
  EXPECT_EQ(column(plain, "material.emissivity")[2], 0.25);
  EXPECT_EQ(column(plain, "material.absorptivity")[3], 0.25);
  const auto shifted = sample_points(make("sob2", kPV, "method = \"sobol\"\nsamples = 16\nscramble = true\nseed = 3\n"));
  const auto other = sample_points(make("sob3", kPV, "method = \"sobol\"\nsamples = 16\nscramble = true\nseed = 4\n"));
  EXPECT_NE(shifted, other);
  for (const auto* pts : {&plain, &shifted}) {
    const auto key = pts == &plain ? "material.absorptivity" : "laser.power_W";
    const double lo = pts == &plain ? 0.0 : 100.0, hi = pts == &plain ? 1.0 : 300.0;
    std::set<int> bins;
    for (double x : column(*pts, key)) bins.insert(static_cast<int>(std::floor((x - lo) / (hi - lo) * 16)));
    EXPECT_EQ(bins.size(), 16u);  // 16 consecutive points: one in every 1/16 interval
  }
}

TEST(Sampling, SobolExtendContinuesTheSequence) {
  const auto d = make("sobext", kPV, "method = \"sobol\"\nsamples = 8\n");
  const auto all = sample_points(d, 0, 0, 12);
  const auto tail = sample_points(d, 1, 8, 4);
  ASSERT_EQ(tail.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(tail[static_cast<std::size_t>(i)], all[static_cast<std::size_t>(8 + i)]);
}

TEST(Sampling, OatVariesOneFactorAtATimeAroundTheCentre) {
  const auto d = make("oat", "[[factor]]\nkey = \"laser.power_W\"\nlevels = [100, 150, 200]\n"
                            "[[factor]]\nkey = \"laser.speed_m_per_s\"\nrange = [0.4, 1.2]\ncount = 5\n", "method = \"oat\"\n");
  const auto pts = sample_points(d);
  ASSERT_EQ(pts.size(), 1u + 2u + 4u);
  EXPECT_EQ(pts[0].at("laser.power_W"), 150.0);
  EXPECT_EQ(pts[0].at("laser.speed_m_per_s"), 0.8);
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const int changed = (pts[i].at("laser.power_W") != 150.0) + (pts[i].at("laser.speed_m_per_s") != 0.8);
    EXPECT_EQ(changed, 1) << pts[i].dump();
  }
}

TEST(Sampling, IntegerKeysAreRounded) {
  const auto d = make("int", "[[factor]]\nkey = \"powder.seed\"\nrange = [1, 9]\n", "method = \"lhs\"\nsamples = 5\nseed = 1\n");
  for (const auto& p : sample_points(d)) EXPECT_TRUE(p.at("powder.seed").is_number_integer()) << p.dump();
}

TEST(Sampling, ConstraintsDropPointsOutsideTheLinearEnergyWindow) {
  const auto d = make("con", "[[factor]]\nkey = \"laser.power_W\"\nlevels = [100, 200, 400]\n"
                            "[[factor]]\nkey = \"laser.speed_m_per_s\"\nlevels = [0.5, 1.0, 2.0]\n", "method = \"grid\"\n",
                      "[[constraint]]\nname = \"linear energy density [J/m]\"\nexpr = \"laser.power_W / laser.speed_m_per_s\"\nmin = 100\nmax = 400\n");
  const auto planned = plan_cases(d, sample_points(d), "solver 1", "d.toml");
  ASSERT_EQ(planned.size(), 9u);
  int kept = 0;
  for (const auto& p : planned) {
    const double e = p.values.at("laser.power_W").get<double>() / p.values.at("laser.speed_m_per_s").get<double>();
    const bool inside = e >= 100 && e <= 400;
    EXPECT_EQ(p.case_id.empty(), !inside) << p.values.dump();
    if (!inside) {
      EXPECT_EQ(p.dropped_by, "linear energy density [J/m]");
    }
    kept += inside;
  }
  EXPECT_EQ(kept, 7);  // dropped: 100 W / 2 m/s = 50 J/m and 400 W / 0.5 m/s = 800 J/m
}
