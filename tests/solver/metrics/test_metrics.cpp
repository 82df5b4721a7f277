// Metrics on synthetic fields whose answers are known in closed form: an ellipsoidal melt pool,
// linear cooling histories, order statistics and volume-weighted phase means.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "solver/base/error.hpp"
#include "solver/metrics/summary.hpp"
#include "solver/metrics/thermal_history.hpp"

using namespace lpbf::metrics;

namespace {

constexpr double kP = 5e-6;
const ThermalThresholds kTh{};   // solidus 1878 K, T_beta 1268 K, Ms 848 K, window 10 K

// Lattice block x in [0, 0.4] mm, y in [0, 0.3] mm, z from -0.15 mm to +layers_above * p.
struct Block {
  std::vector<double> x, y, z, v;
  explicit Block(int layers_above) {
    for (int k = -30; k < layers_above; ++k)
      for (int j = 0; j < 60; ++j)
        for (int i = 0; i < 80; ++i) {
          x.push_back((i + 0.5) * kP);
          y.push_back((j + 0.5) * kP);
          z.push_back((k + 0.5) * kP);
          v.push_back(kP * kP * kP);
        }
  }
  std::size_t n() const { return x.size(); }
  // With the pairs of the kernel support (h = 1.3 p) at the current positions.
  ParticleGeometry geometry() const {
    const lpbf::neighbors::Positions pos{x.data(), y.data(), z.data(), n()};
    NeighbourView nb;
    nb.box = lpbf::neighbors::bounding_box(pos, kP);
    nb.radius_m = 2.6 * kP;
    lpbf::neighbors::CellGrid grid;
    lpbf::neighbors::build_pairs(pos, nb.radius_m, nb.box, grid, pairs);
    nb.pairs = &pairs;
    return {x.data(), y.data(), z.data(), v.data(), n(), nb};
  }
  mutable lpbf::neighbors::PairList pairs;
};

// T = solidus * (1 + 0.5 (1 - rho^2)), rho^2 = sum (d_i / s_i)^2: at or above the solidus exactly
// inside the ellipsoid of semi-axes (a, b, c) centred at (xc, yc, 0).
std::vector<double> ellipsoid_T(const Block& b, double xc, double yc, double a, double bb, double c) {
  std::vector<double> T(b.n());
  for (std::size_t i = 0; i < b.n(); ++i) {
    const double r2 = std::pow((b.x[i] - xc) / a, 2) + std::pow((b.y[i] - yc) / bb, 2) + std::pow(b.z[i] / c, 2);
    T[i] = kTh.solidus_K * (1.0 + 0.5 * (1.0 - r2));
  }
  return T;
}

std::vector<std::uint32_t> all_of(std::size_t n) {
  std::vector<std::uint32_t> idx(n);
  std::iota(idx.begin(), idx.end(), 0u);
  return idx;
}

}  // namespace

TEST(MeltPool, EllipsoidalPeakFieldGivesItsAxesToASpacing) {
  Block block(4);   // 4 layers of "powder" above the original surface z = 0
  const std::vector<double> T0(block.n(), 300.0);
  ThermalHistory h(block.n(), kTh, T0.data());
  const double a = 100e-6, b = 60e-6, c = 40e-6, xc = 0.2e-3, yc = 0.15e-3;
  auto T = ellipsoid_T(block, xc, yc, a, b, c);
  // Above the surface the molten powder is twice as wide in y: it must not count towards the width.
  for (std::size_t i = 0; i < block.n(); ++i)
    if (block.z[i] > 0.0 && std::abs(block.x[i] - xc) < a - kP && std::abs(block.y[i] - yc) < 2 * b) T[i] = 2500.0;
  const auto idx = all_of(block.n());
  h.update(1e-3, T.data(), idx.data(), idx.size());
  PoolLengthTracker length(kTh.solidus_K);
  length.observe(block.geometry(), T.data(), idx.data(), idx.size());
  // A later, smaller pool does not shorten the recorded length; the peak field keeps the big one.
  const auto T_small = ellipsoid_T(block, xc, yc, 0.5 * a, 0.5 * b, 0.5 * c);
  length.observe(block.geometry(), T_small.data(), idx.data(), idx.size());
  h.update(2e-3, T_small.data(), idx.data(), idx.size());

  const MeltPool m = melt_pool(block.geometry(), h, {}, length);
  EXPECT_NEAR(m.width_m, 2 * b, kP);
  EXPECT_DOUBLE_EQ(m.plate_width_m, m.width_m);   // the original surface is the plate top
  EXPECT_NEAR(m.depth_m, c, 0.5 * kP);
  EXPECT_NEAR(m.length_m, 2 * a, kP);
  EXPECT_EQ(m.max_T_K, *std::max_element(T.begin(), T.end()));
  EXPECT_EQ(m.regime, "conduction");   // 40 / 120 < 0.5
  // Melted volume: the half ellipsoid below the surface plus the powder that melted above it.
  double above = 0.0;
  for (std::size_t i = 0; i < block.n(); ++i)
    if (block.z[i] > 0.0 && h.melted()[i]) above += block.v[i];
  EXPECT_NEAR(m.melted_volume_m3 - above, 2.0 / 3.0 * M_PI * a * b * c, 0.02 * (2.0 / 3.0 * M_PI * a * b * c));
  // The JSON block carries the contract keys.
  const auto j = to_json(m);
  for (const char* k : {"width_m", "depth_m", "length_m", "max_T_K", "melted_volume_m3", "regime", "regime_criterion"})
    EXPECT_TRUE(j.contains(k)) << k;
}

TEST(MeltPool, PlateWidthLeavesOutPowderThatMeltedBesideTheTrack) {
  // A 4-layer powder layer on the plate (original surface 4 p up): the spot's flank melted the
  // powder 3 b wide, the pool in the plate is 2 b wide. width_m (below the powder top) sees the
  // powder; plate_width_m sees the fused track.
  Block block(4);
  const std::vector<double> T0(block.n(), 300.0);
  ThermalHistory h(block.n(), kTh, T0.data());
  const double a = 100e-6, b = 40e-6, c = 40e-6, xc = 0.2e-3, yc = 0.15e-3;
  auto T = ellipsoid_T(block, xc, yc, a, b, c);
  for (std::size_t i = 0; i < block.n(); ++i)
    if (block.z[i] > 0.0 && std::abs(block.x[i] - xc) < a - kP && std::abs(block.y[i] - yc) < 1.5 * b) T[i] = 2500.0;
  const auto idx = all_of(block.n());
  h.update(1e-3, T.data(), idx.data(), idx.size());
  PoolLengthTracker length(kTh.solidus_K);
  MeltPoolOptions o;
  o.z_surface_m = 4 * kP;
  const MeltPool m = melt_pool(block.geometry(), h, o, length);
  EXPECT_NEAR(m.width_m, 3 * b, kP);
  EXPECT_NEAR(m.plate_width_m, 2 * b, kP);
  EXPECT_NEAR(m.depth_m, c + 4 * kP, 0.5 * kP);
  EXPECT_EQ(to_json(m).at("plate_width_m").get<double>(), m.plate_width_m);
}

TEST(MeltPool, MeltCarriedOutOfTheDomainIsEjectedNotPool) {
  // Recoil throws a few melted particles over the side of a truncated domain; they fall below
  // the original surface out there. Inside the footprint nothing changed: the extents must not see them.
  Block block(0);
  const std::vector<double> T0(block.n(), 300.0);
  ThermalHistory h(block.n(), kTh, T0.data());
  const double a = 100e-6, b = 60e-6, c = 40e-6, xc = 0.2e-3, yc = 0.15e-3;
  const auto T = ellipsoid_T(block, xc, yc, a, b, c);
  const auto idx = all_of(block.n());
  h.update(1e-3, T.data(), idx.data(), idx.size());
  MeltPoolOptions o;
  o.footprint = {0.0, 80 * kP, 0.0, 60 * kP, -30 * kP};
  PoolLengthTracker length(kTh.solidus_K, o.footprint);
  length.observe(block.geometry(), T.data(), idx.data(), idx.size());
  const MeltPool inside = melt_pool(block.geometry(), h, o, length);
  std::size_t thrown = 0;
  for (std::size_t i = 0; i < block.n() && thrown < 5; ++i)
    if (h.melted()[i]) {
      block.y[i] = 2e-3 + thrown * kP;   // 1.7 mm beyond the side
      block.z[i] = -0.5e-3;               // and below the plate
      ++thrown;
    }
  ASSERT_EQ(thrown, 5u);
  const MeltPool m = melt_pool(block.geometry(), h, o, length);
  EXPECT_EQ(m.ejected_particles, 5u);
  EXPECT_EQ(m.melted_particles, inside.melted_particles);
  EXPECT_DOUBLE_EQ(m.width_m, inside.width_m);
  EXPECT_DOUBLE_EQ(m.depth_m, inside.depth_m);
  EXPECT_NEAR(m.width_m, 2 * b, kP);
  // Without a footprint the same particles would have made the pool 2 mm wide and 0.5 mm deep.
  const MeltPool open = melt_pool(block.geometry(), h, {}, length);
  EXPECT_GT(open.width_m, 1.5e-3);
  EXPECT_EQ(open.ejected_particles, 0u);
}

TEST(MeltPool, SpatterInFlightAboveTheSurfaceDoesNotLengthenThePool) {
  // Recoil throws a molten droplet (16 particles above T_solidus) into the gas over the tile's
  // end, 2 p above the original surface z = 0, while the ellipsoidal pool is molten below it: the
  // length is the pool's 2a; only without the surface bound does the droplet stretch it to the tile.
  Block block(4);
  const double a = 100e-6, b = 60e-6, c = 40e-6, xc = 0.2e-3, yc = 0.15e-3;
  auto T = ellipsoid_T(block, xc, yc, a, b, c);
  std::size_t droplet = 0;
  for (std::size_t i = 0; i < block.n(); ++i) {
    if (block.z[i] > 0.0) T[i] = 300.0;   // nothing molten above the surface but the droplet
    if (block.z[i] > 2 * kP && block.z[i] < 4 * kP && block.x[i] < 2 * kP && std::abs(block.y[i] - yc) < 2 * kP) {
      T[i] = 2200.0;
      ++droplet;
    }
  }
  ASSERT_EQ(droplet, 16u);
  const auto idx = all_of(block.n());
  PoolLengthTracker bounded(kTh.solidus_K, {}, 0.0), unbounded(kTh.solidus_K);
  bounded.observe(block.geometry(), T.data(), idx.data(), idx.size());
  unbounded.observe(block.geometry(), T.data(), idx.data(), idx.size());
  EXPECT_NEAR(bounded.length_m(), 2 * a, kP);
  EXPECT_GT(unbounded.length_m(), xc + a - kP);   // from the droplet at x < 2p to the pool's front
}

TEST(MeltPool, MeltThatFlowedOffAndFrozeOnThePlateIsCountedWhereItMelted) {
  // With melt flow, melt from the pool's centre spreads over the cold plate and freezes there as
  // a film whose centres sit a little below the plate top (z = -0.3 p). Counted where it rests it
  // would widen the pool to the film's edge; counted at its melt sites the fused width is the
  // ellipsoid's 2b. Particles that melted in place (the boundary) keep their interpolated crossings.
  Block block(0);
  const std::vector<double> T0(block.n(), 300.0);
  ThermalHistory h(block.n(), kTh, T0.data());
  h.track_melt_sites();
  const double a = 100e-6, b = 60e-6, c = 40e-6, xc = 0.2e-3, yc = 0.15e-3;
  const auto T = ellipsoid_T(block, xc, yc, a, b, c);
  const auto idx = all_of(block.n());
  h.update(1e-3, T.data(), idx.data(), idx.size());
  h.record_melt_sites(block.x.data(), block.y.data(), block.z.data(), idx.data(), idx.size());
  MeltPoolOptions o;
  o.footprint = {0.0, 80 * kP, 0.0, 60 * kP, -30 * kP};
  PoolLengthTracker length(kTh.solidus_K, o.footprint);
  length.observe(block.geometry(), T.data(), idx.data(), idx.size());
  const MeltPool in_place = melt_pool(block.geometry(), h, o, length);
  EXPECT_NEAR(in_place.width_m, 2 * b, kP);
  EXPECT_EQ(in_place.moved_melted_particles, 0u);
  // Eight particles from the pool's middle now lie 40-75 um beyond its side, on the plate top.
  std::size_t moved = 0;
  for (std::size_t i = 0; i < block.n() && moved < 8; ++i)
    if (h.melted()[i] && std::abs(block.y[i] - yc) < 10e-6 && std::abs(block.x[i] - xc) < 20e-6) {
      block.y[i] = yc + b + 40e-6 + 5e-6 * double(moved);
      block.z[i] = -0.3 * kP;
      ++moved;
    }
  ASSERT_EQ(moved, 8u);
  const MeltPool film = melt_pool(block.geometry(), h, o, length);
  EXPECT_EQ(film.moved_melted_particles, 8u);
  EXPECT_EQ(film.ejected_particles, 0u);
  EXPECT_DOUBLE_EQ(film.width_m, in_place.width_m);
  EXPECT_DOUBLE_EQ(film.depth_m, in_place.depth_m);
  // Without melt sites (a frozen-geometry run has none) the same film reads as fusion.
  ThermalHistory no_sites(block.n(), kTh, T0.data());
  no_sites.update(1e-3, T.data(), idx.data(), idx.size());
  EXPECT_GT(melt_pool(block.geometry(), no_sites, o, length).width_m, b + (b + 70e-6));
}

TEST(MeltPool, MeltThroughTheResolvedPlateIsFlagged) {
  // The block's bottom face is 30 p down. A pool of depth 20 p stays inside; one of 40 p melts
  // through, its depth is cut off at the plate thickness, and the summary says so.
  Block block(0);
  const std::vector<double> T0(block.n(), 300.0);
  const auto idx = all_of(block.n());
  MeltPoolOptions o;
  o.z_bottom_m = -30 * kP;
  for (const double depth : {20 * kP, 40 * kP}) {
    ThermalHistory h(block.n(), kTh, T0.data());
    const auto T = ellipsoid_T(block, 40 * kP, 30 * kP, 30 * kP, 20 * kP, depth);
    h.update(1e-3, T.data(), idx.data(), idx.size());
    PoolLengthTracker length(kTh.solidus_K);
    const MeltPool m = melt_pool(block.geometry(), h, o, length);
    EXPECT_EQ(m.reached_domain_bottom, depth > 30 * kP) << depth / kP;
    EXPECT_NEAR(m.depth_m, std::min(depth, 30 * kP), kP);
    EXPECT_EQ(to_json(m).at("reached_domain_bottom").get<bool>(), m.reached_domain_bottom);
  }
}

TEST(MeltPool, RegimeFollowsTheStatedCriterion) {
  Block block(0);
  const std::vector<double> T0(block.n(), 300.0);
  const auto idx = all_of(block.n());
  PoolLengthTracker none(kTh.solidus_K);
  auto regime = [&](double c, double layer) {
    ThermalHistory h(block.n(), kTh, T0.data());
    const auto T = ellipsoid_T(block, 0.2e-3, 0.15e-3, 100e-6, 50e-6, c);
    h.update(1e-3, T.data(), idx.data(), idx.size());
    MeltPoolOptions o;
    o.layer_thickness_m = layer;
    return melt_pool(block.geometry(), h, o, none);
  };
  EXPECT_EQ(regime(30e-6, 0.0).regime, "conduction");
  EXPECT_EQ(regime(80e-6, 0.0).regime, "keyhole");          // 80 / 100 > 0.5
  EXPECT_EQ(regime(30e-6, 50e-6).regime, "lack_of_fusion");  // pool shallower than the layer
  EXPECT_NE(regime(30e-6, 50e-6).regime_criterion.find("lack_of_fusion"), std::string::npos);
  ThermalHistory cold(block.n(), kTh, T0.data());
  const MeltPool m = melt_pool(block.geometry(), cold, {}, none);
  EXPECT_EQ(m.regime, "no_melting");
  EXPECT_EQ(m.width_m, 0.0);
  EXPECT_EQ(m.melted_volume_m3, 0.0);
}

TEST(ThermalHistory, LinearCoolingGivesTheExactRate) {
  // Particle 0: heated at 4e6 K/s from 300 K to 2300 K, then cooled at 1.7e6 K/s; steps of 0.37 us
  // so no crossing falls on a step. Particle 1: the same but updated only every third step (an
  // inactive particle): crossings are interpolated, so its rates are identical.
  const double heat = 4e6, cool = 1.7e6, t_peak = 2000.0 / heat, dt = 0.37e-6;
  auto T_of = [&](double t) { return t < t_peak ? 300.0 + heat * t : 2300.0 - cool * (t - t_peak); };
  const double T0[2] = {300.0, 300.0};
  ThermalHistory h(2, kTh, T0);
  const std::uint32_t both[2] = {0, 1}, first[1] = {0};
  int step = 0;
  for (double t = dt; t < t_peak + 1800.0 / cool; t += dt, ++step) {
    const double T[2] = {T_of(t), T_of(t)};
    h.update(t, T, step % 3 == 0 ? both : first, step % 3 == 0 ? 2 : 1);
  }
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(h.rate_transus_to_ms_K_per_s()[i], cool, 1e-9 * cool) << i;
    EXPECT_NEAR(h.rate_at_solidification_K_per_s()[i], cool, 1e-9 * cool) << i;
    EXPECT_TRUE(h.melted()[i]);
  }
  // Peak: the sampled maximum, within one step of the true one.
  EXPECT_NEAR(h.peak_T_K()[0], 2300.0, heat * dt);
  EXPECT_NEAR(h.peak_time_s()[0], t_peak, dt);
}

TEST(ThermalHistory, RatesComeFromTheLastCoolingPass) {
  // Cool at 1e6 K/s from 1400 K to 1000 K (through T_beta, not Ms), reheat to 1300 K, then cool at
  // 3e5 K/s to 700 K: the interval rate belongs to the second pass. Then a reheat that stays
  // between Ms and T_beta and cools through Ms again must not produce a new rate.
  const double T0[1] = {1400.0};
  ThermalHistory h(1, kTh, T0);
  const std::uint32_t idx[1] = {0};
  double t = 0.0, T = 1400.0;
  auto ramp = [&](double to, double rate) {
    const double dt = 1e-7;
    while (std::abs(T - to) > 1e-9) {
      const double step = std::min(std::abs(to - T), rate * dt);
      T += to > T ? step : -step;
      t += step / rate;
      h.update(t, &T, idx, 1);
    }
  };
  ramp(1000.0, 1e6);
  EXPECT_TRUE(std::isnan(h.rate_transus_to_ms_K_per_s()[0]));   // Ms not reached yet
  ramp(1300.0, 1e6);
  ramp(700.0, 3e5);
  EXPECT_NEAR(h.rate_transus_to_ms_K_per_s()[0], 3e5, 1e-6 * 3e5);
  ramp(1000.0, 1e6);
  ramp(700.0, 5e4);
  EXPECT_NEAR(h.rate_transus_to_ms_K_per_s()[0], 3e5, 1e-6 * 3e5);
  EXPECT_FALSE(h.melted()[0]);
  EXPECT_TRUE(std::isnan(h.rate_at_solidification_K_per_s()[0]));
}

TEST(CoolingRates, StatisticsOverMeltedParticlesOnly) {
  // Eleven particles cooled linearly at (k+1) * 1e5 K/s from 2000 K; the last never melted.
  const std::size_t n = 11;
  std::vector<double> T(n, 2000.0);
  T[10] = 1500.0;
  ThermalHistory h(n, kTh, T.data());
  for (double t = 1e-6; t < 2e-2; t += 1e-6) {
    for (std::size_t k = 0; k < n; ++k) T[k] = std::max(300.0, (k == 10 ? 1500.0 : 2000.0) - (k + 1) * 1e5 * t);
    h.update_all(t, T.data());
  }
  const CoolingRates c = cooling_rates(h);
  EXPECT_EQ(c.melted_particles, 10u);
  EXPECT_EQ(c.transus_to_ms.count, 10u);
  EXPECT_NEAR(c.transus_to_ms.median, 5.5e5, 1e-6 * 5.5e5);   // type-7 quantiles of 1..10
  EXPECT_NEAR(c.transus_to_ms.p90, 9.1e5, 1e-6 * 9.1e5);
  EXPECT_NEAR(c.transus_to_ms.max, 1e6, 1e-6 * 1e6);
  EXPECT_NEAR(c.solidification.median, 5.5e5, 1e-6 * 5.5e5);
  const auto j = to_json(c);
  EXPECT_NEAR(j["median"].get<double>(), 5.5e5, 1.0);
  EXPECT_NE(j["definition"].get<std::string>().find("1268"), std::string::npos);
  EXPECT_TRUE(j["at_solidification"].contains("p90"));
}

TEST(Phases, VolumeWeightedMeansOverMeltedAndWhole) {
  // Two melted particles (volumes 1 and 3) and one unmelted (volume 4).
  const double T0[3] = {1900.0, 1900.0, 300.0};
  ThermalHistory h(3, kTh, T0);
  const double vol[3] = {1.0, 3.0, 4.0};
  const double beta[3] = {0.2, 0.6, 0.0}, ms[3] = {0.8, 0.4, 0.5}, wid[3] = {0.0, 0.0, 0.5}, gb[3] = {0, 0, 0};
  const PhaseSummary p = phase_summary({beta, ms, wid, gb}, vol, 3, h);
  EXPECT_NEAR(p.melted.beta, (0.2 + 3 * 0.6) / 4, 1e-15);
  EXPECT_NEAR(p.melted.alpha_ms, (0.8 + 3 * 0.4) / 4, 1e-15);
  EXPECT_NEAR(p.whole.alpha_wid, 4 * 0.5 / 8, 1e-15);
  EXPECT_NEAR(p.whole.beta + p.whole.alpha_ms + p.whole.alpha_wid + p.whole.alpha_gb, 1.0, 1e-15);
  EXPECT_NEAR(p.melted.volume_m3, 4.0, 1e-15);
  const auto j = to_json(p);
  EXPECT_TRUE(j["melted"].contains("alpha_gb"));
  EXPECT_TRUE(j["whole"].contains("beta"));
}

TEST(ThermalHistory, BadThresholdsAreRejected) {
  const double T0[1] = {300.0};
  EXPECT_THROW(ThermalHistory(1, ThermalThresholds{1878.0, 800.0, 848.0, 10.0}, T0), lpbf::Error);
  EXPECT_THROW(ThermalHistory(1, ThermalThresholds{1878.0, 1268.0, 848.0, 0.0}, T0), lpbf::Error);
}
