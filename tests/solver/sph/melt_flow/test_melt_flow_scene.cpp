// melt_flow inside the time loop: fields exist only when enabled, a melted track flows on the
// fast rate only where liquid, the thermal ledger still closes, particles stay finite.
#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "solver/base/error.hpp"
#include "solver/run/simulation.hpp"
#include "solver/sph/flow_region.hpp"
#include "solver/io/scene.hpp"

using lpbf::core::Simulation;

namespace {
// A 0.3 x 0.2 mm bare plate at p = 10 um under a short 114 W track, plus `sets`.
nlohmann::json scene(const std::string& physics, std::vector<std::string> sets = {}) {
  std::vector<std::string> all = {"domain.size_m=[0.3e-3, 0.2e-3]",     "domain.plate_thickness_m=60e-6",
                                  "laser.path=[[0.08e-3, 0.1e-3], [0.22e-3, 0.1e-3]]", "laser.cool_down_s=0.1e-3",
                                  "numerics.spacing_m=10e-6",          "output.snapshots_s=[]",
                                  "output.interval_s=0.05e-3",         "physics.enable=" + physics};
  all.insert(all.end(), sets.begin(), sets.end());
  return lpbf::io::load_scene_string("", "t.toml", all);
}
constexpr const char* kThermal = R"(["conduction", "phase_change", "radiation", "plate_sink"])";
constexpr const char* kFlow = R"(["conduction", "phase_change", "radiation", "plate_sink", "melt_flow"])";
}  // namespace

TEST(MeltFlowScene, NoFlowFieldExistsWithoutTheModule) {
  Simulation sim(scene(kThermal));
  sim.run();
  const auto& reg = sim.state().particles.registry;
  EXPECT_FALSE(reg.owns_any("melt_flow"));
  EXPECT_FALSE(reg.owns_any("grain_contact"));
  EXPECT_FALSE(reg.owns_any("recoil"));
  EXPECT_FALSE(reg.has("velocity_m_per_s"));
  EXPECT_FALSE(reg.has("force_N"));
  EXPECT_FALSE(reg.has("melt_flow.density"));
  for (const char* m : {"melt_flow", "recoil", "grain_contact"}) EXPECT_EQ(sim.seconds().count(m), 0u) << m;
  EXPECT_EQ(sim.state().published.get<lpbf::sph::FlowRegion>(), nullptr);
}

TEST(MeltFlowScene, RecoilWithoutMeltFlowIsAClearError) {
  try {
    Simulation sim(scene(R"(["conduction", "phase_change", "recoil"])"));
    FAIL() << "recoil without melt_flow was accepted";
  } catch (const lpbf::Error& e) {
    EXPECT_NE(std::string(e.what()).find("\"recoil\" needs \"melt_flow\""), std::string::npos) << e.what();
  }
}

TEST(MeltFlowScene, MeltedTrackFlowsOnItsOwnRateAndTheLedgerCloses) {
  Simulation sim(scene(kFlow));
  const auto& reg = sim.state().particles.registry;
  EXPECT_TRUE(reg.has("velocity_m_per_s"));
  EXPECT_TRUE(reg.has("melt_flow.density"));
  const auto s = sim.run();
  ASSERT_EQ(s["status"], "ok") << s.dump(2);
  const auto& mf = s["modules"]["melt_flow"];
  EXPECT_GT(mf["melted"].get<std::size_t>(), 10u);
  EXPECT_GT(mf["sub_steps"].get<std::size_t>(), s["counts"]["steps"].get<std::size_t>() / 4);
  EXPECT_GT(mf["flow_time_s"].get<double>(), 0.0);
  EXPECT_LT(mf["flow_time_s"].get<double>(), s["simulated_s"].get<double>() * (1 + 1e-12));
  EXPECT_LT(mf["max_density_error_rel"].get<double>(), 0.05);
  // Behind the beam the track froze again onto the substrate (no new bodies on a bare plate).
  EXPECT_GT(mf["frozen"].get<std::size_t>(), 0u);
  EXPECT_EQ(mf["new_bodies"], 0);
  EXPECT_LT(s["energy"]["max_balance_error_rel"].get<double>(), 1e-9);
  const auto& p = sim.state().particles;
  for (std::size_t i = 0; i < p.n; ++i) {
    ASSERT_TRUE(std::isfinite(p.x_m[i]) && std::isfinite(p.z_m[i]) && std::isfinite(p.vx_m_per_s[i]));
    ASSERT_GT(p.z_m[i], -61e-6);   // nothing sinks through the plate
    // Membership follows the solidus: flowing exactly where the liquid fraction is positive.
    ASSERT_EQ(p.grain_id[i] == lpbf::core::kLiquidGrain, p.liquid_fraction[i] > 0.0) << i;
    if (p.grain_id[i] != lpbf::core::kLiquidGrain) {
      ASSERT_EQ(p.grain_id[i], lpbf::core::kPlateGrain);
    }
  }
  RecordProperty("sub_steps", ::testing::PrintToString(mf["sub_steps"]));
  RecordProperty("thermal_steps", ::testing::PrintToString(s["counts"]["steps"]));
  RecordProperty("melted", ::testing::PrintToString(mf["melted"]));
  std::cout << mf.dump() << "\n";
}
