// The graded plate lattice (core/lattice.hpp, PlateLayout) and the conduction pair form between
// unequal particles (conduction_operator.hpp, "Unequal particles"): the layers tile the plate,
// enthalpy is conserved to round-off across 1p -> 2p -> 4p interfaces, a 1-D slab whose
// resolution steps from p to 2p to 4p follows the erfc solution of a semi-infinite solid, and a
// bare-plate track on a graded plate matches Eagar-Tsai as the uniform plate does.
#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/core.h>
#include <gtest/gtest.h>

#include "solver/base/error.hpp"
#include "solver/core/lattice.hpp"
#include "solver/core/run_config.hpp"
#include "solver/io/scene.hpp"
#include "solver/metrics/eagar_tsai.hpp"
#include "solver/run/geometry.hpp"
#include "solver/run/memory_estimate.hpp"
#include "solver/run/simulation.hpp"
#include "tests/solver/sph/thermal_rig.hpp"
#include "tests/support/scenes.hpp"

using lpbf::core::MaterialSpec;
using lpbf::test::ThermalRig;
namespace flag = lpbf::core::flag;

namespace {
constexpr double kP = 5e-6;

struct PlateCase {
  lpbf::core::RunConfig c;
  lpbf::core::PlateGrading grading;
};
PlateCase plate_config(double depth_m, int levels, std::size_t layer_cells) {
  PlateCase pc;
  pc.c.spacing_m = kP;
  pc.c.size_x_m = 80 * kP;
  pc.c.size_y_m = 40 * kP;
  pc.c.plate_thickness_m = 200e-6;
  pc.grading = {depth_m, levels, layer_cells};
  return pc;
}
lpbf::core::PlateLayout layout_of(const PlateCase& pc) { return lpbf::core::plate_layout(pc.c, pc.grading); }
}  // namespace

TEST(GradedLattice, LayersTileThePlateAndRespectTheRules) {
  // 200 um = 40 p: 4 p fine, then 2 cells of 2p and of 4p, and the rest (3 cells) at 8p.
  const auto pc = plate_config(20e-6, 3, 2);
  const auto& c = pc.c;
  const auto layout = layout_of(pc);
  ASSERT_EQ(layout.layers.size(), 4u);
  double volume = 0.0, z = -c.plate_thickness_m;
  for (std::size_t i = 0; i < layout.layers.size(); ++i) {
    const auto& l = layout.layers[i];
    EXPECT_NEAR(l.z_lo_m, z, 1e-15) << "layer " << i << " starts where the one below ends";
    z = l.z_hi_m;
    EXPECT_NEAR(l.z_hi_m - l.z_lo_m, double(l.cells[2]) * l.spacing_m, 1e-15);
    EXPECT_NEAR(double(l.cells[0]) * l.spacing_m, c.size_x_m, 1e-15);
    EXPECT_NEAR(double(l.cells[1]) * l.spacing_m, c.size_y_m, 1e-15);
    if (i + 1 < layout.layers.size()) {
      EXPECT_DOUBLE_EQ(l.spacing_m, 2.0 * layout.layers[i + 1].spacing_m);
    }
    if (l.spacing_m > kP) {
      EXPECT_GE(l.cells[2], 2u) << "a coarse layer at least 2 of its own cells thick";
    }
    volume += double(l.particles()) * std::pow(l.spacing_m, 3);
  }
  EXPECT_EQ(z, 0.0);
  EXPECT_NEAR(volume, c.size_x_m * c.size_y_m * c.plate_thickness_m, 1e-9 * volume);
  EXPECT_GE(layout.graded_depth_m(), 20e-6 - 1e-15) << "the fine layer reaches at least the graded depth";
  EXPECT_DOUBLE_EQ(layout.bottom_spacing_m(), 8 * kP);
  EXPECT_DOUBLE_EQ(layout.spacing_at(-1e-6), kP);
  EXPECT_DOUBLE_EQ(layout.spacing_at(-199e-6), layout.bottom_spacing_m());
  // Uniform by default; a plate too thin for one coarse layer is refused naming the key.
  EXPECT_FALSE(layout_of(plate_config(0.0, 3, 4)).graded());
  try {
    layout_of(plate_config(190e-6, 3, 4));
    ADD_FAILURE() << "expected a refusal";
  } catch (const lpbf::Error& e) {
    EXPECT_NE(std::string(e.what()).find("domain.plate_graded_depth_m"), std::string::npos) << e.what();
  }
}

TEST(GradedLattice, HotSpotThroughOneTwoFourPConservesEnthalpy) {
  // Closed, adiabatic 1p / 2p / 4p stack (16 p square): a hot spot in the fine layer just above
  // the interface diffuses into both coarse layers; every pair power is antisymmetric, so the
  // total enthalpy holds to round-off.
  const double k = 25.0, rho = 4000.0, c = 700.0;
  ThermalRig rig(MaterialSpec::constant(k, rho, c, 0.0, 1878.0, 1933.0), false, kP);
  rig.add_block({0, 0, -32 * kP}, {4, 4, 4}, 0, lpbf::core::kPlateGrain, 4 * kP);
  rig.add_block({0, 0, -16 * kP}, {8, 8, 4}, 0, lpbf::core::kPlateGrain, 2 * kP);
  rig.add_block({0, 0, -8 * kP}, {16, 16, 8});
  rig.finalise(300.0);
  for (std::size_t i = 0; i < rig.s.n; ++i) {
    const double dx = rig.s.x_m[i] - 8 * kP, dy = rig.s.y_m[i] - 8 * kP, dz = rig.s.z_m[i] + 7 * kP;
    if (dx * dx + dy * dy + dz * dz < 9 * kP * kP) rig.set_T(i, 1500.0);
  }
  const double E0 = rig.stored_J();
  const double dt = rig.stable_dt(300.0);
  for (int n = 0; n < 3000; ++n) rig.step(dt);
  const double E = rig.stored_J();
  RecordProperty("enthalpy_drift_rel", ::testing::PrintToString((E - E0) / E0));
  EXPECT_LT(std::abs(E - E0) / E0, 1e-9);
  // The heat did cross both interfaces.
  double T_coarsest = 0.0;
  for (std::size_t i = 0; i < rig.s.n; ++i)
    if (rig.s.z_m[i] < -16 * kP) T_coarsest = std::max(T_coarsest, rig.s.T_K[i]);
  EXPECT_GT(T_coarsest, 301.0);
}

namespace {
// Largest eigenvalue of -dT/dt = M^-1 L T (M: the particles' own heat capacities) by power
// iteration: the explicit step is stable below 2 / lambda.
double lambda_max(ThermalRig& rig, double c) {
  const std::size_t n = rig.s.n;
  std::vector<double> x(n, 0.0), P(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = std::sin(1.7 * double(i) + 0.3 * double(i % 7));
  double lambda = 0.0;
  for (int it = 0; it < 400; ++it) {
    std::fill(P.begin(), P.end(), 0.0);
    rig.op.add_power(x.data(), rig.s.k_W_per_mK.data(), P.data(), rig.rows.data(), n);
    double dot = 0.0, norm = 0.0, len = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double y = -P[i] / (rig.s.mass_kg[i] * c);
      dot += y * x[i] * rig.s.mass_kg[i];   // the M inner product makes M^-1 L symmetric
      norm += x[i] * x[i] * rig.s.mass_kg[i];
      P[i] = y;
    }
    lambda = dot / norm;
    for (std::size_t i = 0; i < n; ++i) len += P[i] * P[i] * rig.s.mass_kg[i];
    for (std::size_t i = 0; i < n; ++i) x[i] = P[i] / std::sqrt(len);
  }
  return lambda;
}
}  // namespace

TEST(GradedLattice, InterfacesKeepTheExplicitStepWithinItsBound) {
  // The solver bounds the step by the fine h, C_d rho c h^2 / k, and the largest factor a scene
  // uses is C_d = 0.25 (designs/seed-scene.toml; the uniform lattice's limit is 0.29). The
  // interfaces raise the operator's largest eigenvalue (measured +1.0 % over the uniform
  // lattice): the step at C_d = 0.25 must stay below the graded stack's limit 2 / lambda.
  const double k = 25.0, rho = 4000.0, c = 700.0;
  const auto spec = MaterialSpec::constant(k, rho, c, 0.0, 1878.0, 1933.0);
  ThermalRig graded(spec, false, kP), uniform(spec, false, kP);
  graded.add_block({0, 0, -32 * kP}, {4, 4, 4}, 0, lpbf::core::kPlateGrain, 4 * kP);
  graded.add_block({0, 0, -16 * kP}, {8, 8, 4}, 0, lpbf::core::kPlateGrain, 2 * kP);
  graded.add_block({0, 0, -8 * kP}, {16, 16, 8});
  graded.finalise(300.0);
  uniform.add_block({0, 0, -8 * kP}, {16, 16, 8});
  uniform.finalise(300.0);
  const double lg = lambda_max(graded, c), lu = lambda_max(uniform, c);
  RecordProperty("lambda_graded_over_uniform", fmt::format("{:.6g}", lg / lu));
  const double limit_factor = 2.0 / lg / graded.stable_dt(300.0, 1.0);
  RecordProperty("graded_limit_C_d", fmt::format("{:.4g}", limit_factor));
  EXPECT_GT(limit_factor, 0.25);
}

TEST(GradedLattice, SlabWithResolutionStepsMatchesErfcProfile) {
  // physics.md 11.2: surface held at T_s from t = 0, body at T_ref:
  //   T = T_ref + (T_s - T_ref) erfc(x / (2 sqrt(alpha t))).
  // Column periodic in x, y (32 p square): 8 p of fine particles, 4 cells of 2p, then 10 cells of
  // 4p (erfc = 8e-5 at the bottom); three Dirichlet layers at p above z = 0, whose first
  // layer, z_s = p / 2, is the discrete boundary surface (as in the uniform erfc test).
  const double k = 25.0, rho = 4000.0, c = 700.0, alpha = k / (rho * c);
  ThermalRig rig(MaterialSpec::constant(k, rho, c, 0.0, 1878.0, 1933.0), false, kP);
  const double T0 = 300.0, Ts = 1300.0, dT = Ts - T0;
  const std::size_t lateral = 32;
  const double L = lateral * kP;
  rig.add_block({0, 0, -56 * kP}, {lateral / 4, lateral / 4, 10}, 0, lpbf::core::kPlateGrain, 4 * kP);
  rig.add_block({0, 0, -16 * kP}, {lateral / 2, lateral / 2, 4}, 0, lpbf::core::kPlateGrain, 2 * kP);
  rig.add_block({0, 0, -8 * kP}, {lateral, lateral, 8});
  const std::size_t first_fixed = rig.s.n;
  rig.add_block({0, 0, 0}, {lateral, lateral, 3}, flag::fixed_T);
  rig.finalise(T0, true, {0, 0}, {L, L});
  for (std::size_t i = first_fixed; i < rig.s.n; ++i) rig.set_T(i, Ts);
  const double dt = rig.stable_dt(T0);
  const double t_end = std::pow(10.0 * kP, 2) / alpha;   // diffusion length 2 sqrt(alpha t) = 20 p
  const auto steps = static_cast<std::size_t>(std::ceil(t_end / dt));
  for (std::size_t n = 0; n < steps; ++n) rig.step(dt);
  const double surface = 0.5 * kP;
  double max_err = 0.0, max_err_coarse = 0.0;
  for (std::size_t i = 0; i < rig.s.n; ++i) {
    if (rig.s.flags[i] & flag::fixed_T) continue;
    const double depth = surface - rig.s.z_m[i];
    const double exact = T0 + dT * std::erfc(depth / (2.0 * std::sqrt(alpha * rig.t_s)));
    const double err = std::abs(rig.s.T_K[i] - exact);
    max_err = std::max(max_err, err);
    if (rig.s.z_m[i] < -8 * kP) max_err_coarse = std::max(max_err_coarse, err);
  }
  RecordProperty("profile_max_err_over_dT", ::testing::PrintToString(max_err / dT));
  RecordProperty("coarse_max_err_over_dT", ::testing::PrintToString(max_err_coarse / dT));
  EXPECT_LT(max_err, 0.01 * dT) << "profile";
}

namespace {
struct Pool {
  double width_m, depth_m, balance, particles, coarse;
};

// The bare-plate track of test_track_validation.cpp (constant properties, boiling cap lifted,
// no radiation, sink below 200 um), on a smaller tile with a 0.35 mm track so it runs in seconds.
Pool bare_plate_track(double p, const std::vector<std::string>& extra) {
  auto track = lpbf::test::eagar_tsai_track(0.56e-3, 0.3e-3, 200e-6, "[[0.1e-3, 0.15e-3], [0.45e-3, 0.15e-3]]");
  track.spacing_m = p;
  const auto scene = lpbf::io::load_scene_string(track.toml(), "track.toml", extra);
  lpbf::core::Simulation sim(scene);
  const auto s = sim.run();
  EXPECT_EQ(s["status"], "ok");
  const auto& cond = s["modules"]["conduction"];
  return {s["melt_pool"]["width_m"].get<double>(), s["melt_pool"]["depth_m"].get<double>(),
          s["energy"]["max_balance_error_rel"].get<double>(), s["counts"]["particles"].get<double>(),
          cond.contains("graded_plate") ? cond["graded_plate"]["coarse_particles"].get<double>() : 0.0};
}
}  // namespace

TEST(GradedLattice, BarePlateTrackMatchesEagarTsaiOnTheGradedPlate) {
  // p = 10 um (a few seconds; docs/thermal-solver.md has p = 5 um as a whole run). The Eagar-
  // Tsai pool is 39 um deep: p down to twice that (80 um), 2p below it to the sink (the plate
  // is too thin for a 4p layer of 3 cells under 3 cells of 2p).
  const lpbf::metrics::EagarTsai et({0.35 * 114.0, 0.6, 75e-6, 25.0, 2.8e6, 300.0});
  const auto ref = et.melt_pool(1878.0);
  const Pool pool = bare_plate_track(10e-6, {"domain.plate_graded_depth_m=80e-6", "domain.plate_graded_levels=2",
                                             "domain.plate_graded_layer_cells=3"});
  const double width_err = pool.width_m / ref.width_m - 1.0, depth_err = pool.depth_m / ref.depth_m - 1.0;
  RecordProperty("width_err", ::testing::PrintToString(width_err));
  RecordProperty("depth_err", ::testing::PrintToString(depth_err));
  RecordProperty("particles", ::testing::PrintToString(pool.particles));
  EXPECT_GT(pool.coarse, 0.0) << "the plate is graded";
  EXPECT_LT(std::abs(width_err), 0.05) << "width";
  EXPECT_LT(std::abs(depth_err), 0.10) << "depth";
  EXPECT_LT(pool.balance, 1e-9);
}

TEST(GradedLattice, PoolReachingTheCoarseLayersStopsTheRun) {
  // The same track with the coarse lattice starting 10 um under the top, inside the pool.
  const auto track = lpbf::test::eagar_tsai_track(0.4e-3, 0.2e-3, 90e-6, "[[0.1e-3, 0.1e-3], [0.3e-3, 0.1e-3]]");
  lpbf::core::Simulation sim(lpbf::io::load_scene_string(
      track.toml(), "track.toml", {"domain.plate_graded_depth_m=10e-6", "domain.plate_graded_levels=1"}));
  try {
    sim.run();
    ADD_FAILURE() << "expected the run to stop";
  } catch (const lpbf::Error& e) {
    EXPECT_NE(std::string(e.what()).find("domain.plate_graded_depth_m"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("solidus"), std::string::npos) << e.what();
  }
}

// Moving geometry cannot use the graded pair form (built once, frozen path only): the scene is
// refused before any geometry is built. The bed file does not exist, so a refusal that came only
// after the geometry (a rain there can take minutes) would report the missing file instead.
TEST(GradedLattice, MovingGeometryOnAGradedPlateIsRefusedBeforeTheBedIsBuilt) {
  const auto track = lpbf::test::eagar_tsai_track(0.4e-3, 0.2e-3, 90e-6, "[[0.1e-3, 0.1e-3], [0.3e-3, 0.1e-3]]");
  const std::vector<std::string> sets = {"domain.plate_graded_depth_m=10e-6", "domain.plate_graded_levels=1",
                                         "powder.method=\"file\"", "powder.bed_file=\"no-such-bed.h5\"",
                                         "physics.enable=[\"conduction\",\"phase_change\",\"melt_flow\"]"};
  try {
    lpbf::core::Simulation sim(lpbf::io::load_scene_string(track.toml(), "track.toml", sets));
    ADD_FAILURE() << "expected the scene to be refused";
  } catch (const lpbf::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("domain.plate_graded_depth_m"), std::string::npos) << what;
    EXPECT_NE(what.find("frozen geometry"), std::string::npos) << what;
    EXPECT_EQ(what.find("no-such-bed"), std::string::npos) << what;
  }
}

TEST(GradedLattice, MemoryEstimateCountsTheGradedParticles) {
  const std::string text = R"([domain]
size_m = [0.8e-3, 0.4e-3]
plate_thickness_m = 200e-6
plate_graded_depth_m = 60e-6
[physics]
enable = ["conduction", "plate_sink"]
[numerics]
spacing_m = 10e-6
[output]
snapshots_s = []
)";
  const auto scene = lpbf::io::load_scene_string(text, "plate.toml", {});
  const auto e = lpbf::core::estimate_memory(scene);
  const auto layout = lpbf::core::plate_layout(scene, lpbf::core::RunConfig::from_scene(scene));
  lpbf::core::Simulation sim(scene);
  EXPECT_EQ(e.particles, double(sim.state().particles.n));
  EXPECT_EQ(e.particles, double(layout.particles()));
  EXPECT_LT(e.particles, 80.0 * 40.0 * 20.0);
}

TEST(GradedLattice, SinkRadiationAndActiveSetSeeTheRightParticles) {
  // A bare plate, uniform and graded: radiation finds the same surface (the top layer only: the
  // coarse particles fill their whole cubes), and the sink's faces are the coarse bottom layer,
  // covering the same plate area.
  const std::string text = R"([domain]
size_m = [0.16e-3, 0.08e-3]
plate_thickness_m = 150e-6
[laser]
power_W = 50.0
path = [[0.04e-3, 0.04e-3], [0.12e-3, 0.04e-3]]
cool_down_s = 0.0
[physics]
enable = ["conduction", "radiation", "plate_sink"]
[numerics]
spacing_m = 10e-6
max_steps = 20
[output]
snapshots_s = []
)";
  const auto run = [&](const std::vector<std::string>& sets) {
    lpbf::core::Simulation sim(lpbf::io::load_scene_string(text, "plate.toml", sets));
    return sim.run();
  };
  const auto u = run({});
  const auto g = run({"domain.plate_graded_depth_m=30e-6", "domain.plate_graded_levels=2", "domain.plate_graded_layer_cells=2"});
  ASSERT_TRUE(g["modules"]["conduction"].contains("graded_plate"));
  const auto& layers = g["modules"]["conduction"]["graded_plate"]["layers"];
  ASSERT_EQ(layers.size(), 3u);   // 2 x 4p, 2 x 2p, 3 x p
  const double bottom = layers[0]["spacing_m"].get<double>();
  EXPECT_DOUBLE_EQ(bottom, 40e-6);
  EXPECT_EQ(g["modules"]["radiation"]["surface_particles"], u["modules"]["radiation"]["surface_particles"]);
  EXPECT_EQ(g["modules"]["radiation"]["radiating_particles"], u["modules"]["radiation"]["radiating_particles"]);
  EXPECT_NEAR(g["modules"]["radiation"]["area_m2"].get<double>(), u["modules"]["radiation"]["area_m2"].get<double>(), 1e-15);
  // Sink faces x face area = the plate's footprint, on both.
  EXPECT_NEAR(u["modules"]["plate_sink"]["faces"].get<double>() * 1e-10, 0.16e-3 * 0.08e-3, 1e-15);
  EXPECT_NEAR(g["modules"]["plate_sink"]["faces"].get<double>() * bottom * bottom, 0.16e-3 * 0.08e-3, 1e-15);
  // The active set reached beyond the heated spot through the graded rows, and the ledger closes.
  EXPECT_GT(g["active_set"]["final_size"].get<double>(), 0.0);
  EXPECT_LT(g["energy"]["max_balance_error_rel"].get<double>(), 1e-9);
}

TEST(GradedLattice, AutoDepthIsTwiceTheEagarTsaiPoolOrUniformWhereThePlateIsTooThin) {
  const std::string path = "[[0.1e-3, 0.2e-3], [0.7e-3, 0.2e-3]]";
  const auto load = [&](double plate_m, std::vector<std::string> sets) {
    sets.push_back("domain.plate_graded_depth_m=\"auto\"");
    return lpbf::io::load_scene_string(lpbf::test::eagar_tsai_track(0.8e-3, 0.4e-3, plate_m, path).toml(),
                                       "track.toml", sets);
  };
  // The body of the scene (k = 25 W/mK, rho c = 2.8e6 J/m^3K, 0.35 x 114 W, 0.6 m/s, w = 75 um),
  // evaluated here from its own inputs: 39.4 um deep (test_track_validation.cpp).
  const double et_depth_m = lpbf::metrics::EagarTsai({0.35 * 114.0, 0.6, 75e-6, 25.0, 2.8e6, 300.0}).melt_pool(1878.0).depth_m;
  auto deep = load(200e-6, {});
  EXPECT_EQ(deep["domain"]["plate_graded_depth_m"], "auto") << "the resolved scene keeps the word";
  auto resolved = deep;
  EXPECT_NEAR(lpbf::core::resolve_plate_grading(resolved), et_depth_m, 1e-3 * et_depth_m);
  // Twice the depth in whole cells of p: 2 x 39.4 um -> 80 um.
  EXPECT_NEAR(resolved["domain"]["plate_graded_depth_m"].get<double>(), std::ceil(2.0 * et_depth_m / 10e-6) * 10e-6, 1e-12);
  const auto layout = lpbf::core::plate_layout(resolved, lpbf::core::RunConfig::from_scene(resolved));
  EXPECT_TRUE(layout.graded());
  lpbf::core::Simulation sim(deep);
  EXPECT_EQ(double(sim.state().particles.n), double(layout.particles()));
  EXPECT_EQ(lpbf::core::estimate_memory(deep).particles, double(layout.particles()));
  // A 90 um plate has no room for a 2p layer under 80 um: uniform.
  auto thin = load(90e-6, {});
  lpbf::core::resolve_plate_grading(thin);
  EXPECT_EQ(thin["domain"]["plate_graded_depth_m"].get<double>(), 0.0);
  try {
    lpbf::io::load_scene_string(lpbf::test::eagar_tsai_track(0.8e-3, 0.4e-3, 200e-6, path).toml(), "track.toml",
                                {"domain.plate_graded_depth_m=\"deep\""});
    ADD_FAILURE() << "expected a bad value to be refused";
  } catch (const lpbf::Error& e) {
    EXPECT_NE(std::string(e.what()).find("\"auto\""), std::string::npos) << e.what();
  }
}
