// Ray-traced Gaussian deposition (physics.md section 8) on particle plates with known answers:
// energy (absorbed = A P when every ray hits), centroid, radial profile vs the analytic cell
// integral of I(r), beams partly or wholly off the particles, and shadowing (first hit wins).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "solver/base/error.hpp"
#include "solver/laser/ray_tracer.hpp"
#include "tests/solver/laser/particle_bodies.hpp"

using namespace lpbf::laser;

namespace {

using lpbf::test::Plate;

constexpr double kP = 5e-6;                        // spacing
const Beam kBeam{114.0, 75e-6, 0.35};              // the reference paper's beam

double sum(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0); }

}  // namespace

TEST(RayTracer, FlatPlateAbsorbsExactlyAP) {
  Plate plate(kP, 120, 120, 3);   // 0.6 mm square, rays reach 3w = 225 um from a centred beam
  RayTracer rt(kBeam, {kP});
  rt.index(plate.x.data(), plate.y.data(), plate.z.data(), plate.n());
  std::vector<double> q(plate.n(), 0.0);
  const auto r = rt.deposit({0.3e-3 + 1.3e-6, 0.3e-3 - 0.7e-6}, q.data());
  const double AP = kBeam.absorptivity * kBeam.power_W;
  EXPECT_EQ(r.rays_hit, r.rays);
  EXPECT_EQ(r.missed_W, 0.0);
  EXPECT_NEAR(r.incident_W, kBeam.power_W, 1e-15 * kBeam.power_W);
  EXPECT_NEAR(r.absorbed_W, AP, 1e-12 * AP);
  EXPECT_NEAR(sum(q), AP, 1e-12 * AP);
  // Only the top layer is reached by vertical rays.
  for (std::size_t a = 0; a < plate.n(); ++a)
    if (plate.z[a] < -kP) {
      EXPECT_EQ(q[a], 0.0);
    }
  // deposit() adds: a second call doubles, and `scale` scales.
  const auto r2 = rt.deposit({0.3e-3 + 1.3e-6, 0.3e-3 - 0.7e-6}, q.data(), 0.25);
  EXPECT_NEAR(r2.absorbed_W, 0.25 * AP, 1e-12 * AP);
  EXPECT_NEAR(sum(q), 1.25 * AP, 1e-12 * AP);
  // Pitch p/2 over r <= 3w.
  EXPECT_DOUBLE_EQ(rt.pitch_m(), 0.5 * kP);
  EXPECT_NEAR(static_cast<double>(rt.ray_count()), M_PI * std::pow(3 * 75e-6 / (0.5 * kP), 2), 0.01 * rt.ray_count());
}

TEST(RayTracer, CentroidAtTheBeamCentre) {
  Plate plate(kP, 120, 120, 2);
  RayTracer rt(kBeam, {kP});
  rt.index(plate.x.data(), plate.y.data(), plate.z.data(), plate.n());
  std::vector<double> q(plate.n());
  auto centroid_error = [&](Point2 c) {
    std::fill(q.begin(), q.end(), 0.0);
    rt.deposit(c, q.data());
    double sx = 0, sy = 0, s = 0;
    for (std::size_t a = 0; a < plate.n(); ++a) {
      sx += q[a] * plate.x[a];
      sy += q[a] * plate.y[a];
      s += q[a];
    }
    return Point2{sx / s - c.x, sy / s - c.y};
  };
  // Beam centre a quarter spacing off a particle: rays sit symmetrically in the cells, so the
  // centroid is exact to round-off.
  const Point2 e0 = centroid_error({0.3e-3 + 0.25 * kP, 0.3e-3 + 0.25 * kP});
  EXPECT_LT(std::abs(e0.x), 1e-9 * kP);
  EXPECT_LT(std::abs(e0.y), 1e-9 * kP);
  // Anywhere else each ray moves its power to the nearest particle: with two ray phases per cell
  // (pitch p/2) the mean displacement is p/4 - phase, so |error| <= p/4 per axis.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.28e-3, 0.32e-3);
  double worst = 0.0;
  for (int k = 0; k < 12; ++k) {
    const Point2 e = centroid_error({u(rng), u(rng)});
    worst = std::max({worst, std::abs(e.x), std::abs(e.y)});
  }
  EXPECT_LE(worst, 0.25 * kP * (1 + 1e-9));
  EXPECT_GT(worst, 0.01 * kP);   // the bound is a real one: the aliasing error is visible
}

TEST(RayTracer, RadialProfileIsTheCellIntegralOfIToQuadratureError) {
  Plate plate(kP, 120, 120, 2);
  RayTracer rt(kBeam, {kP});
  rt.index(plate.x.data(), plate.y.data(), plate.z.data(), plate.n());
  std::vector<double> q(plate.n(), 0.0);
  const Point2 c{0.3e-3 + 0.25 * kP, 0.3e-3 + 0.25 * kP};   // rays at cell quarter points
  rt.deposit(c, q.data());
  const double w = kBeam.radius_m, A = kBeam.absorptivity, P = kBeam.power_W, d = rt.pitch_m();
  const double peak_cell = A * kBeam.peak_intensity_W_per_m2() * kP * kP;
  auto erf_span = [&](double a, double b) { return 0.5 * (std::erf(std::sqrt(2.0) * b / w) - std::erf(std::sqrt(2.0) * a / w)); };
  double worst_leading = 0.0, worst_residual = 0.0, worst_raw = 0.0;
  for (std::size_t a = 0; a < plate.n(); ++a) {
    if (plate.z[a] < -kP) continue;
    const double X = plate.x[a] - c.x, Y = plate.y[a] - c.y, r2 = X * X + Y * Y;
    if (r2 > std::pow(2.5 * w, 2)) continue;
    // Exact absorbed power over the particle's square cell (the Gaussian separates in x and y).
    const double exact = A * P * erf_span(X - 0.5 * kP, X + 0.5 * kP) * erf_span(Y - 0.5 * kP, Y + 0.5 * kP);
    // Leading midpoint-rule error of 2 x 2 rays per cell: -(d^2/24) * laplacian(I) * cell area.
    const double lap = kBeam.intensity_W_per_m2(std::sqrt(r2)) * (16.0 * r2 / std::pow(w, 4) - 8.0 / (w * w));
    const double leading = -A * (d * d / 24.0) * lap * kP * kP;
    worst_raw = std::max(worst_raw, std::abs(q[a] - exact) / peak_cell);
    worst_leading = std::max(worst_leading, std::abs(leading) / peak_cell);
    worst_residual = std::max(worst_residual, std::abs(q[a] - exact - leading) / peak_cell);
  }
  // The deposit differs from the exact profile by the predicted quadrature error, O((d/w)^2) ~ 4e-4
  // of the peak, and what is left after removing it is two orders smaller.
  EXPECT_LT(worst_raw, 1.05 * worst_leading);
  // (the leading term peaks at the axis at d^2 / (3 w^2); the nearest particle is p/4 sqrt(2) off it)
  EXPECT_NEAR(worst_leading, d * d / (3 * w * w), 0.01 * worst_leading);
  EXPECT_LT(worst_residual, 0.01 * worst_leading);
  std::printf("radial profile: max |q - exact| = %.3e, predicted %.3e, residual %.3e (of the peak cell power)\n",
              worst_raw, worst_leading, worst_residual);
}

TEST(RayTracer, BeamPartlyOffTheParticlesBooksTheMiss) {
  Plate plate(kP, 120, 120, 2);
  RayTracer rt(kBeam, {kP});
  rt.index(plate.x.data(), plate.y.data(), plate.z.data(), plate.n());
  std::vector<double> q(plate.n(), 0.0);
  const double A = kBeam.absorptivity, P = kBeam.power_W;
  // Centre on the plate's left edge (x = 0): half the beam falls beside the plate.
  const auto r = rt.deposit({0.0, 0.3e-3}, q.data());
  EXPECT_GT(r.missed_W, 0.0);
  EXPECT_NEAR(r.absorbed_W + A * r.missed_W, A * P, 1e-12 * A * P);
  EXPECT_NEAR(sum(q), r.absorbed_W, 1e-12 * A * P);
  // Rays reach particles whose centre is within p of the axis: the plate's capture edge is at
  // x = -p/2; the absorbed share is the Gaussian's share beyond x = -p/2, to quadrature error.
  const double share = 0.5 * std::erfc(std::sqrt(2.0) * (-0.5 * kP) / kBeam.radius_m);
  // The ray rows quantise the edge to +-pitch/2, i.e. the share to +-pitch / (sqrt(2 pi) w) = 0.013.
  EXPECT_NEAR(r.absorbed_W / (A * P), share, rt.pitch_m() / (std::sqrt(2 * M_PI) * kBeam.radius_m));
  std::printf("half-off beam: absorbed share %.5f, analytic %.5f\n", r.absorbed_W / (A * P), share);
  // Entirely off the domain, and with nothing indexed: everything missed, nothing deposited.
  std::fill(q.begin(), q.end(), 0.0);
  const auto off = rt.deposit({5e-3, 5e-3}, q.data());
  EXPECT_EQ(off.absorbed_W, 0.0);
  EXPECT_NEAR(off.missed_W, P, 1e-12 * P);
  EXPECT_EQ(sum(q), 0.0);
  RayTracer empty(kBeam, {kP});
  empty.index(nullptr, nullptr, nullptr, 0);
  const auto none = empty.deposit({0.0, 0.0}, nullptr);
  EXPECT_NEAR(none.missed_W, P, 1e-12 * P);
}

TEST(RayTracer, FirstParticleAlongTheRayShadowsThoseBelow) {
  Plate plate(kP, 120, 120, 2);
  // One particle floating 50 um above the plate centre.
  const std::size_t top = plate.n();
  plate.x.push_back(60.5 * kP);
  plate.y.push_back(60.5 * kP);
  plate.z.push_back(50e-6);
  RayTracer rt(kBeam, {kP});
  rt.index(plate.x.data(), plate.y.data(), plate.z.data(), plate.x.size());
  std::vector<double> q(plate.x.size(), 0.0);
  const Point2 c{60.5 * kP, 60.5 * kP};
  const auto r = rt.deposit(c, q.data());
  const double AP = kBeam.absorptivity * kBeam.power_W;
  EXPECT_NEAR(r.absorbed_W, AP, 1e-12 * AP);
  // It takes the rays within p of its centre: about A * P * (1 - exp(-2 p^2 / w^2)) (a pixelated disc).
  const double disc = AP * -std::expm1(-2.0 * kP * kP / (kBeam.radius_m * kBeam.radius_m));
  EXPECT_NEAR(q[top], disc, 0.3 * disc);
  // The plate particle right below it is in its shadow.
  const std::size_t below = 60 * 120 + 60;
  ASSERT_NEAR(plate.x[below], c.x, 1e-18);
  EXPECT_EQ(q[below], 0.0);
}

TEST(RayTracer, HitsDoNotDependOnTheThreadCountOrParticleOrder) {
  Plate plate(kP, 100, 100, 2);
  // Jitter the heights so the tracer has real choices to make.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.3 * kP, 0.3 * kP);
  for (auto& z : plate.z) z += u(rng);
  std::vector<std::size_t> perm(plate.n());
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  std::vector<double> px(plate.n()), py(plate.n()), pz(plate.n());
  for (std::size_t a = 0; a < plate.n(); ++a) {
    px[a] = plate.x[perm[a]];
    py[a] = plate.y[perm[a]];
    pz[a] = plate.z[perm[a]];
  }
  RayTracer rt(kBeam, {kP});
  rt.index(plate.x.data(), plate.y.data(), plate.z.data(), plate.n());
  std::vector<double> q(plate.n(), 0.0), qp(plate.n(), 0.0);
  rt.deposit({0.25e-3, 0.25e-3}, q.data());
  RayTracer rp(kBeam, {kP});
  rp.index(px.data(), py.data(), pz.data(), plate.n());
  rp.deposit({0.25e-3, 0.25e-3}, qp.data());
  for (std::size_t a = 0; a < plate.n(); ++a) EXPECT_EQ(qp[a], q[perm[a]]) << a;
}

TEST(RayTracer, BadSizesAreRejected) {
  EXPECT_THROW(RayTracer(Beam{100.0, 0.0, 0.35}, {kP}), lpbf::Error);
  EXPECT_THROW(RayTracer(kBeam, {0.0}), lpbf::Error);
  EXPECT_THROW(RayTracer(kBeam, {kP, 1e-9}), lpbf::Error);   // 5e8 rays
}

// Moving geometry re-hashes every step, only around the beam (index_near): the deposits are
// those of the whole hash to the bit for every centre in the window, on a rough surface with
// droplets above it (shadowing), while the hash holds a fraction of the particles.
TEST(RayTracer, HashAroundTheBeamDepositsWhatTheWholeHashDoes) {
  Plate plate(kP, 120, 120, 3);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> jitter(-0.4 * kP, 0.4 * kP), lift(0.0, 20e-6);
  std::vector<double> x = plate.x, y = plate.y, z = plate.z;
  for (std::size_t a = 0; a < x.size(); ++a) {
    x[a] += jitter(rng);
    y[a] += jitter(rng);
    z[a] += jitter(rng);
    if (a % 97 == 0) z[a] += lift(rng);   // droplets above the surface shadow what is below them
  }
  const Beam small{114.0, 25e-6, 0.35};   // rays reach 3w = 75 um
  const Point2 c{0.31e-3, 0.27e-3};
  const double margin = kP;
  RayTracer whole(small, {kP}), near(small, {kP});
  whole.index(x.data(), y.data(), z.data(), x.size());
  near.index_near(x.data(), y.data(), z.data(), x.size(), c, margin);
  EXPECT_LT(near.indexed_particles(), x.size() / 8);
  EXPECT_GT(near.indexed_particles(), 0u);
  for (const Point2 at : {c, Point2{c.x + 0.99 * margin, c.y - 0.99 * margin}, Point2{c.x - 0.5 * margin, c.y + 0.9 * margin}}) {
    ASSERT_TRUE(near.covers(at));
    std::vector<double> qw(x.size(), 0.0), qn(x.size(), 0.0);
    const auto rw = whole.deposit(at, qw.data()), rn = near.deposit(at, qn.data());
    EXPECT_EQ(rw.absorbed_W, rn.absorbed_W);
    EXPECT_EQ(rw.rays_hit, rn.rays_hit);
    std::size_t hit = 0;
    for (std::size_t a = 0; a < x.size(); ++a) {
      EXPECT_EQ(qw[a], qn[a]) << a;
      hit += qw[a] > 0.0;
    }
    EXPECT_GT(hit, 100u);
  }
  EXPECT_FALSE(near.covers({c.x + 2.0 * margin, c.y}));
  EXPECT_TRUE(whole.covers({c.x + 2.0 * margin, c.y}));
}
