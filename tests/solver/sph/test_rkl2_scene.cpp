// numerics.conduction_integrator = "rkl2" end to end: the energy ledger with super-steps, the
// melt pool and the cooling rate against the explicit run of the same scene, and the step
// statistics the summary reports.
#include <gtest/gtest.h>

#include "solver/run/simulation.hpp"
#include "solver/io/scene.hpp"
#include "tests/support/scenes.hpp"

using lpbf::core::Simulation;

namespace {
nlohmann::json run(std::vector<std::string> sets) {
  const auto text = lpbf::test::PlateScene{
      .interval_s = 0.05e-3,
      .physics = R"(["conduction", "phase_change", "radiation", "plate_sink", "kinetics"])"}.toml();
  Simulation sim(lpbf::io::load_scene_string(text, "t.toml", sets));
  return sim.run();
}
double rel(const nlohmann::json& a, const nlohmann::json& b, const char* group, const char* key) {
  return a[group][key].get<double>() / b[group][key].get<double>() - 1.0;
}
}  // namespace

TEST(Rkl2Scene, LedgerClosesWithSuperStepsAndThePoolIsTheExplicitOne) {
  const std::vector<std::string> common = {"numerics.conduction_dt_factor=0.25", "laser.cool_down_s=0.2e-3"};
  auto explicit_sets = common, rkl2_sets = common;
  rkl2_sets.push_back("numerics.conduction_integrator=rkl2");
  // The laser's travel per step stays the explicit run's (0.5 p): the source is held over the
  // stages at the step's start, and heating steps of 1.5 p move the melted volume by +1.9 %.
  const auto e = run(explicit_sets), r = run(rkl2_sets);
  ASSERT_EQ(r["status"], "ok");
  EXPECT_LT(r["energy"]["max_balance_error_rel"].get<double>(), 1e-9);
  const auto& integ = r["modules"]["conduction"]["integrator"];
  RecordProperty("steps_explicit", std::to_string(e["counts"]["steps"].get<long long>()));
  RecordProperty("steps_rkl2", std::to_string(r["counts"]["steps"].get<long long>()));
  RecordProperty("sweeps_rkl2", std::to_string(integ["sweeps"].get<long long>()));
  RecordProperty("stages_max", std::to_string(integ["stages_max"].get<long long>()));
  EXPECT_GT(integ["explicit_steps_per_step_max"].get<double>(), 3.0) << "the steps went past the explicit bound";
  EXPECT_EQ(e["modules"]["conduction"]["integrator"], "explicit");
  for (const char* key : {"width_m", "depth_m"}) {
    RecordProperty(std::string("melt_pool_") + key + "_rel", std::to_string(rel(r, e, "melt_pool", key)));
    EXPECT_NEAR(rel(r, e, "melt_pool", key), 0.0, 0.03) << key;
  }
  RecordProperty("melted_volume_rel", std::to_string(rel(r, e, "melt_pool", "melted_volume_m3")));
  EXPECT_NEAR(rel(r, e, "melt_pool", "melted_volume_m3"), 0.0, 0.02);
  EXPECT_NEAR(rel(r, e, "energy", "plate_J"), 0.0, 0.02);
}

// The acceptance against a converged explicit run: melted volume within 2 %, the median cooling
// rate at the solidus within 5 %, alpha' in the melt within 0.02. The explicit reference is the
// first-order Richardson limit of the runs at C_d = 0.02 and 0.01 (explicit Euler's error is
// linear in the step: on this scene the solidus rate moves -2.2 % from 0.025 to 0.01 and -0.65 %
// from 0.01 to 0.005, a ratio of 3.4 for step ratios 2.5 and 2), RKL2 runs with its defaults.
TEST(Rkl2Scene, MeltVolumeCoolingRateAndMartensiteMatchTheConvergedExplicitRun) {
  const std::string cool = "laser.cool_down_s=0.2e-3";
  const auto coarse = run({cool, "numerics.conduction_dt_factor=0.02"});
  const auto fine = run({cool, "numerics.conduction_dt_factor=0.01"});
  const auto r = run({cool, "numerics.conduction_dt_factor=0.25", "numerics.conduction_integrator=rkl2"});
  ASSERT_EQ(r["status"], "ok");
  EXPECT_LT(r["energy"]["max_balance_error_rel"].get<double>(), 1e-9);
  using P = nlohmann::json::json_pointer;
  const auto limit = [&](const P& path) { return 2.0 * fine[path].get<double>() - coarse[path].get<double>(); };
  const P volume("/melt_pool/melted_volume_m3"), rate("/cooling_rate_K_per_s/at_solidification/median"),
      alpha("/phases/melted/alpha_ms");
  const double dv = r[volume].get<double>() / limit(volume) - 1.0;
  const double dr = r[rate].get<double>() / limit(rate) - 1.0;
  const double da = r[alpha].get<double>() - limit(alpha);
  RecordProperty("melted_volume_rel", std::to_string(dv));
  RecordProperty("solidus_rate_rel", std::to_string(dr));
  RecordProperty("alpha_ms_diff", std::to_string(da));
  RecordProperty("steps_explicit_fine", std::to_string(fine["counts"]["steps"].get<long long>()));
  RecordProperty("steps_rkl2", std::to_string(r["counts"]["steps"].get<long long>()));
  ASSERT_GT(r["melt_pool"]["melted_particles"].get<long long>(), 300) << "the scene melts";
  EXPECT_NEAR(dv, 0.0, 0.02);
  EXPECT_NEAR(dr, 0.0, 0.05);
  EXPECT_NEAR(da, 0.0, 0.02);
  // The reference is converged enough to judge a 5 % tolerance by: its two runs differ by less.
  EXPECT_NEAR(fine[rate].get<double>() / coarse[rate].get<double>() - 1.0, 0.0, 0.02);
}
