// Arrhenius melt viscosity through the reference paper's anchors (physics.md 3.5) and the
// capped mushy-zone law (physics.md 3.6).
#include <gtest/gtest.h>

#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "solver/sph/viscosity.hpp"

using lpbf::sph::Viscosity;
using lpbf::sph::ViscositySpec;

TEST(Viscosity, ArrheniusThroughTheAnchorsAndPhysicsCheckValues) {
  const Viscosity v(ViscositySpec{});
  // Anchors (exact) and the derived constants E/R = 8668.6 K, mu_0 = 3.723e-5 Pa s.
  EXPECT_NEAR(v.liquid_Pa_s(1933.0), 3.3e-3, 1e-15);
  EXPECT_NEAR(v.liquid_Pa_s(3100.0), 0.61e-3, 1e-15);
  EXPECT_NEAR(v.activation_K(), 8668.6, 0.05);
  EXPECT_NEAR(v.prefactor_Pa_s(), 3.723e-5, 0.0005e-5);
  // physics.md 3.5 check values [mPa s], quoted to 3 decimals.
  EXPECT_NEAR(v.liquid_Pa_s(2000.0) * 1e3, 2.840, 0.0005);
  EXPECT_NEAR(v.liquid_Pa_s(2200.0) * 1e3, 1.915, 0.0005);
  EXPECT_NEAR(v.liquid_Pa_s(2500.0) * 1e3, 1.193, 0.0005);
  EXPECT_NEAR(v.liquid_Pa_s(2800.0) * 1e3, 0.823, 0.0005);
}

TEST(Viscosity, LiquidusAnchorFollowsTheLiquidus) {
  // physics.md 3.5: with T_l = 1923 K the same anchors give E/R = 8551 K, mu_0 = 3.87e-5 Pa s.
  ViscositySpec s;
  s.liquidus_K = 1923.0;
  const Viscosity v(s);
  EXPECT_NEAR(v.activation_K(), 8551.0, 1.0);
  EXPECT_NEAR(v.prefactor_Pa_s(), 3.87e-5, 0.005e-5);
}

TEST(Viscosity, MushyZoneStiffensMonotonicallyUpToTheCap) {
  const Viscosity v(ViscositySpec{});
  EXPECT_DOUBLE_EQ(v.of(2500.0, 1.0), v.liquid_Pa_s(2500.0));
  double last = v.of(1933.0, 1.0);
  for (double fl = 0.99; fl > 0.0; fl -= 0.01) {
    const double T = 1878.0 + fl * 55.0;
    const double mu = v.of(T, fl);
    EXPECT_GE(mu, last - 1e-18) << fl;
    EXPECT_LE(mu, 10e-3 + 1e-18) << fl;
    last = mu;
  }
  // Krieger-Dougherty (1 - f_s/0.6)^-1.5 reaches 10 mPa s at f_s = 0.314 (from 3.3 mPa s).
  EXPECT_DOUBLE_EQ(v.of(1878.1, 0.01), 10e-3);
  EXPECT_LT(v.of(1933.0 - 0.25 * 55.0, 0.75), 10e-3);
  EXPECT_DOUBLE_EQ(v.max_Pa_s(), 10e-3);
}

TEST(Viscosity, SceneKeysAndBadAnchors) {
  auto scene = lpbf::io::load_scene_string("", "t.toml", {"material.viscosity_at_high_T_Pa_s=0.5e-3"});
  const Viscosity v(ViscositySpec::from_scene(scene));
  EXPECT_NEAR(v.liquid_Pa_s(3100.0), 0.5e-3, 1e-15);
  auto pinned = lpbf::io::load_scene_string("", "t.toml", {"material.viscosity_Pa_s=0.2"});
  EXPECT_DOUBLE_EQ(Viscosity(ViscositySpec::from_scene(pinned)).of(1900.0, 0.4), 0.2);
  auto bad = lpbf::io::load_scene_string("", "t.toml", {"material.viscosity_at_high_T_Pa_s=4e-3"});
  try {
    Viscosity w(ViscositySpec::from_scene(bad));
    FAIL() << "an increasing viscosity was accepted";
  } catch (const lpbf::Error& e) {
    EXPECT_NE(std::string(e.what()).find("material.viscosity_at_liquidus_Pa_s"), std::string::npos) << e.what();
  }
}
