// Synthetic recovery with the real solver (slow: ~100 solver cases): melted volumes simulated
// by `lpbf solve` at absorptivity 0.42 on a small bare-plate track are the "measurements";
// `lpbf calibrate` from 0.30 must find 0.42 again, in direct and in surrogate mode.
// The melted volume moves in steps of one particle (p^3 = 1e-15 m^3, ~0.2 % of these pools), so
// the objective is a fine staircase in the absorptivity: recovery is bounded by that, not by
// the optimiser; the stated bound 2e-3 is ~5 steps.
#include <fmt/core.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/campaign/helpers.hpp"

namespace {

using namespace lpbf::campaign::test;

const char* kTrack =
    "[domain]\nsize_m = [0.3e-3, 0.2e-3]\nplate_thickness_m = 60e-6\nplate_bottom = \"sink\"\n"
    "[laser]\npower_W = 150.0\nspot_diameter_m = 80e-6\nspeed_m_per_s = 0.8\npath = [[0.05e-3, 0.1e-3], [0.25e-3, 0.1e-3]]\n"
    "cool_down_s = 0.1e-3\n[numerics]\nspacing_m = 10e-6\n"
    "[physics]\nenable = [\"conduction\", \"phase_change\", \"radiation\", \"plate_sink\"]\n[output]\nsnapshots_s = []\n";

class SlowCalibrateSolver : public ::testing::TestWithParam<std::string> {};

TEST_P(SlowCalibrateSolver, RecoversAbsorptivityFromVolumesTheSolverSimulatedAtIt) {
  const auto dir = scratch("calibrate-solver-" + GetParam());
  write(dir / "track.toml", kTrack);
  std::string csv = "row,power_W,scan_speed_mm_s,melted_volume_um3\n";
  int row = 0;
  for (const auto& [P, v_mm_s] : {std::pair{100, 500}, std::pair{150, 1000}, std::pair{200, 800}}) {
    const auto out = fmt::format("truth{}", ++row);
    const auto r = run_lpbf({"solve", "track.toml", "--out", out, "--set", "material.absorptivity=0.42", "--set",
                             fmt::format("laser.power_W={}", P), "--set", fmt::format("laser.speed_m_per_s={}", v_mm_s * 1e-3)},
                            dir, {{"OMP_NUM_THREADS", "1"}});
    ASSERT_EQ(r.code, 0) << r.err;
    const auto s = nlohmann::json::parse(read(dir / out / "summary.json"));
    csv += fmt::format("{},{},{},{:.17g}\n", row, P, v_mm_s, s.at("melt_pool").at("melted_volume_m3").get<double>() * 1e18);
  }
  write(dir / "data.csv", csv);
  write(dir / "calib.toml", "[calibration]\nname = \"solver\"\nscene = \"track.toml\"\ndata = \"data.csv\"\nmode = \"" + GetParam() +
                                "\"\nxtol = 1e-4\n[[calibration.parameter]]\nkey = \"material.absorptivity\"\nstart = 0.30\n"
                                "bounds = [0.15, 0.85]\n[[calibration.input]]\ncolumn = \"power_W\"\nkey = \"laser.power_W\"\n"
                                "[[calibration.input]]\ncolumn = \"scan_speed_mm_s\"\nkey = \"laser.speed_m_per_s\"\nscale = 1e-3\n"
                                "[[calibration.target]]\ncolumn = \"melted_volume_um3\"\nquantity = \"melt_pool.melted_volume_m3\"\n"
                                "scale = 1e-18\nsd = 6e-15\n");
  const auto r = run_lpbf({"calibrate", "calib.toml", "--db", "c.db", "--out", "calib.json", "--jobs", "2"}, dir);
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const auto j = nlohmann::json::parse(read(dir / "calib.json"));
  const double a = j.at("parameters").at("material.absorptivity").get<double>();
  RecordProperty("absorptivity", fmt::format("{:.6f}", a));
  RecordProperty("solver_evaluations", j.at("runs").at("solver_evaluations").get<int>());
  EXPECT_NEAR(a, 0.42, 2e-3) << r.out;
}

INSTANTIATE_TEST_SUITE_P(Modes, SlowCalibrateSolver, ::testing::Values("direct", "surrogate"));

}  // namespace
