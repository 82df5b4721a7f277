// scripts/plot_case.py on a synthetic fields.h5 (written with h5py in the layout of
// solver/io/snapshot_writer): a 10 um lattice whose peak T falls off from a line along x, so the
// particles at or above the solidus are known by counting; the script reports that count, reads
// the solidus from summary.json, writes CASE_DIR/melt_pool.png, and names a case without fields.
#include <cmath>

#include <fmt/core.h>
#include <gtest/gtest.h>

#include "report_fixture.hpp"

namespace {

using namespace lpbf::report::test;

const char* kMakeFields = R"py(import h5py, numpy as np, sys
h = 10e-6
x, y, z = np.meshgrid(np.arange(20) * h, np.arange(12) * h, -np.arange(8) * h, indexing="ij")
pos = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
r = np.hypot(pos[:, 1] - 55e-6, pos[:, 2])          # distance from the track line y = 55 um, z = 0
peak = 3000.0 - 1e13 * r * r                           # 1900 K at r = 10.5 um
with h5py.File(sys.argv[1] + "/fields.h5", "w") as f:
    g = f.create_group("snapshot_0000")
    g.attrs["time_s"] = 1e-3
    g["positions"] = pos
    g["T_K"] = np.full(len(pos), 300.0)
    g["peak_T_K"] = peak
    g["alpha_ms"] = np.where(peak > 1900.0, 0.9, 0.0)
)py";

TEST(PlotCase, DrawsPeakTemperatureAndPhasesWithTheSolidusOfTheCase) {
  const auto dir = scratch("plot-case");
  fs::create_directories(dir / "case");
  write(dir / "make_fields.py", kMakeFields);
  ASSERT_EQ(run_program({"/usr/bin/python3", "make_fields.py", (dir / "case").string()}, dir).code, 0);
  write(dir / "case" / "summary.json",
        R"({"cooling_rate_K_per_s": {"at_solidification": {"definition": "secant from 1900 K to 1890 K"}}})");
  // Expected: lattice points with 3000 - 1e13 r^2 >= 1900, r^2 <= 1.1e-10 m^2.
  int melted = 0;
  for (int j = 0; j < 12; ++j)
    for (int k = 0; k < 8; ++k) {
      const double dy = j * 10e-6 - 55e-6, dz = k * 10e-6, r2 = dy * dy + dz * dz;
      if (3000.0 - 1e13 * r2 >= 1900.0) melted += 20;
    }
  ASSERT_GT(melted, 0);
  const auto script = std::string(LPBF_SOURCE_DIR) + "/scripts/plot_case.py";
  const auto r = run_program({"/usr/bin/python3", script, (dir / "case").string()}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(fmt::format("{} of 1920 particles melted", melted)), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("solidus 1900 K"), std::string::npos) << "read from summary.json: " << r.out;
  ASSERT_TRUE(fs::exists(dir / "case" / "melt_pool.png"));
  EXPECT_GT(fs::file_size(dir / "case" / "melt_pool.png"), 10000u);

  fs::create_directories(dir / "bare");
  const auto none = run_program({"/usr/bin/python3", script, (dir / "bare").string()}, dir);
  EXPECT_NE(none.code, 0);
  EXPECT_NE(none.err.find("kept no fields"), std::string::npos) << none.err;
}

}  // namespace
