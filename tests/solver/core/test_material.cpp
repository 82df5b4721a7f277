// Ti-6Al-4V properties (physics.md 4) and the enthalpy formulation (physics.md 2.2).
#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "solver/core/material.hpp"
#include "solver/io/scene.hpp"

using lpbf::core::Material;
using lpbf::core::MaterialSpec;

TEST(Material, PresetFitsAtReferencePoints) {
  const Material m(MaterialSpec{}, true);
  // physics.md 4 consistency checks: c_p(298) = 547, liquid k at 1933 K = 33.6 (fit), rho(298) = 4420.
  EXPECT_NEAR(m.cp(298.0), 547.1, 0.1);
  EXPECT_NEAR(m.k(1933.0), 33.64, 0.01);
  EXPECT_DOUBLE_EQ(m.rho(298.0), 4420.0);
  // The c_p step at the beta transus (756 -> 641 J/(kg K)).
  EXPECT_NEAR(m.cp(1267.9), 755.7, 0.1);
  EXPECT_NEAR(m.cp(1268.0), 641.1, 0.1);
  EXPECT_DOUBLE_EQ(m.cp(2500.0), 831.0);
}

TEST(Material, SpecificHeatAgreesWithIndependentTranscription) {
  // data/ti64_density_cp_fits_mills2002_secondary.csv rows 3-5 (T in C, another
  // transcription of Mills 2002): 0.55 + 0.2 T/950 kJ/(kg K) to 950 C, then 0.64 + 0.09 (T-950)/700,
  // liquid 830. Trust C: agreement within 2 % is all that is claimed.
  const Material m(MaterialSpec{}, true);
  for (double Tc : {100.0, 400.0, 700.0, 900.0}) {
    const double ref = (0.55 + 0.2 * Tc / 950.0) * 1000.0;
    EXPECT_NEAR(m.cp(Tc + 273.15), ref, 0.02 * ref) << Tc;
  }
  for (double Tc : {1000.0, 1150.0, 1300.0}) {
    const double ref = (0.64 + 0.09 * (Tc - 950.0) / 700.0) * 1000.0;
    EXPECT_NEAR(m.cp(Tc + 273.15), ref, 0.02 * ref) << Tc;
  }
  // Near the solidus the two transcriptions part: 741 (physics.md fit) vs 717 J/(kg K) at
  // 1550 C, 3.3 %; the physics.md fit is kept (it is the one physics.md cites).
  EXPECT_NEAR(m.cp(1550.0 + 273.15) / ((0.64 + 0.09 * 600.0 / 700.0) * 1000.0), 1.033, 0.002);
  EXPECT_NEAR(m.cp(2100.0), 830.0, 0.02 * 830.0);
  // Solid density, row 1: 4420 - 0.154 (T - 25 C).
  EXPECT_NEAR(m.rho(1273.15), 4420.0 - 0.154 * 975.0, 0.5);
}

TEST(Material, EnthalpyInversionRoundTripsEverywhere) {
  for (bool latent : {true, false}) {
    const Material m(MaterialSpec{}, latent);
    for (double T = 200.0; T <= 3500.0; T += 0.37) {
      const double H = m.H(T);
      EXPECT_NEAR(m.T_of_H(H), T, 1e-8) << T;
    }
  }
}

TEST(Material, EnthalpyIsContinuousAndCarriesLatentHeat) {
  const MaterialSpec spec;
  const Material with(spec, true), without(spec, false);
  for (double Tb : {1268.0, spec.solidus_K, spec.liquidus_K}) {
    EXPECT_NEAR(with.H(Tb - 1e-9), with.H(Tb), 1e-3) << Tb;
  }
  const double dH_with = with.H(spec.liquidus_K) - with.H(spec.solidus_K);
  const double dH_without = without.H(spec.liquidus_K) - without.H(spec.solidus_K);
  EXPECT_NEAR(dH_with - dH_without, spec.latent_heat_J_per_kg, 1e-6);
  // Below the solidus the two agree exactly; above the liquidus they differ by L.
  EXPECT_DOUBLE_EQ(with.H(1500.0), without.H(1500.0));
  EXPECT_NEAR(with.H(2500.0) - without.H(2500.0), spec.latent_heat_J_per_kg, 1e-6);
  // dH/dT equals c_p outside the mushy zone.
  for (double T : {500.0, 1500.0, 2500.0})
    EXPECT_NEAR((without.H(T + 0.5) - without.H(T - 0.5)), without.cp(T), 1e-6) << T;
  // Liquid fraction is linear over the mushy zone.
  EXPECT_DOUBLE_EQ(with.liquid_fraction(spec.solidus_K), 0.0);
  EXPECT_NEAR(with.liquid_fraction(0.5 * (spec.solidus_K + spec.liquidus_K)), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(with.liquid_fraction(spec.liquidus_K + 1), 1.0);
}

TEST(Material, PinnedPropertiesAreConstant) {
  const auto scene = lpbf::io::load_scene_string(
      "[material]\nconductivity_W_per_mK = 25.0\ndensity_kg_per_m3 = 4000.0\nspecific_heat_J_per_kgK = 700.0\n", "t.toml");
  const Material m(MaterialSpec::from_scene(scene), true);
  for (double T : {300.0, 1500.0, 1900.0, 2500.0}) {
    EXPECT_DOUBLE_EQ(m.k(T), 25.0);
    EXPECT_DOUBLE_EQ(m.rho(T), 4000.0);
    EXPECT_DOUBLE_EQ(m.cp(T), 700.0);
  }
  EXPECT_NEAR(m.H(1000.0) - m.H(500.0), 700.0 * 500.0, 1e-6);
  // The conduction bound's material factor for constant properties.
  EXPECT_NEAR(m.min_rhoc_over_k(300.0, 3000.0), 4000.0 * 700.0 / 25.0, 1e-6);
}

TEST(Material, TemperatureDependentBoundIsSetByTheHottestLiquid) {
  const Material m(MaterialSpec{}, true);
  const double at_boiling = m.rho(3100.0) * m.cp(3100.0) / m.k(3100.0);
  EXPECT_NEAR(m.min_rhoc_over_k(300.0, 3100.0), at_boiling, 1e-6 * at_boiling);
  EXPECT_GT(m.rho(300.0) * m.cp(300.0) / m.k(300.0), 5.0 * at_boiling);
}
