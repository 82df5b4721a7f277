// Eagar-Tsai moving Gaussian source: the small-spot limit must be Rosenthal's point source
// (physics.md section 11.1 numbers), a wide spot must keep Rosenthal's far field, and the summary
// blocks must be those of the SPH metrics.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "solver/base/error.hpp"
#include "solver/metrics/eagar_tsai.hpp"

using namespace lpbf::metrics;

namespace {
// physics.md 11.1: A P = 39.9 W, v = 0.6 m/s, k = 25, rho c = 2.8e6, T0 = 300 K.
constexpr double kQ = 39.9, kV = 0.6, kK = 25.0, kRhoC = 2.8e6, kT0 = 300.0;

double rosenthal_K(double xi, double y, double z) {
  const double alpha = kK / kRhoC, R = std::sqrt(xi * xi + y * y + z * z);
  return kT0 + kQ / (2 * std::numbers::pi * kK * R) * std::exp(-kV * (xi + R) / (2 * alpha));
}

EagarTsai model(double w) { return EagarTsai({kQ, kV, w, kK, kRhoC, kT0}); }
}  // namespace

TEST(EagarTsai, SmallSpotFieldConvergesToRosenthalAtSecondOrder) {
  // The Gaussian's correction to the point source is O((w / R)^2) (and O((w v / alpha)^2) ahead of
  // the beam): halving w must cut the difference by ~4, and at w = 0.5 um it is below 3e-4.
  const EagarTsai a = model(1e-6), b = model(0.5e-6);
  for (const auto& p : {std::array<double, 3>{-100e-6, 0, 0}, {-300e-6, 0, 0}, {-50e-6, 40e-6, 0}, {-80e-6, 0, 30e-6},
                        {30e-6, 0, 0}, {-1e-3, 100e-6, 100e-6}, {0.0, 20e-6, 20e-6}}) {
    const double R = rosenthal_K(p[0], p[1], p[2]) - kT0;
    const double ea = (a.temperature_K(p[0], p[1], p[2]) - kT0 - R) / R, eb = (b.temperature_K(p[0], p[1], p[2]) - kT0 - R) / R;
    EXPECT_LT(std::abs(eb), 3e-4) << p[0] << " " << p[1] << " " << p[2];
    EXPECT_NEAR(ea / eb, 4.0, 0.2) << p[0] << " " << p[1] << " " << p[2];
  }
}

TEST(EagarTsai, SmallSpotReproducesThePhysicsMdRosenthalNumbers) {
  const EagarTsai et = model(1e-6);
  // Trailing-centreline cooling rates (physics.md 11.1, three significant figures).
  EXPECT_NEAR(et.centreline_cooling_rate_K_per_s(1933.0), 6.30e6, 0.005 * 6.30e6);
  EXPECT_NEAR(et.centreline_cooling_rate_K_per_s(1268.0), 2.21e6, 0.005 * 2.21e6);
  EXPECT_NEAR(et.centreline_cooling_rate_K_per_s(848.0), 7.09e5, 0.005 * 7.09e5);
  // and the closed form 2 pi k v (T - T0)^2 / (A P) to the small-spot correction
  for (double T : {1933.0, 1268.0, 848.0}) {
    const double exact = 2 * std::numbers::pi * kK * kV * std::pow(T - kT0, 2) / kQ;
    EXPECT_NEAR(et.centreline_cooling_rate_K_per_s(T), exact, 1e-3 * exact) << T;
  }
  // Melt pool at the liquidus: half-width 52.8 um, tail 156 um; depth = half-width (hemispherical
  // symmetry of a surface point source on a semi-infinite body).
  const EagarTsaiMeltPool m = et.melt_pool(1933.0);
  EXPECT_NEAR(0.5 * m.width_m, 52.8e-6, 0.1e-6);
  EXPECT_NEAR(m.depth_m, 0.5 * m.width_m, 2e-3 * m.depth_m);
  EXPECT_NEAR(-et.trailing_xi_m(1933.0), 156e-6, 1e-6);
  EXPECT_GT(m.max_T_K, 1e5);   // a 1 um spot is nearly singular
}

TEST(EagarTsai, WideSpotKeepsTheFarFieldAndLowersThePeak) {
  const EagarTsai point = model(1e-6), beam = model(75e-6);
  // Far behind, Rosenthal's wake is a lateral Gaussian of variance 2 alpha |xi| / v and the beam
  // only convolves it in y with variance s^2 = w^2 / 4: amplitude ratio sqrt(var / (var + s^2)).
  for (double xi : {-5e-3, -10e-3}) {
    const double var = 2 * (kK / kRhoC) * std::abs(xi) / kV, s2 = 0.25 * 75e-6 * 75e-6;
    const double predicted = std::sqrt(var / (var + s2));
    const double ratio = (beam.temperature_K(xi, 0, 0) - kT0) / (point.temperature_K(xi, 0, 0) - kT0);
    EXPECT_NEAR(ratio, predicted, 0.02 * (1 - predicted)) << xi;
  }
  const EagarTsaiMeltPool mb = beam.melt_pool(1878.0), mp = point.melt_pool(1878.0);
  EXPECT_LT(mb.max_T_K, 0.1 * mp.max_T_K);
  EXPECT_GT(mb.max_T_K, 1878.0);
  // Spreading the same power widens and shallows the pool.
  EXPECT_LT(mb.depth_m / mb.width_m, mp.depth_m / mp.width_m);
  std::printf("Eagar-Tsai, w = 75 um, 39.9 W, 0.6 m/s: width %.1f um, depth %.1f um, length %.1f um, Tmax %.0f K, "
              "cross-section %.3e m^2\n",
              mb.width_m * 1e6, mb.depth_m * 1e6, mb.length_m * 1e6, mb.max_T_K, mb.cross_section_m2);
}

TEST(EagarTsai, SummaryBlocksFollowTheMetricsContract) {
  const EagarTsai et = model(75e-6);
  const ThermalThresholds th{};
  const auto t0 = std::chrono::steady_clock::now();
  const auto j = et.summary(th, 0.5e-3);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& mp = j["melt_pool"];
  for (const char* k : {"width_m", "depth_m", "length_m", "max_T_K", "melted_volume_m3", "regime", "regime_criterion"})
    EXPECT_TRUE(mp.contains(k)) << k;
  EXPECT_EQ(mp["regime"], "conduction");
  // Melted cross-section lies between the inscribed triangle and the bounding rectangle of the pool.
  const double W = mp["width_m"], D = mp["depth_m"], A = mp["cross_section_m2"];
  EXPECT_GT(A, 0.5 * W * D);
  EXPECT_LT(A, W * D);
  EXPECT_NEAR(mp["melted_volume_m3"].get<double>(), A * 0.5e-3, 1e-12 * A);
  const auto& cr = j["cooling_rate_K_per_s"];
  // Rates over the cross-section: positive, ordered, and the fastest (grid points next to the axis)
  // equal to the surface-centreline interval rate.
  const double med = cr["median"], p90 = cr["p90"], mx = cr["max"];
  EXPECT_GT(med, 0.0);
  EXPECT_LE(med, p90);
  EXPECT_LE(p90, mx);
  const double ys = et.trailing_xi_m(th.beta_transus_K), yms = et.trailing_xi_m(th.martensite_start_K);
  const double centre = (th.beta_transus_K - th.martensite_start_K) * kV / (ys - yms);
  EXPECT_NEAR(mx, centre, 0.02 * centre);
  std::printf("Eagar-Tsai summary in %.2f s: T_beta->Ms median %.3e p90 %.3e max %.3e (centreline %.3e) K/s; "
              "at solidification median %.3e K/s\n",
              secs, med, p90, mx, centre, cr["at_solidification"]["median"].get<double>());
}

TEST(EagarTsai, NonPhysicalInputsAreRejected) {
  EXPECT_THROW(EagarTsai({kQ, 0.0, 75e-6, kK, kRhoC, kT0}), lpbf::Error);
  EXPECT_THROW(EagarTsai({kQ, kV, 0.0, kK, kRhoC, kT0}), lpbf::Error);
  EXPECT_THROW(EagarTsai({-1.0, kV, 75e-6, kK, kRhoC, kT0}), lpbf::Error);
}
