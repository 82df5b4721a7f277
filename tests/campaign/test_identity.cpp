// Content addressing: the case id depends on the resolved scene and the solver, never on how the
// TOML was written (key order, 150 vs 150.0 vs 1.5e2, -0.0); beds depend on powder and domain only.
#include <gtest/gtest.h>

#include "campaign/identity.hpp"
#include "campaign/scene_toml.hpp"
#include "solver/base/sha256.hpp"
#include "solver/io/scene.hpp"

using namespace lpbf::campaign;
using lpbf::sha256_hex;
using lpbf::io::load_scene_string;

TEST(Identity, Sha256MatchesTheStandardTestVector) {
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(Identity, CaseIdIgnoresKeyOrderAndFloatSpelling) {
  const auto a = load_scene_string("[laser]\npower_W = 150.0\nspeed_m_per_s = 0.6\n[numerics]\nspacing_m = 1e-5\n", "a.toml");
  const auto b = load_scene_string("[numerics]\nspacing_m = 0.00001\n[laser]\nspeed_m_per_s = 6e-1\npower_W = 1.5e2\n", "b.toml");
  const auto c = load_scene_string("[laser]\npower_W = 150\nspeed_m_per_s = 0.60\n[numerics]\nspacing_m = 10e-6\n", "c.toml");
  EXPECT_EQ(case_id(a, "s"), case_id(b, "s"));
  EXPECT_EQ(case_id(a, "s"), case_id(c, "s"));
  EXPECT_EQ(case_id(a, "s").size(), 64u);
  // A different value, or a different solver, is a different case.
  const auto d = load_scene_string("[laser]\npower_W = 150.00000000000003\n[numerics]\nspacing_m = 1e-5\n", "d.toml");
  EXPECT_NE(case_id(a, "s"), case_id(d, "s"));
  EXPECT_NE(case_id(a, "s"), case_id(a, "s2"));
}

TEST(Identity, NegativeZeroIsNormalised) {
  auto a = load_scene_string("", "a.toml");
  auto b = a;
  a["laser"]["cool_down_s"] = 0.0;
  b["laser"]["cool_down_s"] = -0.0;
  EXPECT_EQ(case_id(a, "s"), case_id(b, "s"));
}

TEST(Identity, OneBedServesEveryLaserSetting) {
  const auto base = "[powder]\nseed = 4\n[numerics]\nspacing_m = 5e-6\n";
  const auto a = load_scene_string(base, "a.toml", {"laser.power_W=100", "laser.speed_m_per_s=0.5"});
  const auto b = load_scene_string(base, "b.toml", {"laser.power_W=250", "material.absorptivity=0.5"});
  const auto c = load_scene_string(base, "c.toml", {"powder.seed=5"});
  EXPECT_TRUE(needs_bed(a));
  EXPECT_EQ(bed_id(a, "s"), bed_id(b, "s"));
  EXPECT_NE(case_id(a, "s"), case_id(b, "s"));
  EXPECT_NE(bed_id(a, "s"), bed_id(c, "s"));
  EXPECT_EQ(bed_id(load_scene_string("", "bare.toml"), "s"), "");  // bare plate: no bed
}

TEST(Identity, WrittenSceneReloadsToTheSameResolvedScene) {
  const auto s = load_scene_string("[powder]\nseed = 2\nmethod = \"rake\"\n[laser]\npower_W = 123.456\n"
                                   "path = [[1e-4, 2e-4], [3e-4, 2e-4]]\n[material]\nconductivity_W_per_mK = 21.5\n",
                                   "s.toml");
  const auto again = load_scene_string(scene_to_toml(s), "again.toml");
  EXPECT_EQ(again, s);
  EXPECT_EQ(case_id(again, "x"), case_id(s, "x"));
}
