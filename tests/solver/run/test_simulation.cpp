// The time loop end to end on small scenes: module selection (what is not enabled is neither
// allocated nor timed), the energy ledger, the active set, and the hard cases (boiling, a beam
// leaving the tile, a grain of ~20 particles).
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "solver/base/error.hpp"
#include "solver/run/simulation.hpp"
#include "solver/io/bed_file.hpp"
#include "solver/io/scene.hpp"
#include "tests/support/scenes.hpp"
#include "tests/support/scratch.hpp"

using lpbf::core::Simulation;

namespace {
std::string scene_text(const std::string& physics, const std::string& extra = "") {
  return lpbf::test::PlateScene{.interval_s = 0.05e-3, .physics = physics, .extra = extra}.toml();
}

nlohmann::json scene(const std::string& physics, std::vector<std::string> sets = {}, const std::string& extra = "") {
  return lpbf::io::load_scene_string(scene_text(physics, extra), "t.toml", sets);
}

std::string construction_error(const std::string& physics, std::vector<std::string> sets = {}) {
  try {
    Simulation sim(scene(physics, sets));
  } catch (const lpbf::Error& e) {
    return e.what();
  }
  return "";
}

constexpr const char* kThermal = R"(["conduction", "phase_change", "radiation", "plate_sink"])";
constexpr const char* kFull = R"(["conduction", "phase_change", "radiation", "plate_sink", "kinetics"])";
}  // namespace

TEST(Simulation, ModulesThatAreNotEnabledAllocateNothingAndTakeNoTime) {
  Simulation bare(scene(R"(["conduction"])"));
  const auto summary = bare.run();
  const auto& reg = bare.state().particles.registry;
  EXPECT_FALSE(reg.has("liquid_fraction"));
  EXPECT_FALSE(reg.owns_any("phase_change"));
  EXPECT_FALSE(reg.owns_any("radiation"));
  EXPECT_FALSE(reg.owns_any("plate_sink"));
  EXPECT_FALSE(reg.owns_any("kinetics"));
  EXPECT_TRUE(reg.owns_any("conduction"));
  for (const char* m : {"phase_change", "radiation", "plate_sink", "kinetics", "setup.radiation", "setup.plate_sink"})
    EXPECT_EQ(bare.seconds().count(m), 0u) << m;
  EXPECT_EQ(summary["physics"], nlohmann::json({"conduction"}));
  EXPECT_TRUE(summary["phases"].is_null());
  EXPECT_EQ(summary["energy"]["radiated_J"].get<double>(), 0.0);
  EXPECT_EQ(summary["energy"]["plate_J"].get<double>(), 0.0);

  Simulation full(scene(kFull));
  const auto s2 = full.run();
  const auto& reg2 = full.state().particles.registry;
  EXPECT_TRUE(reg2.has("liquid_fraction"));
  EXPECT_TRUE(reg2.owns_any("radiation"));
  EXPECT_TRUE(reg2.owns_any("plate_sink"));
  EXPECT_TRUE(reg2.has("kinetics.alpha_ms"));
  for (const char* m : {"phase_change", "radiation", "plate_sink", "conduction", "laser", "kinetics"})
    EXPECT_GT(full.seconds().at(m), 0.0) << m;
  EXPECT_FALSE(s2["phases"].is_null());
}

TEST(Simulation, EnableListIsValidatedAgainstModuleNeeds) {
  EXPECT_NE(construction_error(R"(["kinetics"])").find("\"kinetics\" needs \"conduction\""), std::string::npos);
  EXPECT_NE(construction_error(R"(["conduction", "recoil"])").find("\"recoil\" needs \"melt_flow\""), std::string::npos);
  EXPECT_NE(construction_error(R"(["conduction", "phase_change", "grain_contact"])").find("\"grain_contact\" needs \"melt_flow\""),
            std::string::npos);
  EXPECT_NE(construction_error(R"(["phase_change", "kinetics"])").find("needs \"conduction\""), std::string::npos);
  EXPECT_NE(construction_error(R"(["auto", "conduction"])").find("auto"), std::string::npos);
  EXPECT_NE(construction_error(kThermal, {"domain.plate_bottom=adiabatic"}).find("plate_bottom"), std::string::npos);
  Simulation automatic(scene(R"("auto")"));
  EXPECT_NE(automatic.auto_note().find("plate_sink"), std::string::npos);
  EXPECT_TRUE(automatic.state().is_enabled("phase_change"));
}

TEST(Simulation, LedgerClosesAndTheTrackMelts) {
  Simulation sim(scene(kThermal));
  const auto s = sim.run();
  EXPECT_EQ(s["status"], "ok");
  EXPECT_LT(s["energy"]["max_balance_error_rel"].get<double>(), 1e-9);
  EXPECT_GT(s["energy"]["plate_J"].get<double>(), 0.0);
  EXPECT_GT(s["energy"]["radiated_J"].get<double>(), 0.0);
  // absorbed = A P t_on when every ray lands on the plate
  const double on_s = 0.14e-3 / 0.6;
  EXPECT_NEAR(s["energy"]["laser_absorbed_J"].get<double>() / (0.35 * 114.0 * on_s), 1.0, 0.01);
  EXPECT_GT(s["melt_pool"]["width_m"].get<double>(), 50e-6);
  EXPECT_GT(s["melt_pool"]["depth_m"].get<double>(), 10e-6);
  EXPECT_EQ(s["time_step"]["steps_limited_by"].count("conduction"), 1u);
  EXPECT_EQ(s["provenance"]["scene_hash"].get<std::string>().size(), 64u);
}

TEST(Simulation, ActiveSetChangesNothingBeyondItsThreshold) {
  Simulation with(scene(kFull)), without(scene(kFull, {"numerics.active_set=false"}));
  const auto a = with.run(), b = without.run();
  const auto& Ta = with.state().particles.T_K;
  const auto& Tb = without.state().particles.T_K;
  ASSERT_EQ(Ta.size(), Tb.size());
  double diff = 0.0, rise = 0.0;
  for (std::size_t i = 0; i < Ta.size(); ++i) {
    diff = std::max(diff, std::abs(Ta[i] - Tb[i]));
    rise = std::max(rise, Tb[i] - 300.0);
  }
  RecordProperty("max_T_difference_K", ::testing::PrintToString(diff));
  RecordProperty("final_active_fraction", ::testing::PrintToString(a["active_set"]["final_fraction"].get<double>()));
  RecordProperty("wall_with_s", ::testing::PrintToString(a["timing"]["wall_s"].get<double>()));
  RecordProperty("wall_without_s", ::testing::PrintToString(b["timing"]["wall_s"].get<double>()));
  // Cold particles are within 1e-6 K of T_initial by definition; what they leave out is smaller.
  EXPECT_LT(diff, 1e-6);
  EXPECT_GT(rise, 1000.0);
  EXPECT_EQ(a["counts"]["steps"], b["counts"]["steps"]);
  EXPECT_NEAR(a["melt_pool"]["width_m"].get<double>(), b["melt_pool"]["width_m"].get<double>(), 1e-12);
  EXPECT_NEAR(a["energy"]["stored_J"].get<double>(), b["energy"]["stored_J"].get<double>(),
              1e-9 * b["energy"]["stored_J"].get<double>());
  EXPECT_LT(a["active_set"]["final_fraction"].get<double>(), 1.0 + 1e-12);
  // Phases of the melted region agree; the whole bed may differ by what the phase model does to
  // particles that never leave T_initial (the active set does not step them): at most the
  // room-temperature alpha' decomposition of the murgau table over the run (< 1e-5).
  for (const char* f : {"beta", "alpha_ms", "alpha_wid", "alpha_gb"}) {
    EXPECT_NEAR(a["phases"]["melted"][f].get<double>(), b["phases"]["melted"][f].get<double>(), 1e-9) << f;
    EXPECT_NEAR(a["phases"]["whole"][f].get<double>(), b["phases"]["whole"][f].get<double>(), 1e-5) << f;
  }
}

TEST(Simulation, EventDrivenKineticsMatchesTheEveryStepCoupling) {
  // The default coupling advances a particle's phase model only when its T moved 1 K (or after
  // 64 steps) and integrates the elapsed interval with T linear in time; the model itself
  // sub-steps by 5 K, so a 1 K trigger stays inside its own discretisation. Reference: every
  // active particle every step (kinetics_dT_K = 0). 1.5 ms of cooling takes the track through Ms,
  // so alpha' forms and the comparison covers the transformations, not just beta at the end.
  Simulation every(scene(kFull, {"numerics.kinetics_dT_K=0", "laser.cool_down_s=1.5e-3"}));
  Simulation events(scene(kFull, {"laser.cool_down_s=1.5e-3"}));
  const auto a = every.run(), b = events.run();
  ASSERT_EQ(a["counts"]["steps"], b["counts"]["steps"]);
  const auto& pa = every.state().phases;
  const auto& pb = events.state().phases;
  const std::size_t n = every.state().particles.n;
  double worst = 0.0;
  for (const auto& [fa, fb] : {std::pair{pa.beta, pb.beta}, std::pair{pa.alpha_ms, pb.alpha_ms},
                               std::pair{pa.alpha_wid, pb.alpha_wid}, std::pair{pa.alpha_gb, pb.alpha_gb}})
    for (std::size_t i = 0; i < n; ++i) worst = std::max(worst, std::abs(fa[i] - fb[i]));
  RecordProperty("max_particle_fraction_difference", ::testing::PrintToString(worst));
  std::fprintf(stderr, "max per-particle fraction difference %.3g\n", worst);
  // Per particle: two hundredths of a phase fraction; the reported means: half a percentage
  // point, well below the models' own disagreement with measured fractions (physics.md 1.8).
  EXPECT_LT(worst, 0.02);
  EXPECT_GT(a["phases"]["melted"]["alpha_ms"].get<double>(), 0.1);
  for (const char* f : {"beta", "alpha_ms", "alpha_wid", "alpha_gb"})
    for (const char* region : {"melted", "whole"})
      EXPECT_NEAR(a["phases"][region][f].get<double>(), b["phases"][region][f].get<double>(), 5e-3) << region << " " << f;
  // ... and the saving is real even on this small, everywhere-hot scene (measured 0.56 of the
  // particle-steps; 0.07 on the 160 000-particle sawtooth plate, where most of it is warm).
  const double advances_every = a["modules"]["kinetics"]["particle_advances"].get<double>();
  const double advances_events = b["modules"]["kinetics"]["particle_advances"].get<double>();
  RecordProperty("advance_ratio", ::testing::PrintToString(advances_events / advances_every));
  EXPECT_LT(advances_events, 0.8 * advances_every);
  // Thermal results do not depend on the coupling at all.
  EXPECT_EQ(a["melt_pool"]["width_m"], b["melt_pool"]["width_m"]);
  EXPECT_EQ(a["energy"]["stored_J"], b["energy"]["stored_J"]);
}

TEST(Simulation, FiveHundredWattsSlowScanIsCappedAtBoilingAndBooksEvaporation) {
  Simulation sim(scene(kThermal, {"laser.power_W=500", "laser.speed_m_per_s=0.2", "laser.cool_down_s=0.05e-3"}));
  const auto s = sim.run();
  EXPECT_EQ(s["status"], "ok");
  EXPECT_GT(s["energy"]["evaporated_J"].get<double>(), 0.0);
  EXPECT_LE(s["max_T_K"].get<double>(), 3100.0 + 1e-6);
  EXPECT_LT(s["energy"]["max_balance_error_rel"].get<double>(), 1e-9);
  for (double T : sim.state().particles.T_K) ASSERT_TRUE(std::isfinite(T) && T >= 300.0 - 1e-9 && T <= 3100.0 + 1e-6);
}

TEST(Simulation, BeamLeavingTheTileIsMissedNotLost) {
  Simulation sim(scene(kThermal, {"laser.path=[[0.2e-3, 0.1e-3], [0.6e-3, 0.1e-3]]"}));
  const auto s = sim.run();
  EXPECT_EQ(s["status"], "ok");
  const auto& laser = s["modules"]["laser"];
  EXPECT_GT(laser["missed_J"].get<double>(), 0.3 * laser["incident_J"].get<double>());
  EXPECT_NEAR(laser["absorbed_J"].get<double>() + 0.35 * laser["missed_J"].get<double>(),
              0.35 * laser["incident_J"].get<double>(), 1e-9 * laser["incident_J"].get<double>());
  EXPECT_LT(s["energy"]["max_balance_error_rel"].get<double>(), 1e-9);
  for (double T : sim.state().particles.T_K) ASSERT_TRUE(std::isfinite(T));
}

TEST(Simulation, GrainOfTwentyParticlesStaysFiniteBoundedConservative) {
  // One 35 um sphere (m = 2) resting on the plate at p = 10 um: about 22 particles, heated
  // straight from above; it must conduct into the plate through its contact.
  lpbf::io::Bed bed;
  bed.center_m = {{0.15e-3, 0.1e-3, 17.5e-6}};
  bed.orientation = {{1, 0, 0, 0}};
  bed.semi_axes_m = {{17.5e-6, 17.5e-6, 17.5e-6}};
  bed.shape_m = {2.0};
  bed.id = {0};
  bed.domain_size_m = {0.3e-3, 0.2e-3};
  bed.density_kg_per_m3 = 4420.0;
  bed.layer_height_m = 35e-6;
  bed.method = "file";
  const auto dir = lpbf::test::scratch_path("grain20");
  std::filesystem::create_directories(dir);
  lpbf::io::write_bed(dir / "bed.h5", bed);
  const std::string powder = "[powder]\nmethod = \"file\"\nbed_file = \"" + (dir / "bed.h5").string() +
                             "\"\ndiameter_m = [35e-6, 35e-6]\nlayer_thickness_m = 40e-6\n";
  Simulation sim(scene(kThermal, {"laser.path=[[0.1e-3, 0.1e-3], [0.2e-3, 0.1e-3]]", "laser.power_W=60"}, powder));
  std::size_t grain_particles = 0;
  const auto& p = sim.state().particles;
  for (std::size_t i = 0; i < p.n; ++i) grain_particles += p.grain_id[i] == 0;
  EXPECT_GE(grain_particles, 15u);
  EXPECT_LE(grain_particles, 30u);
  const auto s = sim.run();
  EXPECT_EQ(s["status"], "ok");
  EXPECT_EQ(s["counts"]["grains"], 1);
  // The bed is named in provenance by content, so a rebuilt file is a different case.
  const auto& bed_prov = s["provenance"]["bed"];
  EXPECT_EQ(bed_prov["method"], "file");
  EXPECT_EQ(bed_prov["grains"], 1);
  EXPECT_EQ(bed_prov["file_sha256"].get<std::string>().size(), 64u);
  EXPECT_EQ(std::filesystem::path(bed_prov["file"].get<std::string>()).filename(), "bed.h5");
  EXPECT_LT(s["energy"]["max_balance_error_rel"].get<double>(), 1e-9);
  double grain_peak = 0.0;
  for (std::size_t i = 0; i < p.n; ++i) {
    ASSERT_TRUE(std::isfinite(p.T_K[i]) && p.T_K[i] <= 3100.0 + 1e-6);
    if (p.grain_id[i] == 0) grain_peak = std::max(grain_peak, p.T_K[i]);
  }
  EXPECT_GT(grain_peak, 300.5);   // it was heated and it is still warmer than the start
  std::filesystem::remove_all(dir);
}
