// Scene keys -> Params, and validation of inconsistent constants.
#include <gtest/gtest.h>

#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "solver/kinetics/kinetics.hpp"
#include "solver/kinetics/nose_file.hpp"

using namespace lpbf::kinetics;

TEST(KineticsParams, DefaultsFollowPhysicsMd) {
  const Params p = params_from_scene(lpbf::io::load_scene_string("", "t.toml"));
  EXPECT_DOUBLE_EQ(p.beta_transus_K, 1268.0);
  EXPECT_DOUBLE_EQ(p.Ms_K, 848.15);
  EXPECT_DOUBLE_EQ(p.km_b_per_K, 0.005);
  EXPECT_DOUBLE_EQ(p.solidus_K, 1878.0);
  EXPECT_EQ(p.decomposition_time_unit, TimeUnit::minutes);
  EXPECT_EQ(p.above_transus, AboveTransus::dissolve);
  EXPECT_EQ(p.alpha_split, AlphaSplit::sequential);
  EXPECT_GT(p.nose_gb.T_top_1pct_K, 1268.0);  // embedded fit loaded
}

TEST(KineticsParams, SceneKeysOverride) {
  const auto scene = lpbf::io::load_scene_string(
      "[kinetics]\nMs_K = 900.0\nkm_b_per_K = 0.003\nabove_transus = \"reset\"\n"
      "decomposition_time_unit = \"seconds\"\nalpha_split = \"parallel\"\nequilibrium = \"kelly\"\n"
      "[material]\nsolidus_K = 1870.0\n",
      "t.toml");
  const Params p = params_from_scene(scene);
  EXPECT_DOUBLE_EQ(p.Ms_K, 900.0);
  EXPECT_DOUBLE_EQ(p.km_b_per_K, 0.003);
  EXPECT_DOUBLE_EQ(p.solidus_K, 1870.0);
  EXPECT_EQ(p.above_transus, AboveTransus::reset);
  EXPECT_EQ(p.decomposition_time_unit, TimeUnit::seconds);
  EXPECT_EQ(p.alpha_split, AlphaSplit::parallel);
  EXPECT_EQ(p.equilibrium, Equilibrium::kelly);
}

TEST(KineticsParams, InconsistentConstantsAreRejected) {
  Params p = default_params();
  p.Ms_K = 1300;
  EXPECT_THROW(make_phase_model("murgau", p), lpbf::Error);
  EXPECT_THROW(make_phase_model("magic", default_params()), lpbf::Error);
  EXPECT_THROW(initial_from_string("alpha"), lpbf::Error);
  Params q = default_params();
  EXPECT_THROW(load_nose_curves("[alpha_gb]\nT_min_K = 1\n", "x.toml", q), lpbf::Error);
}

TEST(KineticsParams, StateResizeKeepsOldParticles) {
  PhaseState s;
  s.resize(2, Initial::alpha_ms);
  s.beta[0] = 0.5;
  s.alpha_ms[0] = 0.5;
  s.resize(4, Initial::beta);
  EXPECT_EQ(s.beta[0], 0.5);
  EXPECT_EQ(s.alpha_ms[1], 1.0);
  EXPECT_EQ(s.beta[3], 1.0);
  EXPECT_EQ(s.size(), 4u);
}
