// Beds from scenes: rain (and rake) beds checked against geometry that must hold (nothing
// below the plate, nothing centred above the layer, overlaps within 1 % of a radius),
// published packing fractions (data/packing_reference_nonspherical.csv), energy
// decay of a disturbed bed, determinism, and hard shapes staying bounded.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>
#include <omp.h>

#include "solver/base/error.hpp"
#include "solver/dem/bed_builder.hpp"
#include "solver/dem/bed_stats.hpp"
#include "solver/dem/discretise.hpp"
#include "solver/io/scene.hpp"

namespace dem = lpbf::dem;

namespace {

dem::BedResult bed_from(const std::string& toml, std::vector<std::string> sets = {}) {
  const auto scene = lpbf::io::load_scene_string(toml, "t.toml", sets);
  return dem::build_bed(dem::bed_settings(scene, "."));
}

// Grains' geometric sanity after settling.
void expect_clean_bed(const dem::BedResult& r, double radius_floor_m) {
  const auto& b = r.bed;
  ASSERT_GT(b.size(), 0u);
  EXPECT_TRUE(r.report.settled);
  const auto ext = dem::vertical_extent(b);
  EXPECT_GT(ext.lowest_m, -0.01 * radius_floor_m) << "a grain sank into the plate";
  EXPECT_LE(ext.highest_center_m, b.layer_height_m) << "a grain centred above the layer survived";
  EXPECT_LT(b.max_overlap_rel, 0.01);
  for (const auto& c : b.center_m)
    for (double v : c) ASSERT_TRUE(std::isfinite(v));
  EXPECT_EQ(r.report.narrow_fallbacks, 0u);
}

double csv_packing(int row) {
  std::ifstream in(std::string(LPBF_DATA_DIR) + "/packing_reference_nonspherical.csv");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> cells;
    // the file quotes fields with commas; the first six fields are plain
    for (int k = 0; k < 6 && std::getline(ss, cell, ','); ++k) cells.push_back(cell);
    if (std::stoi(cells[0]) == row) return std::stod(cells[5]);
  }
  return NAN;
}

const char* kSmallTile = R"(
[domain]
size_m = [0.2e-3, 0.2e-3]
sides = "periodic"
[powder]
layer_thickness_m = 50e-6
)";

}  // namespace

TEST(RainBed, SmallTileIsCleanPackedAndReproducible) {
  const auto r = bed_from(kSmallTile), again = bed_from(kSmallTile);
  expect_clean_bed(r, 17.5e-6);
  // A 50 um layer of 35-40 um grains is about one grain deep: its packing sits below the
  // bulk random packings (0.64 spheres, row 1) and within or below the 0.50-0.60 of spread
  // Ti64 layers (row 4); well above a sparse monolayer.
  std::printf("[ bed      ] %zu grains, layer packing %.4f (bulk random sphere packing %.2f)\n", r.bed.size(),
              r.bed.packing_fraction, csv_packing(1));
  EXPECT_GT(r.bed.packing_fraction, 0.38);
  EXPECT_LT(r.bed.packing_fraction, 0.60);
  // same seed, same bed, bit for bit
  ASSERT_EQ(r.bed.size(), again.bed.size());
  EXPECT_EQ(r.bed.center_m, again.bed.center_m);
  EXPECT_EQ(r.bed.orientation, again.bed.orientation);
  // SPH discretisation of the bed conserves every grain's volume
  const auto cloud = dem::discretise(r.bed, 5e-6);
  double v = 0, v_exact = 0;
  for (double x : cloud.volume_m3) v += x;
  for (std::size_t i = 0; i < r.bed.size(); ++i)
    v_exact += dem::volume({r.bed.semi_axes_m[i][0], r.bed.semi_axes_m[i][1], r.bed.semi_axes_m[i][2], r.bed.shape_m[i]});
  EXPECT_NEAR(v / v_exact, 1.0, 1e-12);
  EXPECT_NEAR(cloud.size() * 125e-18 / v_exact, 1.0, 0.03);
}

TEST(RainBed, OtherSeedOtherGrains) {
  auto release = [](std::uint64_t seed) {
    dem::ContactLaw law;
    law.stiffness_N_per_m = 1;
    dem::World w({{0, 2e-4, true}, {0, 2e-4, true}}, law, 4420);
    dem::Rng rng(seed);
    dem::release_grains(w, dem::PowderSpec{}, 20, {0, 2e-4, 0, 2e-4, 1e-6}, rng, 0);
    return w.to_bed();
  };
  EXPECT_EQ(release(5).semi_axes_m, release(5).semi_axes_m);
  EXPECT_NE(release(5).semi_axes_m, release(6).semi_axes_m);
  EXPECT_NE(release(5).center_m, release(6).center_m);
}

// Pair forces are summed per grain in a fixed order: 1 and 2 threads give the same bits.
TEST(RainBed, OneAndTwoThreadsGiveTheSameTrajectory) {
  auto run = [](int threads) {
    dem::ContactLaw law;
    law.stiffness_N_per_m = 30;
    law.damping_ratio = dem::damping_ratio_for_restitution(0.5, true);
    dem::Domain d;
    d.x = {0, 0.2e-3, true};
    d.y = {0, 0.2e-3, true};
    dem::World w(d, law, 4420);
    w.set_parallel_min_grains(0);
    dem::Rng rng(3);
    dem::release_grains(w, dem::PowderSpec{}, 60, {0, 0.2e-3, 0, 0.2e-3, 1e-6}, rng, 0);
    w.set_time_step(w.stable_time_step(20));
    const int saved = omp_get_max_threads();
    omp_set_num_threads(threads);
    w.step(2500);  // 0.6 ms: the lowest grains land, collisions under way
    omp_set_num_threads(saved);
    return w.to_bed();
  };
  const auto one = run(1), two = run(2);
  EXPECT_EQ(one.center_m, two.center_m);
  EXPECT_EQ(one.orientation, two.orientation);
}

TEST(RainBed, DisturbedBedLosesItsEnergy) {
  dem::RainSpec spec;
  spec.domain.x = {0, 0.2e-3, true};
  spec.domain.y = {0, 0.2e-3, true};
  spec.law.damping_ratio = dem::damping_ratio_for_restitution(0.5, true);
  dem::BuildReport rep;
  dem::World w = dem::rain(spec, rep);
  ASSERT_TRUE(rep.settled);
  // kick every grain: random velocities of ~3 mm/s
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n01;
  for (std::size_t i = 0; i < w.size(); ++i) w.v[i] = 3e-3 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
  auto energy = [&] { return w.kinetic_energy() + w.potential_energy() + w.elastic_energy(); };
  w.step();
  const double E0 = energy(), K0 = w.kinetic_energy();
  double highest = E0;
  for (int k = 0; k < 200; ++k) {
    w.step(100);
    const double E = energy();
    // velocity Verlet keeps energy to O((omega dt)^2) of the contacts' share, ~1e-3 of K0
    EXPECT_LT(E, highest + 3e-3 * K0) << "energy grew at step " << k;
    highest = std::max(highest, E);
  }
  EXPECT_LT(w.kinetic_energy(), 0.1 * K0);
}

void hard_case(const std::vector<std::string>& sets, double radius_floor_m) {
  const auto r = bed_from(kSmallTile, sets);
  std::printf("[ hard     ] %s: %zu grains, packing %.3f, max overlap %.2e, %llu of %llu solves fell back\n",
              sets[0].c_str(), r.bed.size(), r.bed.packing_fraction, r.bed.max_overlap_rel,
              (unsigned long long)r.report.narrow_fallbacks, (unsigned long long)r.report.contact_evaluations);
  expect_clean_bed(r, radius_floor_m);
}

TEST(SlowRainBed, HardShapeBlockyGrainsStayBounded) { hard_case({"powder.shape_m=[8.0, 8.0]"}, 17.5e-6); }
TEST(SlowRainBed, HardShapeElongatedGrainsStayBounded) { hard_case({"powder.aspect=[0.5, 0.5]"}, 8.75e-6); }
TEST(SlowRainBed, HardShapeMixedSizesStayBounded) {
  hard_case({"powder.diameter_m=[20e-6, 60e-6]", "powder.layer_thickness_m=80e-6"}, 10e-6);
}

TEST(RainBed, ScenesWithoutPowderOrWithBadRakesAreErrors) {
  EXPECT_THROW(bed_from("[domain]\nsize_m = [0.3e-3, 0.3e-3]\n"), lpbf::Error);
  try {
    bed_from(kSmallTile, {"powder.method=\"rake\""});  // 0.3 mm is not a whole number of 1 mm periods
    FAIL() << "accepted a rake tile that is not a whole number of tooth periods";
  } catch (const lpbf::Error& e) {
    EXPECT_NE(std::string(e.what()).find("tooth period"), std::string::npos) << e.what();
  }
}

// A thick bed of monodisperse frictional spheres (d = 40 um): the interior packs between
// random loose and random close packing (0.55-0.64; row 1 of the reference data is the dense
// limit 0.64).
TEST(SlowRainBed, MonodisperseSpheresPackBetweenLooseAndClose) {
  const auto r = bed_from(R"(
[domain]
size_m = [0.3e-3, 0.3e-3]
sides = "periodic"
[powder]
layer_thickness_m = 240e-6
diameter_m = [40e-6, 40e-6]
shape_m = [2.0, 2.0]
)");
  const double phi = dem::packing_fraction(r.bed, {0, 0.3e-3}, {0, 0.3e-3}, {60e-6, 180e-6});
  std::printf("[ spheres  ] %zu grains, interior packing %.4f (reference: RCP %.2f)\n", r.bed.size(), phi, csv_packing(1));
  EXPECT_GT(phi, 0.55);
  EXPECT_LT(phi, csv_packing(1));
}

// Super-quadric thick beds: interior packing next to Delaney & Cleary (frictionless dense
// packings: 0.64 at m = 2, ~0.82 at m = 5); frictional deposition packs looser but must stay
// within random packing and the superball value.
TEST(SlowRainBed, SuperquadricBedsReportPackingNextToTheReference) {
  for (const char* m : {"[2.5, 2.5]", "[3.0, 3.0]"}) {
    const auto r = bed_from(R"(
[domain]
size_m = [0.3e-3, 0.3e-3]
sides = "periodic"
[powder]
layer_thickness_m = 240e-6
diameter_m = [37.5e-6, 37.5e-6]
)",
                            {std::string("powder.shape_m=") + m});
    const double phi = dem::packing_fraction(r.bed, {0, 0.3e-3}, {0, 0.3e-3}, {60e-6, 180e-6});
    std::printf("[ sq bed   ] m = %s: %zu grains, interior packing %.4f (Delaney & Cleary: %.2f at m=2, %.2f at m=5)\n",
                m, r.bed.size(), phi, csv_packing(1), csv_packing(2));
    EXPECT_GT(phi, 0.50);
    EXPECT_LT(phi, csv_packing(2));
    EXPECT_EQ(r.report.narrow_fallbacks, 0u);
  }
}

// The reference tile of the paper: 1 mm x 1 mm, 35-40 um, m = 2.5-3.
TEST(SlowRainBed, ReferenceTile) {
  const auto r = bed_from(R"(
[domain]
size_m = [1e-3, 1e-3]
[powder]
layer_thickness_m = 50e-6
)");
  std::printf("[ reference] %zu grains, packing %.4f, max overlap %.2e, %zu particles at 5 um, %.1f s\n", r.bed.size(),
              r.bed.packing_fraction, r.bed.max_overlap_rel, dem::count_particles(r.bed, 5e-6), r.wall_s);
  expect_clean_bed(r, 17.5e-6);
}

// A plain blade spreads a heap over a small tile: the layer under the blade's gap (the layer
// height) is all that stays, so no grain on the tile reaches above it.
TEST(SlowRakeBed, BladeLeavesNothingAboveItsGap) {
  const auto r = bed_from(R"(
[domain]
size_m = [0.4e-3, 0.2e-3]
[powder]
layer_thickness_m = 50e-6
method = "rake"
recoater = "blade"
rake_speed_m_per_s = 0.05
rake_heap_factor = 3.0
)");
  const auto ext = dem::vertical_extent(r.bed);
  std::printf("[ rake     ] %zu grains on the tile, packing %.3f, top %.1f um, %.1f s\n", r.bed.size(),
              r.bed.packing_fraction, ext.highest_m * 1e6, r.wall_s);
  ASSERT_GT(r.bed.size(), 0u);
  EXPECT_LT(ext.highest_m, r.bed.layer_height_m * 1.01);
  EXPECT_GT(ext.lowest_m, -0.01 * 17.5e-6);
  EXPECT_LT(r.bed.max_overlap_rel, 0.01);
}
