// Generated factor values (range/count, centre, sampled points) are rounded to 12 significant
// digits before they are hashed, so the value a person writes elsewhere finds the same case.
#include <gtest/gtest.h>

#include "campaign/design.hpp"
#include "campaign/plan.hpp"
#include "campaign/sampling.hpp"
#include "helpers.hpp"

using namespace lpbf::campaign;
using namespace lpbf::campaign::test;

namespace {

Design make(const std::string& name, const std::string& body) {
  const auto dir = scratch(name);
  write_scene(dir);
  write(dir / "d.toml", "[campaign]\nname = \"x\"\nscene = \"scene.toml\"\n" + body);
  return load_design(dir / "d.toml");
}

const std::string kSpeedRange =
    "[[factor]]\nkey = \"laser.speed_m_per_s\"\nrange = [0.4, 1.6]\ncount = 4\n[sampling]\nmethod = \"grid\"\n";

}  // namespace

TEST(GeneratedLevels, RangeCountLandsOnTheWrittenNumber) {
  // 0.4 + (2/3) * 1.2 is 1.2000000000000002 in binary floating point.
  const auto v = sample_points(make("lvl_grid", kSpeedRange));
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[1].at("laser.speed_m_per_s").get<double>(), 0.8);
  EXPECT_EQ(v[2].at("laser.speed_m_per_s").get<double>(), 1.2);
  EXPECT_EQ(v[3].at("laser.speed_m_per_s").get<double>(), 1.6);
}

TEST(GeneratedLevels, RoundingKeepsTwelveSignificantDigits) {
  EXPECT_EQ(generated_level(1.2000000000000002), 1.2);
  EXPECT_EQ(generated_level(123456.78901234), 123456.789012);
  EXPECT_EQ(generated_level(3.3333333333333335e-05), 3.33333333333e-05);
  EXPECT_EQ(generated_level(0.0), 0.0);
  EXPECT_EQ(generated_level(-2.5), -2.5);
}

TEST(GeneratedLevels, SampledPointsAreRoundedToo) {
  const auto d = make("lvl_lhs", "[[factor]]\nkey = \"laser.speed_m_per_s\"\nrange = [0.4, 1.6]\n"
                                 "[sampling]\nmethod = \"lhs\"\nsamples = 16\nseed = 3\n");
  for (const auto& p : sample_points(d)) {
    const double x = p.at("laser.speed_m_per_s").get<double>();
    EXPECT_EQ(x, generated_level(x));
  }
}

TEST(GeneratedLevels, RangeLevelAndWrittenLevelAreOneCase) {
  const auto from_range = plan_cases(make("lvl_range", kSpeedRange), sample_points(make("lvl_range", kSpeedRange)), "id", "r");
  const auto written = make("lvl_written", "[[factor]]\nkey = \"laser.speed_m_per_s\"\nlevels = [1.2]\n[sampling]\nmethod = \"grid\"\n");
  const auto from_level = plan_cases(written, sample_points(written), "id", "w");
  ASSERT_EQ(from_range.size(), 4u);
  ASSERT_EQ(from_level.size(), 1u);
  EXPECT_EQ(from_range[2].case_id, from_level[0].case_id);
}
