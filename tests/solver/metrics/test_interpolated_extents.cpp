// Melt-pool extents between particles (solver/metrics/level_crossing.hpp) on analytic conduction
// fields whose solidus isotherm is known in closed form, sampled on lattices p, p/2, p/4 and on
// jittered (off-lattice) clouds: the interpolated extents converge with p where the particle
// extents stay on the lattice's staircase.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "solver/metrics/summary.hpp"
#include "solver/metrics/thermal_history.hpp"

using namespace lpbf::metrics;

namespace {

const ThermalThresholds kTh{};   // solidus 1878 K
constexpr double kT0 = 300.0;

// A block of lattice cells of spacing p over [0, Lx] x [0, Ly] x [-Lz, 0] (centres at (i + 1/2) p),
// each particle displaced by a uniform random offset of up to +-jitter p per axis.
struct Cloud {
  std::vector<double> x, y, z, v;
  lpbf::neighbors::PairList pairs;
  NeighbourView nb;
  double p;
  Cloud(double spacing, double Lx, double Ly, double Lz, double jitter = 0.0, unsigned seed = 1) : p(spacing) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-jitter * p, jitter * p);
    const auto nx = std::lround(Lx / p), ny = std::lround(Ly / p), nz = std::lround(Lz / p);
    for (long k = 0; k < nz; ++k)
      for (long j = 0; j < ny; ++j)
        for (long i = 0; i < nx; ++i) {
          x.push_back((i + 0.5) * p + u(rng));
          y.push_back((j + 0.5) * p + u(rng));
          z.push_back(-(k + 0.5) * p + u(rng));
          v.push_back(p * p * p);
        }
    // Pairs of the solver's default kernel support, 2h = 2.6 p.
    const lpbf::neighbors::Positions pos{x.data(), y.data(), z.data(), n()};
    nb.box = lpbf::neighbors::bounding_box(pos, p);
    nb.radius_m = 2.6 * p;
    lpbf::neighbors::CellGrid grid;
    lpbf::neighbors::build_pairs(pos, nb.radius_m, nb.box, grid, pairs);
    nb.pairs = &pairs;
  }
  Cloud(const Cloud&) = delete;   // nb points at pairs
  std::size_t n() const { return x.size(); }
  ParticleGeometry geometry() const { return {x.data(), y.data(), z.data(), v.data(), n(), nb}; }
};

// The melt pool of a peak-temperature field T(x, y, z) (reached at one instant, so the current
// field at that instant is the same and gives the length).
template <class Field>
MeltPool pool_of(const Cloud& c, Field T_of) {
  std::vector<double> T(c.n());
  for (std::size_t i = 0; i < c.n(); ++i) T[i] = T_of(c.x[i], c.y[i], c.z[i]);
  const std::vector<double> T0(c.n(), kT0);
  ThermalHistory h(c.n(), kTh, T0.data());
  std::vector<std::uint32_t> idx(c.n());
  std::iota(idx.begin(), idx.end(), 0u);
  h.update(1e-3, T.data(), idx.data(), idx.size());
  const ParticleGeometry g = c.geometry();
  PoolLengthTracker length(kTh.solidus_K);
  length.observe(g, T.data(), idx.data(), idx.size());
  MeltPoolOptions o;
  o.z_bottom_m = -1.0;
  return melt_pool(g, h, o, length);
}

// erfc^-1 by Newton's method on erfc (monotone, convex on the branch used).
double erfc_inverse(double y) {
  double x = 0.0;
  for (int i = 0; i < 60; ++i) x += (std::erfc(x) - y) / (2.0 / std::sqrt(M_PI) * std::exp(-x * x));
  return x;
}

// Semi-infinite solid z < 0 whose surface is held at Ts from t = 0 (Carslaw & Jaeger 1959, 2.4):
//   T(d, t) = T0 + (Ts - T0) erfc(d / (2 sqrt(alpha t))),   d = -z,
// rising at every depth, so the peak at time t is T(d, t) and the solidus depth is exactly
//   d* = 2 sqrt(alpha t) erfc^-1((T_solidus - T0) / (Ts - T0)).
struct SurfaceStep {
  double alpha_m2_per_s = 25.0 / 2.8e6;   // k / (rho c), Ti-6Al-4V-like constants
  double Ts_K = 3000.0;
  double t_s;
  double T(double depth) const { return kT0 + (Ts_K - kT0) * std::erfc(depth / (2.0 * std::sqrt(alpha_m2_per_s * t_s))); }
  double solidus_depth() const {
    return 2.0 * std::sqrt(alpha_m2_per_s * t_s) * erfc_inverse((kTh.solidus_K - kT0) / (Ts_K - kT0));
  }
  // Largest |T''| / |T'| within `band` of the isotherm: the linear-interpolation error bound
  // |c - d*| <= (delta^2 / 8) max|T''| / min|T'| over a cell of length delta. For erfc,
  // T''/T' = -d / (2 alpha t).
  double curvature_ratio(double band) const { return (solidus_depth() + band) / (2.0 * alpha_m2_per_s * t_s); }
};

double order(double e_coarse, double e_fine) { return std::log2(e_coarse / e_fine); }

// Steady point source q on the surface of a semi-infinite solid (Rosenthal's solution at zero
// speed; Carslaw & Jaeger 1959, 10.2): T = T0 + q / (2 pi k r). The solidus isotherm is the
// hemisphere r* = q / (2 pi k (T_solidus - T0)): width 2 r*, depth r*, length 2 r*.
struct PointSource {
  double x0, y0;
  double r_star;   // q / (2 pi k) = r* (T_solidus - T0)
  double T(double x, double y, double z) const {
    return kT0 + r_star * (kTh.solidus_K - kT0) / std::sqrt((x - x0) * (x - x0) + (y - y0) * (y - y0) + z * z);
  }
};

struct Errors {
  double width, depth, length;
  double worst() const { return std::max({width, depth, length}); }
};
Errors hemisphere_errors(const MeltPool& m, double r_star, bool particles) {
  if (particles)
    return {std::abs(m.width_particles_m - 2 * r_star), std::abs(m.depth_particles_m - r_star),
            std::abs(m.length_particles_m - 2 * r_star)};
  return {std::abs(m.width_m - 2 * r_star), std::abs(m.depth_m - r_star), std::abs(m.length_m - 2 * r_star)};
}

}  // namespace

TEST(InterpolatedExtents, OneDimensionalConductionDepthConvergesWhereParticleExtentsDoNot) {
  // Exposures whose solidus depth d* sweeps one coarse spacing (30 ... 40 um), each sampled on
  // lattices p = 10, 5, 2.5 um (a 4 x 4-column block: the field is 1-D).
  const double spacing[3] = {10e-6, 5e-6, 2.5e-6};
  double sup_interp[3] = {0, 0, 0}, sup_part[3] = {0, 0, 0};
  int stuck_particle_cases = 0;
  const int cases = 21;
  for (int c = 0; c < cases; ++c) {
    SurfaceStep f;
    // d* = 30 + 10 c / (cases - 1) um + 0.013 um (off every face): t from the closed form.
    const double target = 30.13e-6 + 10e-6 * c / (cases - 1);
    const double eta = erfc_inverse((kTh.solidus_K - kT0) / (f.Ts_K - kT0));
    f.t_s = std::pow(target / (2.0 * eta), 2) / f.alpha_m2_per_s;
    const double exact = f.solidus_depth();
    ASSERT_NEAR(exact, target, 1e-12);
    double e_interp[3], e_part[3];
    for (int i = 0; i < 3; ++i) {
      const double p = spacing[i];
      const Cloud cloud(p, 4 * p, 4 * p, 80e-6);
      const MeltPool m = pool_of(cloud, [&](double, double, double z) { return f.T(-z); });
      e_interp[i] = std::abs(m.depth_m - exact);
      e_part[i] = std::abs(m.depth_particles_m - exact);
      // Linear interpolation along the lattice line: within the interpolation bound, O(p^2).
      EXPECT_LE(e_interp[i], p * p / 8.0 * f.curvature_ratio(p) * 1.01 + 1e-15) << "d* " << exact << " p " << p;
      // The particle extent is a lattice face: within half a spacing, and no better in general.
      EXPECT_LE(e_part[i], 0.5 * p * (1 + 1e-9));
      sup_interp[i] = std::max(sup_interp[i], e_interp[i]);
      sup_part[i] = std::max(sup_part[i], e_part[i]);
    }
    // Refining p by 4 leaves the particle extent's error where it was (d* just past a face common
    // to all three lattices): no convergence at all.
    if (e_part[2] > 0.5 * e_part[0]) ++stuck_particle_cases;
  }
  // Over the family, the interpolated depth's worst error falls at second order; the particle
  // extent's worst error stays half a spacing (its error over p does not shrink).
  EXPECT_GE(order(sup_interp[0], sup_interp[1]), 1.0);
  EXPECT_GE(order(sup_interp[1], sup_interp[2]), 1.0);
  EXPECT_LT(sup_interp[0], 0.05 * spacing[0]);
  for (int i = 0; i < 3; ++i) EXPECT_GT(sup_part[i], 0.4 * spacing[i]) << spacing[i];
  EXPECT_GE(stuck_particle_cases, 1);
  RecordProperty("sup_interp_um", ::testing::PrintToString(std::vector<double>{sup_interp[0] * 1e6, sup_interp[1] * 1e6, sup_interp[2] * 1e6}));
  RecordProperty("sup_particles_um", ::testing::PrintToString(std::vector<double>{sup_part[0] * 1e6, sup_part[1] * 1e6, sup_part[2] * 1e6}));
}

TEST(InterpolatedExtents, HemisphericalPoolGivesWidthDepthAndLengthAtSecondOrder) {
  // r* = 40.3 um, the source at 16 positions spread over a coarse cell (golden-ratio sequence, so
  // they stay spread over the finer cells too), lattices 10, 5, 2.5 um.
  const double spacing[3] = {10e-6, 5e-6, 2.5e-6};
  const double r_star = 40.3e-6;
  Errors sup_interp[3] = {}, sup_part[3] = {};
  auto sup = [](Errors& s, const Errors& e) {
    s = {std::max(s.width, e.width), std::max(s.depth, e.depth), std::max(s.length, e.length)};
  };
  for (int i = 0; i < 3; ++i) {
    const double p = spacing[i];
    const Cloud cloud(p, 160e-6, 160e-6, 80e-6);
    for (int s = 0; s < 16; ++s) {
      const double u = std::fmod(0.5 + s * 0.6180339887498949, 1.0), w = std::fmod(0.5 + s * 0.7548776662466927, 1.0);
      const PointSource f{80e-6 + 10e-6 * u, 80e-6 + 10e-6 * w, r_star};
      const MeltPool m = pool_of(cloud, [&](double x, double y, double z) { return f.T(x, y, z); });
      sup(sup_interp[i], hemisphere_errors(m, r_star, false));
      sup(sup_part[i], hemisphere_errors(m, r_star, true));
    }
  }
  // Interpolation along the lattice lines, the top layer half a spacing below the surface and the
  // lattice lines missing the source by up to p/2 are all O(p^2) for the hemisphere.
  for (double Errors::*q : {&Errors::width, &Errors::depth, &Errors::length}) {
    EXPECT_GE(order(sup_interp[0].*q, sup_interp[1].*q), 1.0);
    EXPECT_GE(order(sup_interp[1].*q, sup_interp[2].*q), 1.0);
  }
  // The particle depth sits on the face at 40 um on all three lattices: its error (0.3 um) does
  // not shrink at all.
  EXPECT_GT(sup_part[2].depth, 0.9 * sup_part[0].depth);
  EXPECT_LT(sup_interp[2].depth, sup_part[2].depth);
  RecordProperty("sup_interp_width_um", ::testing::PrintToString(std::vector<double>{sup_interp[0].width * 1e6, sup_interp[1].width * 1e6, sup_interp[2].width * 1e6}));
  RecordProperty("sup_interp_depth_um", ::testing::PrintToString(std::vector<double>{sup_interp[0].depth * 1e6, sup_interp[1].depth * 1e6, sup_interp[2].depth * 1e6}));
  RecordProperty("sup_interp_length_um", ::testing::PrintToString(std::vector<double>{sup_interp[0].length * 1e6, sup_interp[1].length * 1e6, sup_interp[2].length * 1e6}));
  RecordProperty("sup_particles_width_um", ::testing::PrintToString(std::vector<double>{sup_part[0].width * 1e6, sup_part[1].width * 1e6, sup_part[2].width * 1e6}));
}

TEST(InterpolatedExtents, JitteredParticlesStayWithinATenthOfTheSpacing) {
  // Off the lattice (each particle displaced by up to +-0.3 p per axis, as grains and moved melt
  // sit) the crossing from the nearest partner in the 30-degree cone stays within p / 10 of the
  // exact extents, where the particle extents are off by up to p / 2.
  const double p = 5e-6, r_star = 40.3e-6;
  const PointSource f{80.7e-6, 79.4e-6, r_star};
  SurfaceStep g;
  g.t_s = 250e-6;   // d* = 36.7 um
  for (double jitter : {0.1, 0.2, 0.3}) {
    const Cloud cloud(p, 160e-6, 160e-6, 80e-6, jitter, 7);
    const MeltPool m = pool_of(cloud, [&](double x, double y, double z) { return f.T(x, y, z); });
    const Errors e = hemisphere_errors(m, r_star, false);
    EXPECT_LT(e.worst(), 0.1 * p) << "jitter " << jitter << ": width " << e.width << " depth " << e.depth
                                  << " length " << e.length;
    const MeltPool d = pool_of(cloud, [&](double, double, double z) { return g.T(-z); });
    EXPECT_LT(std::abs(d.depth_m - g.solidus_depth()), 0.1 * p) << "jitter " << jitter;
  }
}

TEST(InterpolatedExtents, NoPartnerAcrossAGapBetweenBodiesSoTheExtentStopsAtTheFace) {
  // Two bodies meeting at z = -40 um (a grain resting on the plate, say); the 1-D field's solidus
  // lies at 36.7 um, inside the upper body's bottom layer at p = 10 um (centre 35 um). Within the
  // contact distance (p, the default) the lower body's top layer is the partner and the depth is
  // interpolated; with a contact distance below p the bodies do not touch, nothing lies beyond
  // the upper body's bottom layer and the depth runs to its face at 40 um.
  const double p = 10e-6;
  Cloud cloud(p, 4 * p, 4 * p, 80e-6);
  std::vector<std::int32_t> body(cloud.n());
  for (std::size_t i = 0; i < cloud.n(); ++i) body[i] = cloud.z[i] < -40e-6 ? -1 : 0;
  SurfaceStep f;
  f.t_s = 250e-6;
  cloud.nb.grain = body.data();
  cloud.nb.contact_m = p * (1 + 1e-9);
  const MeltPool touching = pool_of(cloud, [&](double, double, double z) { return f.T(-z); });
  EXPECT_NEAR(touching.depth_m, f.solidus_depth(), p * p / 8.0 * f.curvature_ratio(p));
  cloud.nb.contact_m = 0.5 * p;
  const MeltPool apart = pool_of(cloud, [&](double, double, double z) { return f.T(-z); });
  EXPECT_NEAR(apart.depth_m, 40e-6, 1e-12);
  EXPECT_DOUBLE_EQ(apart.depth_m, apart.depth_particles_m);
}
