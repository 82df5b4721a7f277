// Rung 0 as a whole case (physics.enable = ["analytic"]): the summary must be the Eagar-Tsai
// solution of the scene's laser (docs/laser-and-metrics.md reference numbers, themselves checked
// against Rosenthal / physics.md 11.1 in test_eagar_tsai.cpp), the effective properties of the
// temperature-dependent preset must be the closed-form means of the physics.md section 4 fits,
// the rung runs alone, and `lpbf solve` on it builds no particles.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "solver/base/error.hpp"
#include "solver/run/simulation.hpp"
#include "solver/io/scene.hpp"
#include "solver/metrics/analytic_case.hpp"
#include "tests/support/scratch.hpp"

using namespace lpbf;
using nlohmann::json;

namespace {

// physics.md 11.1 case: A P = 0.35 x 114 W = 39.9 W, 150 um spot (w = 75 um), 0.6 m/s, k = 25,
// rho c = 4000 x 700 = 2.8e6, T0 = 300 K; a straight 0.5 mm track.
constexpr const char* kPinnedScene = R"(
[material]
conductivity_W_per_mK = 25.0
density_kg_per_m3 = 4000.0
specific_heat_J_per_kgK = 700.0
absorptivity = 0.35
[laser]
power_W = 114.0
spot_diameter_m = 150e-6
speed_m_per_s = 0.6
path = [[0.1e-3, 0.18e-3], [0.6e-3, 0.18e-3]]
[physics]
enable = ["analytic"]
)";

json scene(const char* text = kPinnedScene) { return io::load_scene_string(text, "analytic-test.toml"); }

}  // namespace

TEST(AnalyticCase, SummaryIsTheEagarTsaiSolutionOfTheScene) {
  const json s = metrics::solve_analytic(scene());
  EXPECT_EQ(s["status"], "ok");
  EXPECT_EQ(s["physics"], json::array({"analytic"}));
  // The same model built by hand from the scene's numbers.
  const metrics::EagarTsai et({39.9, 0.6, 75e-6, 25.0, 2.8e6, 300.0});
  const auto pool = et.melt_pool(1878.0);
  const auto& mp = s["melt_pool"];
  EXPECT_DOUBLE_EQ(mp["width_m"].get<double>(), pool.width_m);
  EXPECT_DOUBLE_EQ(mp["depth_m"].get<double>(), pool.depth_m);
  EXPECT_DOUBLE_EQ(mp["length_m"].get<double>(), pool.length_m);
  EXPECT_DOUBLE_EQ(mp["max_T_K"].get<double>(), pool.max_T_K);
  EXPECT_NEAR(mp["melted_volume_m3"].get<double>(), pool.cross_section_m2 * 0.5e-3, 1e-9 * pool.cross_section_m2 * 0.5e-3);
  // docs/laser-and-metrics.md "Rung 0": 137.8 x 39.4 x 195.6 um, peak 5235 K, T_beta -> Ms median
  // 1.26e6 K/s, 5.8e6 K/s leaving the solidus.
  EXPECT_NEAR(mp["width_m"].get<double>(), 137.8e-6, 0.06e-6);
  EXPECT_NEAR(mp["depth_m"].get<double>(), 39.4e-6, 0.06e-6);
  EXPECT_NEAR(mp["length_m"].get<double>(), 195.6e-6, 0.06e-6);
  EXPECT_NEAR(mp["max_T_K"].get<double>(), 5235.0, 0.6);
  EXPECT_NEAR(s["cooling_rate_K_per_s"]["median"].get<double>(), 1.26e6, 0.006e6);
  EXPECT_NEAR(s["cooling_rate_K_per_s"]["at_solidification"]["median"].get<double>(), 5.8e6, 0.06e6);
  EXPECT_EQ(mp["regime"], "conduction");
  // What the model cannot give is null, not a number; nothing is allocated, nothing is stepped.
  EXPECT_TRUE(s["phases"].is_null());
  EXPECT_FALSE(mp.contains("keyhole_depth_m"));
  EXPECT_EQ(s["counts"]["particles"], 0);
  EXPECT_EQ(s["counts"]["steps"], 0);
  EXPECT_TRUE(s["fields"].empty());
  EXPECT_EQ(s["timing"]["per_module_s"].size(), 1u);
  EXPECT_TRUE(s["timing"]["per_module_s"].contains("analytic"));
  // Absorbed energy: A P over the 0.5 mm / 0.6 m/s exposure.
  EXPECT_NEAR(s["energy"]["laser_absorbed_J"].get<double>(), 39.9 * 0.5e-3 / 0.6, 1e-12);
}

TEST(AnalyticCase, PresetPropertiesAreTheMeansOfTheFitsUpToTheSolidus) {
  const json sc = scene(R"(
[laser]
power_W = 150.0
[physics]
enable = ["analytic"]
)");
  const auto in = metrics::analytic_inputs(sc);
  // physics.md table 4, integrated in closed form from T0 = 300 K to the solidus 1878 K with the
  // branch switch at 1268 K.
  const double T0 = 300.0, Tb = 1268.0, Ts = 1878.0;
  auto lin = [](double a, double b, double t0, double t1) { return a * (t1 - t0) + 0.5 * b * (t1 * t1 - t0 * t0); };
  const double k_mean = (lin(1.2595, 0.0157, T0, Tb) + lin(3.5127, 0.0127, Tb, Ts)) / (Ts - T0);
  const double cp_mean = (lin(483.04, 0.215, T0, Tb) + lin(412.7, 0.1801, Tb, Ts)) / (Ts - T0);
  const double rho0 = 4420.0 - 0.154 * (T0 - 298.0);
  EXPECT_NEAR(in.conductivity_W_per_mK, k_mean, 1e-6 * k_mean);
  EXPECT_NEAR(in.volumetric_heat_J_per_m3K, rho0 * cp_mean, 1e-9 * rho0 * cp_mean);
  EXPECT_DOUBLE_EQ(in.absorbed_power_W, 0.35 * 150.0);
  EXPECT_DOUBLE_EQ(in.beam_radius_m, 75e-6);
  EXPECT_DOUBLE_EQ(in.ambient_T_K, 300.0);
}

TEST(AnalyticCase, RunsAloneAndNeverAsAParticleTimeLoop) {
  const json base = scene();
  for (const char* other : {"conduction", "kinetics"}) {
    try {
      core::resolve_modules({"analytic", other}, base);
      FAIL() << "analytic + " << other << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("cannot be combined"), std::string::npos) << e.what();
    }
  }
  EXPECT_NE(core::whole_case_model(base), nullptr);
  json thermal = base;
  thermal["physics"]["enable"] = json::array({"conduction"});
  EXPECT_EQ(core::whole_case_model(thermal), nullptr);
  EXPECT_THROW(core::Simulation{base}, Error);
}

TEST(AnalyticCase, SolveVerbWritesTheSummaryWithoutParticles) {
  namespace fs = std::filesystem;
  const fs::path dir = test::scratch_path("analytic_solve");
  fs::create_directories(dir);
  {
    std::ofstream(dir / "scene.toml") << kPinnedScene;
  }
  const std::string cmd = std::string(LPBF_BINARY) + " solve " + (dir / "scene.toml").string() + " --out " +
                          (dir / "out").string() + " 2> " + (dir / "err.txt").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(dir / "out" / "summary.json");
  const json s = json::parse(in);
  EXPECT_EQ(s["status"], "ok");
  EXPECT_EQ(s["physics"], json::array({"analytic"}));
  EXPECT_EQ(s["counts"]["particles"], 0);
  EXPECT_NEAR(s["melt_pool"]["width_m"].get<double>(), 137.8e-6, 0.06e-6);
  // No particle path ran: no time step and only the analytic module in the timing (a wall-time
  // bound here failed on a loaded machine; the cost is bench material).
  EXPECT_EQ(s["counts"]["steps"], 0);
  EXPECT_EQ(s["timing"]["per_module_s"].size(), 1u);
  EXPECT_TRUE(s["timing"]["per_module_s"].contains("analytic"));
  EXPECT_FALSE(fs::exists(dir / "out" / "fields.h5"));
  fs::remove_all(dir);
}
