// Scene contract: defaults, overrides, and errors that say file:line, key and what was expected.
#include <gtest/gtest.h>

#include "solver/core/error.hpp"
#include "solver/io/scene.hpp"

using lpbf::io::load_scene_string;

namespace {
std::string error_of(const std::string& toml, std::vector<std::string> sets = {}) {
  try {
    load_scene_string(toml, "t.toml", sets);
  } catch (const lpbf::Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Scene, DefaultsFillEveryTableButOptionalPowder) {
  const auto s = load_scene_string("", "t.toml");
  EXPECT_DOUBLE_EQ(s["laser"]["power_W"].get<double>(), 114.0);
  EXPECT_DOUBLE_EQ(s["material"]["absorptivity"].get<double>(), 0.35);
  EXPECT_TRUE(s["material"]["conductivity_W_per_mK"].is_null());  // temperature-dependent
  EXPECT_FALSE(s.contains("powder"));                               // bare plate
  const auto b = load_scene_string("[powder]\nseed = 3\n", "t.toml");
  EXPECT_EQ(b["powder"]["seed"].get<int>(), 3);
  EXPECT_EQ(b["powder"]["method"], "rain");
}

TEST(Scene, UnknownKeyNamesLineAndClosestKey) {
  const auto msg = error_of("[laser]\npower_W = 100\npowr_W = 3\n");
  EXPECT_NE(msg.find("t.toml:3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("laser.power_W"), std::string::npos) << msg;
}

TEST(Scene, OutOfRangeValuesAreRejected) {
  EXPECT_NE(error_of("[laser]\npower_W = -5\n").find("laser.power_W"), std::string::npos);
  EXPECT_NE(error_of("[powder]\nshape_m = [1.5, 3.0]\n").find("powder.shape_m"), std::string::npos);
  // a grain must be at least 3 particles across
  EXPECT_NE(error_of("[numerics]\nspacing_m = 10e-6\n[powder]\ndiameter_m = [20e-6, 40e-6]\n").find("too coarse"),
            std::string::npos);
  EXPECT_NE(error_of("[laser]\npower_W = \"high\"\n").find("expects a number"), std::string::npos);
  EXPECT_NE(error_of("[kinetics]\nmodel = \"jmak\"\n").find("murgau"), std::string::npos);
}

TEST(Scene, OverridesAreTypedAndValidated) {
  const auto s = load_scene_string("", "t.toml", {"laser.power_W=150", "kinetics.model=nitzler"});
  EXPECT_DOUBLE_EQ(s["laser"]["power_W"].get<double>(), 150.0);
  EXPECT_EQ(s["kinetics"]["model"], "nitzler");
  EXPECT_NE(error_of("", {"laser.power=150"}).find("laser.power_W"), std::string::npos);
  EXPECT_NE(error_of("", {"laser.power_W=-1"}).find("out of range"), std::string::npos);
  // Integers given for numbers normalise to doubles, so hashing does not see "150" vs "150.0".
  const auto a = load_scene_string("[laser]\npower_W = 150\n", "t.toml");
  const auto b = load_scene_string("[laser]\npower_W = 150.0\n", "t.toml");
  EXPECT_EQ(lpbf::io::canonical_dump(a), lpbf::io::canonical_dump(b));
}

TEST(Scene, SyntaxErrorNamesLine) {
  const auto msg = error_of("[laser]\npower_W = = 3\n");
  EXPECT_NE(msg.find("t.toml:2"), std::string::npos) << msg;
}
