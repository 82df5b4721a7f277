// Radiation from surface particles (physics.md 6): surface area and view factor to the chamber,
// and the radiated power of an isolated hot body against eps sigma (T^4 - T0^4) A.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "solver/sph/radiation.hpp"
#include "tests/solver/sph/thermal_rig.hpp"

using lpbf::sph::SurfaceOptions;
using lpbf::sph::surface_geometry;
using lpbf::test::ThermalRig;

namespace {
constexpr double kP = 5e-6;
SurfaceOptions options(bool walls) { return {kP, 1.3 * kP, lpbf::sph::KernelKind::wendland_c2, walls, 32}; }
}  // namespace

TEST(Radiation, IsolatedBlockAreaConvergesToItsSurface) {
  // Faces are exact; the kernel-smoothed normal under-counts the 12 edges and 8 corners, an
  // error that falls like 1 / N with the block's N cells per side.
  double deficit[2];
  const std::size_t sizes[2] = {12, 24};
  for (int i = 0; i < 2; ++i) {
    ThermalRig rig(lpbf::core::MaterialSpec{}, false, kP);
    const std::size_t N = sizes[i];
    rig.add_block({0, 0, 0}, {N, N, N});
    rig.finalise(300.0);
    const auto g = surface_geometry(rig.s, rig.box, options(false));
    const double exact = 6.0 * std::pow(N * kP, 2);
    EXPECT_EQ(g.surface_particles, N * N * N - (N - 2) * (N - 2) * (N - 2));
    for (double F : g.view_factor) EXPECT_DOUBLE_EQ(F, 1.0);   // nothing else in the world
    deficit[i] = 1.0 - g.total_area_m2() / exact;
    RecordProperty("block_area_deficit_N" + std::to_string(N), std::to_string(deficit[i]));
  }
  EXPECT_GT(deficit[0], 0.0);
  EXPECT_LT(deficit[1], 0.06);
  EXPECT_NEAR(deficit[0] / deficit[1], 2.0, 0.3);   // first order in 1 / N: an edge effect
}

TEST(Radiation, IsolatedSphereAreaMatchesFourPiRSquared) {
  // A smooth surface: the staircase faces weighted by |n . d| sum to the true area.
  ThermalRig rig(lpbf::core::MaterialSpec{}, false, kP);
  const double R = 12.0 * kP;
  rig.add_block({-R - kP, -R - kP, -R - kP}, {26, 26, 26});
  std::size_t keep = 0;
  for (std::size_t i = 0; i < rig.s.n; ++i) {
    const double r2 = rig.s.x_m[i] * rig.s.x_m[i] + rig.s.y_m[i] * rig.s.y_m[i] + rig.s.z_m[i] * rig.s.z_m[i];
    if (r2 > R * R) continue;
    rig.s.x_m[keep] = rig.s.x_m[i];
    rig.s.y_m[keep] = rig.s.y_m[i];
    rig.s.z_m[keep] = rig.s.z_m[i];
    ++keep;
  }
  for (auto* v : {&rig.s.x_m, &rig.s.y_m, &rig.s.z_m, &rig.s.mass_kg}) v->resize(keep);
  rig.s.grain_id.resize(keep);
  rig.s.flags.resize(keep);
  rig.s.n = keep;
  rig.s.resize_geometry_registry();
  rig.finalise(300.0);
  const double R_eff = std::cbrt(3.0 * keep * kP * kP * kP / (4.0 * std::numbers::pi));
  const auto g = surface_geometry(rig.s, rig.box, options(false));
  RecordProperty("sphere_area_ratio", std::to_string(g.total_area_m2() / (4.0 * std::numbers::pi * R_eff * R_eff)));
  EXPECT_NEAR(g.total_area_m2() / (4.0 * std::numbers::pi * R_eff * R_eff), 1.0, 0.03);
}

TEST(Radiation, HotBlockRadiatesEpsSigmaT4Area) {
  // A highly conducting block (uniform T) cooling only by radiation: the energy it loses over the
  // run equals the integral of eps sigma (T^4 - T0^4) A dt with A its surface seen by the module.
  const double k = 1e3, rho = 4000.0, c = 700.0, eps = 0.32, T0 = 300.0;
  ThermalRig rig(lpbf::core::MaterialSpec::constant(k, rho, c, 0.0, 1878.0, 1933.0), false, kP);
  const std::size_t N = 16;
  rig.add_block({0, 0, 0}, {N, N, N});
  rig.finalise(1800.0);
  const auto g = surface_geometry(rig.s, rig.box, options(false));
  const double A = g.effective_area_m2();
  const double E0 = rig.stored_J();
  const double dt = rig.stable_dt(1800.0);
  double lumped_loss = 0.0;   // eps sigma (T^4 - T0^4) A dt with the block's mean T
  const double mc = rig.s.n * rho * kP * kP * kP * c;
  for (int n = 0; n < 2000; ++n) {
    const double Tm = 1800.0 + (rig.stored_J() - E0) / mc;
    lumped_loss += eps * lpbf::sph::kStefanBoltzmann * (std::pow(Tm, 4) - std::pow(T0, 4)) * A * dt;
    for (std::size_t i = 0; i < g.particle.size(); ++i) {
      const double T = rig.s.T_K[g.particle[i]];
      rig.s.power_W[g.particle[i]] -=
          eps * lpbf::sph::kStefanBoltzmann * g.area_m2[i] * g.view_factor[i] * (std::pow(T, 4) - std::pow(T0, 4));
    }
    rig.step(dt);
  }
  const double lost = E0 - rig.stored_J();
  EXPECT_GT(lost, 0.0);
  EXPECT_NEAR(lost / lumped_loss, 1.0, 1e-3);   // the block stays isothermal (Biot ~ 1e-6)
  // and the area the module radiates from is the block's surface within the edge error above
  EXPECT_NEAR(A / (6.0 * std::pow(N * kP, 2)), 1.0, 0.10);
}

TEST(Radiation, FlatPlateRadiatesFromItsTopOnlyAndGrainsShadeIt) {
  ThermalRig rig(lpbf::core::MaterialSpec{}, false, kP);
  const std::size_t N = 24;
  rig.add_block({0, 0, -4 * kP}, {N, N, 4});
  const std::size_t plate = rig.s.n;
  // A 7 x 7 x 7 "grain" standing one cell above the plate's centre.
  rig.add_block({8.5 * kP, 8.5 * kP, 1.0 * kP}, {7, 7, 7}, 0, 0);
  rig.finalise(300.0);
  const auto g = surface_geometry(rig.s, rig.box, options(true));
  double plate_area = 0.0, under = 1.0, far = 0.0;
  for (std::size_t i = 0; i < g.particle.size(); ++i) {
    const auto a = g.particle[i];
    if (a >= plate) continue;
    EXPECT_GT(rig.s.z_m[a], -kP);   // only the top layer of the plate
    plate_area += g.area_m2[i];
    const double dx = rig.s.x_m[a] - 12 * kP, dy = rig.s.y_m[a] - 12 * kP;
    if (std::hypot(dx, dy) < kP) under = std::min(under, g.view_factor[i]);
    if (std::hypot(dx, dy) > 10 * kP) {
      far = std::max(far, g.view_factor[i]);
      EXPECT_NEAR(g.area_m2[i], kP * kP, 1e-12 * kP * kP);   // beyond the grain's kernel reach: a flat face
    }
  }
  // The tile (lateral sides and bottom are material), less a little where the grain tilts the
  // plate's normals within the kernel support.
  EXPECT_NEAR(plate_area / (N * N * kP * kP), 1.0, 1e-3);
  EXPECT_LT(under, 0.2);          // under the grain: the sky is mostly hidden
  EXPECT_DOUBLE_EQ(far, 1.0);
}
