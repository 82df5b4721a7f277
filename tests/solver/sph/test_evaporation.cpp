// The evaporation module on a bare plate: Hertz-Knudsen flux of the published constants, the
// energy ledger closing with its loss, its own step bound, and recoil applying the same law.
#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "solver/run/simulation.hpp"
#include "solver/sph/evaporation.hpp"
#include "solver/sph/recoil.hpp"
#include "tests/support/scenes.hpp"

using lpbf::sph::EvaporationLaw;

TEST(Evaporation, HertzKnudsenFluxAtTheBoilingPointIsTheAmbientPressuresFlux) {
  const EvaporationLaw law;   // Ti: T_b 3100 K, L_v 8.84 MJ/kg, M 47.9 g/mol, 1 atm
  // At T_b Clausius-Clapeyron gives p_sat = p_atm: q = 0.82 L_v p_atm sqrt(M / (2 pi R T_b)).
  EXPECT_NEAR(law.saturation_pressure_Pa(3100.0), 101325.0, 1e-9);
  EXPECT_NEAR(law.evaporation_flux_W_per_m2(3100.0), 3.9945017236e8, 1e-2);
  // The slope the step bound uses is the derivative of the flux.
  const double T = 2900.0, d = 1e-3;
  const double fd = (law.evaporation_flux_W_per_m2(T + d) - law.evaporation_flux_W_per_m2(T - d)) / (2 * d);
  EXPECT_NEAR(law.evaporation_flux_slope(T) / fd, 1.0, 1e-6);
}

TEST(Evaporation, RecoilUsesTheSameLawFromTheSameScene) {
  const auto scene = lpbf::io::load_scene_string("[material]\nboiling_K = 3315.0\n", "s.toml");
  const auto evap = EvaporationLaw::from_scene(scene);
  const auto recoil = lpbf::sph::RecoilLaw::from_scene(scene);
  for (const double T : {2000.0, 3315.0, 4000.0})
    EXPECT_EQ(recoil.evaporation_flux_W_per_m2(T), evap.evaporation_flux_W_per_m2(T));
}

namespace {
nlohmann::json run_plate(const char* physics) {
  lpbf::test::PlateScene p;
  p.power_W = 250.0;
  p.speed_m_per_s = 0.4;
  p.physics = physics;
  lpbf::core::Simulation sim(lpbf::io::load_scene_string(p.toml(), "plate.toml"));
  return sim.run();
}
}  // namespace

TEST(Evaporation, LedgerClosesWithTheEvaporativeLossOnABarePlate) {
  const auto with = run_plate(R"(["conduction", "phase_change", "evaporation"])");
  ASSERT_EQ(with["status"], "ok");
  const auto& e = with["modules"]["evaporation"];
  EXPECT_GT(e["evaporated_J"].get<double>(), 0.0);
  EXPECT_GT(e["surface_particles"].get<double>(), 0.0);
  EXPECT_LT(with["energy"]["max_balance_error_rel"].get<double>(), 1e-9);
  // The cap only guards at 1.5 T_b: Hertz-Knudsen keeps the surface below it here.
  EXPECT_EQ(e["temperature_cap_hits"].get<double>(), 0.0) << e.dump();
  EXPECT_FALSE(e.contains("warning"));
  EXPECT_LT(e["max_surface_T_K"].get<double>(), 1.5 * 3100.0);
  // Without the module the cap at T_b books the excess instead: more "evaporated", no module entry.
  const auto without = run_plate(R"(["conduction", "phase_change"])");
  EXPECT_FALSE(without["modules"].contains("evaporation"));
  RecordProperty("evaporated_J_hertz_knudsen", ::testing::PrintToString(with["energy"]["evaporated_J"].get<double>()));
  RecordProperty("evaporated_J_cap", ::testing::PrintToString(without["energy"]["evaporated_J"].get<double>()));
  RecordProperty("steps_limited_by", with["time_step"]["steps_limited_by"].dump());
}

TEST(Evaporation, RefusesAMovingGeometry) {
  lpbf::test::PlateScene p;
  p.physics = R"(["conduction", "phase_change", "evaporation", "melt_flow"])";
  EXPECT_THROW(lpbf::core::Simulation(lpbf::io::load_scene_string(p.toml(), "plate.toml")), lpbf::Error);
}
