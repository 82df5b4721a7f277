// Fresnel absorption with specular multiple reflection (laser.absorption = "fresnel",
// physics.md 8) on particle bodies with known answers: a flat plate under a tilted beam (A(phi)
// of Cho & Na's law), a V-groove (the bounce count and absorptivity of specular reflection in a
// wedge, from the unfolded-wedge construction), a blind cylindrical cavity against Gouffe's
// formula, and the per-ray ledger absorbed + missed + reflected-out + residual = incident.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <numeric>
#include <random>

#include <omp.h>
#include <vector>

#include "solver/base/error.hpp"
#include "solver/core/kernels.hpp"
#include "solver/laser/fresnel.hpp"
#include "solver/laser/ray_tracer.hpp"
#include "tests/solver/laser/particle_bodies.hpp"

using namespace lpbf::laser;
using lpbf::test::Body;

namespace {

constexpr double kP = 5e-6;
constexpr double kDeg = std::numbers::pi / 180.0;

RayGridOptions fresnel_options(SurfaceNormal normal, double incidence_deg = 0.0) {
  RayGridOptions o{kP};
  o.absorption = Absorption::fresnel;
  o.normal = normal;
  o.incidence_deg = incidence_deg;
  return o;
}

struct Traced {
  DepositResult r;
  std::vector<double> q;
};

Traced trace(const Body& b, const Beam& beam, const RayGridOptions& o, Point2 centre) {
  RayTracer rt(beam, o);
  rt.index(b.x.data(), b.y.data(), b.z.data(), b.n());
  Traced t{{}, std::vector<double>(b.n(), 0.0)};
  t.r = rt.deposit(centre, t.q.data());
  return t;
}

double ledger_error(const DepositResult& r) {
  return std::abs(r.absorbed_W + r.missed_W + r.reflected_out_W + r.residual_W - r.incident_W) / r.incident_W;
}

}  // namespace

TEST(Fresnel, LawFitsTheNormalAbsorptivityAndVanishesAtGrazing) {
  for (const double a0 : {0.0, 0.1, 0.35, 0.6, kFresnelMaxNormalAbsorptivity}) {
    const double eps = fresnel_epsilon_for_normal_absorptivity(a0);
    EXPECT_NEAR(fresnel_absorptivity(1.0, eps), a0, 1e-14);
    EXPECT_NEAR(fresnel_absorptivity(0.0, eps), 0.0, 1e-15);
  }
  EXPECT_NEAR(fresnel_epsilon_for_normal_absorptivity(0.35), 0.217121, 1e-6);
  EXPECT_THROW(fresnel_epsilon_for_normal_absorptivity(0.9), lpbf::Error);
  // A metal's p-polarised reflectance dips near grazing (pseudo-Brewster): A(phi) rises above
  // A(0) before falling to 0 at 90 degrees.
  const double eps = fresnel_epsilon_for_normal_absorptivity(0.35);
  EXPECT_GT(fresnel_absorptivity(std::cos(80 * kDeg), eps), 0.35);
}

TEST(Fresnel, FlatPlateUnderATiltedBeamAbsorbsAOfTheAngle) {
  // 0.5 x 0.2 mm plate; a 20 um beam (w = 10 um): at 80 degrees its footprint is 6 w / cos 80 = 0.35 mm long.
  const lpbf::test::Plate plate(kP, 100, 40, 3);
  const Beam beam{100.0, 10e-6, 0.35};
  const double eps = fresnel_epsilon_for_normal_absorptivity(beam.absorptivity);
  for (const auto normal : {SurfaceNormal::sph, SurfaceNormal::sphere})
    for (const double deg : {0.0, 30.0, 60.0, 80.0}) {
      const auto t = trace(plate, beam, fresnel_options(normal, deg), {0.25e-3, 0.1e-3});
      const double expect = fresnel_absorptivity(std::cos(deg * kDeg), eps);
      const double got = t.r.absorbed_W / t.r.incident_W;
      std::printf("flat plate %s normal, %2.0f deg: A = %.6f, Fresnel %.6f, error %+.2e, hits/ray %.3f\n",
                  normal == SurfaceNormal::sph ? "sph   " : "sphere", deg, got, expect, got - expect,
                  static_cast<double>(t.r.hits) / t.r.rays);
      EXPECT_LT(ledger_error(t.r), 1e-12);
      EXPECT_EQ(t.r.missed_W, 0.0);
      if (normal == SurfaceNormal::sphere) {
        // The capture spheres' bumps tilt their normals by up to 45 degrees: a rough plate.
        if (deg == 0.0) {
          EXPECT_GT(std::abs(got - expect), 0.01);
        }
        continue;
      }
      // The colour gradient of the top layer is exactly vertical: one hit at the beam's angle.
      if (deg <= 60.0) {
        EXPECT_NEAR(got, expect, 1e-12);
        EXPECT_EQ(t.r.hits, t.r.rays);
      } else {
        // Reflected 10 degrees above the plate, some rays clip the next particles' capture
        // spheres (bumps of 0.29 p): at most one extra hit each, absorbing at most max A of
        // the 1 - A(80) they carry.
        double a_max = 0.0;
        for (int k = 0; k <= 9000; ++k) a_max = std::max(a_max, fresnel_absorptivity(std::cos(k * 0.01 * kDeg), eps));
        EXPECT_LE(t.r.max_hits_of_a_ray, 2u);
        EXPECT_GT(got, expect);
        EXPECT_LT(got - expect, (1.0 - expect) * a_max);
      }
    }
}

namespace {
// Specular reflection in a wedge of full opening angle phi, for a ray parallel to its bisector:
// unfolding the wedge into mirror copies makes the ray straight, crossing the copies' walls at
// angles alpha_j = (2j + 1) phi / 2 < pi from the bisector, each a bounce at incidence
// |pi/2 - alpha_j|; N = ceil(pi / phi - 1/2) bounces, A = 1 - prod (1 - A(incidence_j)).
struct WedgeAnswer {
  int bounces = 0;
  double absorptivity = 0.0;
};
WedgeAnswer wedge_answer(double phi, double eps) {
  WedgeAnswer w;
  double kept = 1.0;
  for (int j = 0; (2 * j + 1) * 0.5 * phi < std::numbers::pi - 1e-12; ++j) {
    const double alpha = (2 * j + 1) * 0.5 * phi;
    kept *= 1.0 - fresnel_absorptivity(std::cos(std::abs(0.5 * std::numbers::pi - alpha)), eps);
    ++w.bounces;
  }
  w.absorptivity = 1.0 - kept;
  return w;
}
}  // namespace

TEST(Fresnel, VGrooveBouncesAndAbsorbsAsTheUnfoldedWedge) {
  const Beam beam{100.0, 8e-6, 0.35};
  const double eps = fresnel_epsilon_for_normal_absorptivity(beam.absorptivity);
  for (const double deg : {90.0, 60.0}) {
    const lpbf::test::VGroove groove(kP, deg * kDeg, 40, 24, 3);
    const WedgeAnswer w = wedge_answer(deg * kDeg, eps);
    for (const auto normal : {SurfaceNormal::sph, SurfaceNormal::sphere}) {
      // Beam 50 um off the apex line: its rays meet the walls >= 26 um (5 p) from the apex.
      const auto t = trace(groove, beam, fresnel_options(normal), {50e-6, 60e-6});
      const double got = t.r.absorbed_W / t.r.incident_W;
      std::printf("V-groove %3.0f deg, %s normal: A = %.6f (wedge %.6f, flat %.4f), hits/ray %.4f (wedge %d), max %zu\n",
                  deg, normal == SurfaceNormal::sph ? "sph   " : "sphere", got, w.absorptivity, beam.absorptivity,
                  static_cast<double>(t.r.hits) / t.r.rays, w.bounces, t.r.max_hits_of_a_ray);
      EXPECT_LT(ledger_error(t.r), 1e-12);
      if (normal == SurfaceNormal::sph) {
        // Away from the apex and rims the colour gradient is the wall's normal: every ray makes
        // the wedge's bounces at the wedge's angles.
        EXPECT_NEAR(got, w.absorptivity, 1e-12);
        EXPECT_EQ(t.r.hits, w.bounces * t.r.rays);
        EXPECT_EQ(t.r.max_hits_of_a_ray, static_cast<std::size_t>(w.bounces));
      }
    }
  }
}

namespace {
// Gouffe (1945) for an isothermal diffuse cavity: aperture s, internal surface S (aperture
// included), S0 the surface of the sphere whose diameter is the cavity's depth.
double gouffe(double a_wall, double s, double S, double S0) {
  return a_wall * (1.0 + (1.0 - a_wall) * (s / S - s / S0)) / (a_wall * (1.0 - s / S) + s / S);
}
}  // namespace

TEST(Fresnel, CavitiesTrapLightAsSpecularReflectionPredicts) {
  const Beam beam{100.0, 8e-6, 0.35};
  const double eps = fresnel_epsilon_for_normal_absorptivity(beam.absorptivity);
  const double R = 20 * kP, c = 30 * kP;   // aperture radius; the 60-cell plate's axis
  // Cones (keyhole-like): rays parallel to the axis stay in their meridional plane, so each is
  // the V-groove of the cone's full opening angle. The beam, 50 um off the axis, keeps off the
  // unresolved tip.
  double previous_cone = beam.absorptivity;
  for (const double deg : {60.0, 45.0}) {
    const double H = R / std::tan(0.5 * deg * kDeg);
    const lpbf::test::CavityPlate cone(kP, 60, static_cast<int>(H / kP) + 4, R, H, true);
    const WedgeAnswer w = wedge_answer(deg * kDeg, eps);
    const auto t = trace(cone, beam, fresnel_options(SurfaceNormal::sph), {c + 50e-6, c});
    const double got = t.r.absorbed_W / t.r.incident_W;
    const double s = std::numbers::pi * R * R, S = s + s / std::sin(0.5 * deg * kDeg), S0 = std::numbers::pi * H * H;
    std::printf("cone %2.0f deg (H/R = %.2f): A = %.4f, specular wedge %.4f, Gouffe(0.35) %.4f, hits/ray %.3f (wedge %d)\n",
                deg, H / R, got, w.absorptivity, gouffe(beam.absorptivity, s, S, S0),
                static_cast<double>(t.r.hits) / t.r.rays, w.bounces);
    EXPECT_LT(ledger_error(t.r), 1e-12);
    // The lattice cone is a staircase whose colour-gradient normal scatters part of the light
    // off the meridional plane: between the diffuse-wall (Gouffe) and ideal specular limits.
    EXPECT_GT(got, gouffe(beam.absorptivity, s, S, S0));
    EXPECT_LT(got, w.absorptivity);
    EXPECT_GT(got, previous_cone);   // deeper (narrower) traps more
    previous_cone = got;
  }
  // A cylinder with a flat bottom returns axial rays after one hit (specular); its rough-walled
  // (sphere-normal) version scatters them like a diffuse wall does.
  for (const auto normal : {SurfaceNormal::sph, SurfaceNormal::sphere}) {
    const lpbf::test::Plate flat(kP, 60, 60, 4);
    const double a_flat = trace(flat, beam, fresnel_options(normal), {c + 50e-6, c}).r.absorbed_W / beam.power_W;
    double previous = a_flat;
    for (const int depth_cells : {20, 40, 80}) {
      const double H = depth_cells * kP;
      const lpbf::test::CavityPlate cav(kP, 60, depth_cells + 4, R, H, false);
      const auto t = trace(cav, beam, fresnel_options(normal), {c + 50e-6, c});
      const double got = t.r.absorbed_W / t.r.incident_W;
      const double s = std::numbers::pi * R * R, S = 2 * s + 2 * std::numbers::pi * R * H, S0 = std::numbers::pi * H * H;
      std::printf("cylinder H/R = %2.0f, %s normal: A = %.4f, flat %.4f, Gouffe(flat) %.4f, hits/ray %.2f, residual %.2e\n",
                  H / R, normal == SurfaceNormal::sph ? "sph   " : "sphere", got, a_flat, gouffe(a_flat, s, S, S0),
                  static_cast<double>(t.r.hits) / t.r.rays, t.r.residual_W / t.r.incident_W);
      EXPECT_LT(ledger_error(t.r), 1e-12);
      if (normal == SurfaceNormal::sph) {
        EXPECT_NEAR(got, beam.absorptivity, 1e-12);   // axial rays never meet the walls
      } else {
        EXPECT_GT(got, previous);   // rough walls: rises with depth, like Gouffe's cavity
        previous = got;
      }
    }
  }
}

// (Particle order is not part of the contract here: the colour gradient sums neighbours in index
// order, and a round-off change of a normal can move a grazing reflection onto another particle.)
TEST(Fresnel, DepositDoesNotDependOnTheThreadCount) {
  lpbf::test::Plate plate(kP, 60, 60, 3);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.3 * kP, 0.3 * kP);
  for (auto& z : plate.z) z += u(rng);   // a rough plate: many reflections, real choices
  const Beam beam{100.0, 25e-6, 0.35};
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = trace(plate, beam, fresnel_options(SurfaceNormal::sph, 30.0), {150e-6, 150e-6});
  omp_set_num_threads(std::max(2, threads));
  const auto many = trace(plate, beam, fresnel_options(SurfaceNormal::sph, 30.0), {150e-6, 150e-6});
  omp_set_num_threads(threads);
  EXPECT_GT(one.r.hits, one.r.rays);
  EXPECT_EQ(one.r.absorbed_W, many.r.absorbed_W);
  EXPECT_EQ(one.r.reflected_out_W, many.r.reflected_out_W);
  for (std::size_t a = 0; a < plate.n(); ++a) EXPECT_EQ(one.q[a], many.q[a]) << a;
}

TEST(Fresnel, BadOptionsAreRejected) {
  const Beam beam{100.0, 25e-6, 0.35};
  auto o = fresnel_options(SurfaceNormal::sph);
  o.residual_fraction = 0.0;
  EXPECT_THROW(RayTracer(beam, o), lpbf::Error);
  o = fresnel_options(SurfaceNormal::sph, 90.0);
  EXPECT_THROW(RayTracer(beam, o), lpbf::Error);
  o = fresnel_options(SurfaceNormal::sph);
  o.max_hits = 0;
  EXPECT_THROW(RayTracer(beam, o), lpbf::Error);
  EXPECT_THROW(RayTracer(Beam{100.0, 25e-6, 0.9}, fresnel_options(SurfaceNormal::sph)), lpbf::Error);
}

// The sph normal is computed when a ray first hits a particle, from neighbours found through
// the tracer's own centre grid: on a rough plate it must be the colour gradient of the
// definition, -sum_b grad W_ab over every other particle within the support (summed here over
// all pairs, no grid).
TEST(Fresnel, SphNormalIsTheColourGradientOverAllParticles) {
  lpbf::test::Plate plate(kP, 16, 14, 5);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.3 * kP, 0.3 * kP);
  for (std::size_t a = 0; a < plate.n(); ++a) {
    plate.x[a] += u(rng);
    plate.y[a] += u(rng);
    plate.z[a] += u(rng);
  }
  RayTracer rt(Beam{100.0, 25e-6, 0.35}, fresnel_options(SurfaceNormal::sph));
  rt.index(plate.x.data(), plate.y.data(), plate.z.data(), plate.n());
  const double h = 1.3 * kP, support = lpbf::sph::kKernelSupport * h;
  std::size_t surface = 0;
  for (std::size_t a = 0; a < plate.n(); ++a) {
    double g[3] = {0.0, 0.0, 0.0}, gabs = 0.0;
    for (std::size_t b = 0; b < plate.n(); ++b) {
      const double d[3] = {plate.x[a] - plate.x[b], plate.y[a] - plate.y[b], plate.z[a] - plate.z[b]};
      const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (b == a || r >= support) continue;
      const double f = -lpbf::sph::WendlandC2::dWdr(r, h) / r;
      for (int k = 0; k < 3; ++k) g[k] += f * d[k];
      gabs += f * r;
    }
    const double len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    if (len < 1e-2 * gabs) continue;   // interior: no normal (the tracer's cut is 1e-3)
    ++surface;
    const double expect[3] = {g[0] / len, g[1] / len, g[2] / len};
    const double entry[3] = {plate.x[a], plate.y[a], plate.z[a] + kP};
    const double dir[3] = {-expect[0], -expect[1], -expect[2]};
    double n[3];
    rt.surface_normal(a, entry, dir, n);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(n[k], expect[k], 1e-12) << a;
  }
  EXPECT_GT(surface, 2u * 16u * 14u);   // top and bottom layers at least
}

// Particles that move are indexed again: the normals of the new positions are used, not those
// the particles had at their earlier hits.
TEST(Fresnel, ReindexedPlateAbsorbsAtItsNewTilt) {
  const lpbf::test::Plate flat(kP, 100, 40, 3);
  const Beam beam{100.0, 10e-6, 0.35};
  const double eps = fresnel_epsilon_for_normal_absorptivity(beam.absorptivity);
  const Point2 centre{0.25e-3, 0.1e-3};
  lpbf::test::Body tilted;   // the plate turned by 30 degrees about the y axis through the beam centre
  const double c = std::cos(30 * kDeg), s = std::sin(30 * kDeg);
  for (std::size_t a = 0; a < flat.n(); ++a) {
    const double dx = flat.x[a] - centre.x;
    tilted.add(centre.x + c * dx - s * flat.z[a], flat.y[a], s * dx + c * flat.z[a]);
  }
  RayTracer rt(beam, fresnel_options(SurfaceNormal::sph));
  std::vector<double> q(flat.n(), 0.0);
  const lpbf::test::Body* bodies[] = {&flat, &tilted, &flat};
  for (const auto* body : bodies) {
    rt.index(body->x.data(), body->y.data(), body->z.data(), body->n());
    const auto r = rt.deposit(centre, q.data());
    const double expect = fresnel_absorptivity(body == &tilted ? c : 1.0, eps);
    EXPECT_NEAR(r.absorbed_W / r.incident_W, expect, 1e-12);
    EXPECT_EQ(r.hits, r.rays);
    EXPECT_LT(ledger_error(r), 1e-12);
  }
}
