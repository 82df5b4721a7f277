// Scene contract: defaults, overrides, and errors that say file:line, key and what was expected.
#include <filesystem>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "solver/laser/scan_path.hpp"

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

// Every shipped scene loads, and the seed scene is the reference paper's (Cummins et al. 2021,
// section 3.1-3.2): 114 W, 150 um, 35 %, 0.6 m/s, 15 segments over 14 ms, 22 ms in all, p = 5 um.
TEST(Scene, ShippedDesignsLoadAndTheSeedSceneIsThePapers) {
  const std::filesystem::path designs = std::filesystem::path(LPBF_SOURCE_DIR) / "designs";
  int scenes = 0;
  for (const auto& entry : std::filesystem::directory_iterator(designs)) {
    if (entry.path().extension() != ".toml") continue;
    std::ifstream in(entry.path());
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text.find("[campaign]") != std::string::npos || text.find("[calibration]") != std::string::npos) continue;
    EXPECT_NO_THROW(lpbf::io::load_scene(entry.path())) << entry.path();
    ++scenes;
  }
  EXPECT_GE(scenes, 5);
  const auto seed = lpbf::io::load_scene(designs / "seed-scene.toml");
  const auto path = lpbf::laser::ScanPath::from_scene(seed);
  EXPECT_EQ(path.segments().size(), 15u);
  EXPECT_NEAR(path.end_s(), 14e-3, 1e-9);
  EXPECT_NEAR(path.total_s(), 22e-3, 1e-9);
  EXPECT_EQ(seed["laser"]["power_W"].get<double>(), 114.0);
  EXPECT_EQ(seed["laser"]["spot_diameter_m"].get<double>(), 150e-6);
  EXPECT_EQ(seed["material"]["absorptivity"].get<double>(), 0.35);
  EXPECT_EQ(seed["numerics"]["spacing_m"].get<double>(), 5e-6);
  EXPECT_EQ(seed["kinetics"]["initial"], "alpha_ms");
  EXPECT_EQ(seed["powder"]["diameter_m"], nlohmann::json({35e-6, 40e-6}));
}
