// A campaign over a powder scene with the real solver, end to end: the engine runs
// `lpbf bed` once (its JSON line lands in bed.stdout_json), then every laser setting runs
// `lpbf solve` on the cached bed file, and each case's SPH body holds exactly that bed's
// grains. A 0.15 mm tile of 35-40 um grains at p = 10 um keeps it to a few CPU seconds.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "helpers.hpp"
#include "tests/support/scenes.hpp"

using namespace lpbf::campaign::test;

TEST(PowderCampaign, RealBedIsBuiltOnceAndEveryCaseRunsOnIt) {
  const auto dir = scratch("powder-campaign");
  write(dir / "scene.toml", lpbf::test::PlateScene{.size_x_m = 0.15e-3,
                                                   .size_y_m = 0.15e-3,
                                                   .plate_thickness_m = 20e-6,
                                                   .power_W = 100.0,
                                                   .speed_m_per_s = 1.0,
                                                   .path = "[[0.03e-3, 0.075e-3], [0.12e-3, 0.075e-3]]",
                                                   .cool_down_s = 0.05e-3,
                                                   .snapshots_s = std::nullopt,
                                                   .physics = R"(["conduction"])",
                                                   .extra = "[powder]\nlayer_thickness_m = 50e-6\nseed = 2\n"}
                                .toml());
  // No [execution] solver: the engine runs this lpbf binary itself.
  write(dir / "d.toml", R"([campaign]
name = "powder"
scene = "scene.toml"
[[factor]]
key = "laser.power_W"
levels = [80.0, 120.0]
[sampling]
method = "grid"
[execution]
jobs = 1
)");
  const auto r = run_lpbf({"campaign", "run", "d.toml", "--db", "p.db", "--quiet"}, dir, {{"OMP_NUM_THREADS", "1"}});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto db = dir / "p.db";
  ASSERT_EQ(count(db, "SELECT count(*) FROM bed WHERE status = 'ok' AND length(sha256) = 64"), 1)
      << rows(db, "SELECT status, reason, stderr_tail FROM bed")[0];
  // The bed verb's stdout is the documented JSON object.
  const auto bed = nlohmann::json::parse(rows(db, "SELECT stdout_json FROM bed")[0]);
  for (const char* k : {"grains", "packing_fraction", "layer_height_m", "max_overlap_rel", "particles", "wall_s"})
    EXPECT_TRUE(bed.contains(k)) << k << " missing from " << bed.dump();
  const long grains = bed.at("grains").get<long>();
  EXPECT_GT(grains, 0);
  EXPECT_GT(bed.at("packing_fraction").get<double>(), 0.2);
  EXPECT_LT(bed.at("max_overlap_rel").get<double>(), 0.01);
  EXPECT_TRUE(bed.at("dem").at("settled").get<bool>());
  // Both cases finished on that bed (solve cannot rain a bed itself): its grain count.
  EXPECT_EQ(count(db, "SELECT count(*) FROM result WHERE status = 'ok'"), 2);
  EXPECT_EQ(count(db, "SELECT count(*) FROM result WHERE summary_json ->> '$.counts.grains' = " + std::to_string(grains)), 2);
  EXPECT_EQ(count(db, "SELECT count(*) FROM attempt WHERE solver_command_json LIKE '%powder.method=file%'"), 2);
  // The SPH body is the bed's grains plus the plate: more particles than the grains alone.
  EXPECT_EQ(count(db, "SELECT count(*) FROM result WHERE summary_json ->> '$.counts.particles' > " +
                          std::to_string(bed.at("particles").get<long>())),
            2);
}
