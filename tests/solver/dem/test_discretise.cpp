// Bed -> SPH particles: lattice count vs exact volume, with rigorous bounds and unbiasedness.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <set>

#include <Eigen/Geometry>

#include "solver/base/error.hpp"
#include "solver/dem/discretise.hpp"
#include "solver/dem/superquadric.hpp"

namespace dem = lpbf::dem;
using lpbf::io::Bed;

namespace {
Bed one_grain(std::array<double, 3> c, std::array<double, 4> q, std::array<double, 3> axes, double m) {
  Bed b;
  b.center_m = {c};
  b.orientation = {q};
  b.semi_axes_m = {axes};
  b.shape_m = {m};
  b.id = {0};
  b.domain_size_m = {2e-4, 2e-4};
  b.density_kg_per_m3 = 4420;
  return b;
}

std::array<double, 4> random_quaternion(std::mt19937_64& rng) {
  std::normal_distribution<double> n01;
  Eigen::Vector4d v(n01(rng), n01(rng), n01(rng), n01(rng));
  v.normalize();
  return {v[0], v[1], v[2], v[3]};
}
}  // namespace

// Every lattice cell whose centre is inside lies within the grain dilated by the half
// diagonal h = sqrt(3) p / 2, and every point of the grain eroded by h has its cell
// counted. For a convex grain containing the ball of radius r_in = min(a, b, c), dilation
// and erosion by h are bounded by scaling about the centre by 1 +- h / r_in.
TEST(Discretise, SphereCountIsWithinTheLatticeBounds) {
  const double p = 5e-6, R = 18.75e-6;
  const auto bed = one_grain({1e-4, 1e-4, 3e-5}, {1, 0, 0, 0}, {R, R, R}, 2.0);
  const auto cloud = dem::discretise(bed, p);
  const double V = 4.0 / 3.0 * std::numbers::pi * R * R * R;
  const double h = std::sqrt(3.0) * p / 2;
  const double Vp = cloud.size() * p * p * p;
  EXPECT_GT(Vp, V * std::pow(1 - h / R, 3));
  EXPECT_LT(Vp, V * std::pow(1 + h / R, 3));
  EXPECT_NEAR(Vp / V, 1.0, 0.1);  // ~220 particles: the surface error is a few per cent
  // mass conservation per grain
  double vsum = 0;
  for (double v : cloud.volume_m3) vsum += v;
  EXPECT_NEAR(vsum / V, 1.0, 1e-12);
  for (std::size_t e = 0; e < cloud.size(); ++e) {
    const double dx = cloud.x_m[e] - 1e-4, dy = cloud.y_m[e] - 1e-4, dz = cloud.z_m[e] - 3e-5;
    EXPECT_LT(dx * dx + dy * dy + dz * dz, R * R);
  }
}

// Averaged over random lattice offsets, the count times p^3 is an unbiased estimate of the
// volume: the mean converges to the closed-form V.
TEST(Discretise, CountIsUnbiasedOverRandomPlacements) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  const double p = 5e-6;
  for (const double m : {2.0, 2.75, 6.0}) {
    const dem::Superquadric s{20e-6, 16e-6, 13e-6, m};
    double sum = 0;
    const int trials = 120;
    for (int t = 0; t < trials; ++t) {
      const auto bed = one_grain({1e-4 + p * u(rng), 1e-4 + p * u(rng), 4e-5 + p * u(rng)}, random_quaternion(rng),
                                 {s.a, s.b, s.c}, m);
      const auto n = dem::count_particles(bed, p);
      const double h = std::sqrt(3.0) * p / 2;
      EXPECT_GT(n * p * p * p, dem::volume(s) * std::pow(1 - h / s.c, 3));
      EXPECT_LT(n * p * p * p, dem::volume(s) * std::pow(1 + h / s.c, 3));
      sum += n;
    }
    EXPECT_NEAR(sum / trials * p * p * p / dem::volume(s), 1.0, 0.01) << "m = " << m;
  }
}

TEST(Discretise, OverlappingGrainsShareNoLatticePoint) {
  Bed b = one_grain({1e-4, 1e-4, 2e-5}, {1, 0, 0, 0}, {2e-5, 2e-5, 2e-5}, 3.0);
  b.center_m.push_back({1.35e-4, 1e-4, 2e-5});  // 5 um overlap
  b.orientation.push_back({1, 0, 0, 0});
  b.semi_axes_m.push_back({2e-5, 2e-5, 2e-5});
  b.shape_m.push_back(3.0);
  b.id.push_back(1);
  const auto cloud = dem::discretise(b, 2.5e-6);
  std::set<std::tuple<long, long, long>> seen;
  for (std::size_t e = 0; e < cloud.size(); ++e)
    EXPECT_TRUE(seen.insert({std::lround(cloud.x_m[e] / 2.5e-6 - 0.5), std::lround(cloud.y_m[e] / 2.5e-6 - 0.5),
                             std::lround(cloud.z_m[e] / 2.5e-6 - 0.5)})
                    .second);
  // equal grains, symmetric overlap: the contested slab splits evenly up to the tie rule
  EXPECT_NEAR(double(cloud.per_grain[0]) / cloud.per_grain[1], 1.0, 0.03);
  EXPECT_EQ(cloud.per_grain[0] + cloud.per_grain[1], static_cast<int>(cloud.size()));
}

TEST(Discretise, PeriodicSidesWrapIntoTheTile) {
  Bed b = one_grain({1e-6, 1e-4, 2e-5}, {1, 0, 0, 0}, {1.8e-5, 1.8e-5, 1.8e-5}, 2.5);
  b.periodic_sides = true;
  const auto cloud = dem::discretise(b, 5e-6);
  bool left = false, right = false;
  for (std::size_t e = 0; e < cloud.size(); ++e) {
    EXPECT_GE(cloud.x_m[e], 0.0);
    EXPECT_LT(cloud.x_m[e], 2e-4);
    left |= cloud.x_m[e] < 2e-5;
    right |= cloud.x_m[e] > 1.8e-4;
  }
  EXPECT_TRUE(left && right);
  b.domain_size_m = {2.02e-4, 2e-4};  // not a whole number of spacings
  EXPECT_THROW(dem::discretise(b, 5e-6), lpbf::Error);
}

TEST(Discretise, TooCoarseSpacingIsAnError) {
  const auto b = one_grain({1e-4, 1e-4, 2e-5}, {1, 0, 0, 0}, {2e-6, 2e-6, 2e-6}, 2.0);
  EXPECT_THROW(dem::discretise(b, 2e-5), lpbf::Error);
  EXPECT_THROW(dem::discretise(b, -1.0), lpbf::Error);
}
