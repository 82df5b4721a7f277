// Wetting (surface_tension.contact_angle_deg) against the geometry of a sessile droplet: with no
// gravity a droplet on a flat plate relaxes to a spherical cap whose contact angle is the
// static angle the wall condition imposes (Young), theta = 2 atan(h / a) from the cap's height h
// and base radius a.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "solver/run/simulation.hpp"
#include "tests/solver/sph/melt_flow/capillary_rig.hpp"

using namespace lpbf;
using lpbf::test::CapillaryRig;

namespace {

// Solves the 4x4 system A u = r by Gaussian elimination with partial pivoting.
std::array<double, 4> solve4(std::array<std::array<double, 4>, 4> A, std::array<double, 4> r) {
  for (int i = 0; i < 4; ++i) {
    int piv = i;
    for (int k = i + 1; k < 4; ++k)
      if (std::abs(A[k][i]) > std::abs(A[piv][i])) piv = k;
    std::swap(A[i], A[piv]);
    std::swap(r[i], r[piv]);
    for (int k = i + 1; k < 4; ++k) {
      const double m = A[k][i] / A[i][i];
      for (int j = i; j < 4; ++j) A[k][j] -= m * A[i][j];
      r[k] -= m * r[i];
    }
  }
  std::array<double, 4> u{};
  for (int i = 3; i >= 0; --i) {
    double s = r[i];
    for (int j = i + 1; j < 4; ++j) s -= A[i][j] * u[j];
    u[i] = s / A[i][i];
  }
  return u;
}

struct Cap {
  double theta_deg;         // from the sphere fitted to the free surface: cos theta = -z_c / R
  double theta_foot_deg;    // 2 atan(h / a) with a from the footprint's outermost first-layer row
  double R_m, volume_ratio; // fitted radius; cap volume of the fit / particle volume
  double theta_hV_deg;      // 2 atan(h / a), h the apex row's height + p/2, a from the cap volume pi h (3a^2 + h^2) / 6 = V
};

// The sphere through the free-surface rows beyond the wall's reach (f_a = 1, no correction):
// algebraic least squares |r|^2 = 2 c.r + d. Surface rows lie half a spacing inside the surface
// (c = 1/2 lies p/2 beyond the outer row on the lattice), so R = R_rows + p/2. The plate's face
// is z = 0.
Cap fit_cap(const CapillaryRig& cr) {
  const auto& b = cr.rig.b;
  const double p = cr.rig.p_m;
  std::array<std::array<double, 4>, 4> A{};
  std::array<double, 4> r{};
  for (std::size_t a = 0; a < b.n_fluid; ++a) {
    if (cr.rows.nx[a] == 0.0 && cr.rows.ny[a] == 0.0 && cr.rows.nz[a] == 0.0) continue;
    if (cr.rows.wall_blend[a] < 1.0) continue;
    const double v[4] = {2.0 * b.x[a], 2.0 * b.y[a], 2.0 * b.z[a], 1.0};
    const double s = b.x[a] * b.x[a] + b.y[a] * b.y[a] + b.z[a] * b.z[a];
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) A[i][j] += v[i] * v[j];
      r[i] += v[i] * s;
    }
  }
  const auto u = solve4(A, r);
  const double R = std::sqrt(u[3] + u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) + 0.5 * p;
  const double zc = u[2], h = R + zc;
  double a_foot = 0.0, V = 0.0, z_top = 0.0;
  for (std::size_t a = 0; a < b.n_fluid; ++a) {
    V += b.mass[a] / b.rho[a];
    z_top = std::max(z_top, b.z[a] + 0.5 * p);
    if (b.z[a] < p) a_foot = std::max(a_foot, std::hypot(b.x[a] - u[0], b.y[a] - u[1]) + 0.5 * p);
  }
  const double V_cap = std::numbers::pi * h * h * (3.0 * R - h) / 3.0;
  const double a_hV = std::sqrt(std::max((6.0 * V / (std::numbers::pi * z_top) - z_top * z_top) / 3.0, 0.0));
  return {std::acos(std::clamp(-zc / R, -1.0, 1.0)) * 180.0 / std::numbers::pi,
          2.0 * std::atan(h / a_foot) * 180.0 / std::numbers::pi, R, V_cap / V,
          2.0 * std::atan(z_top / a_hV) * 180.0 / std::numbers::pi};
}

// A packed hemisphere of radius R_cells p (the upper half of add_packed_sphere, its lowest rows
// half a spacing above the face: a 90 deg start, so that the droplet spreads to angles below it
// and retracts to those above) on a plate of three lattice layers, sigma = 1 N/m, rho = 1000,
// mu = 0.5 Pa s (Ohnesorge mu / sqrt(rho sigma R) = 0.6: the shape settles in a few capillary
// times sqrt(rho R^3 / sigma) = 0.7 ms), c_0 = 20 m/s, no gravity, to t_end; the cap's angle is
// the mean of the fits every 100 sub-steps over the second half. `stabilised`: with the interface
// stabilisation (CapillaryRig::stabilise).
struct Sessile {
  Cap cap;                  // at the end
  double theta_mean_deg, theta_hV_mean_deg;
  double v_max_over_sigma_per_mu;
  bool finite;
};
Sessile run_sessile(double theta_deg, int R_cells, double t_end_s, bool stabilised = false) {
  const double p = 1e-4, rho = 1000.0, sigma = 1.0, mu = 0.5;
  CapillaryRig cr(p, rho, 20.0, sigma, 0.0);
  if (stabilised) cr.stabilise();
  cr.law.contact_angle_deg = theta_deg;
  lpbf::test::add_packed_sphere(cr.rig, R_cells);
  auto& fluid = cr.rig.fluid;
  std::erase_if(fluid, [](const auto& q) { return q.z < 0.0; });
  for (auto& q : fluid) q.z += 0.5 * p;
  const int half = 2 * R_cells + 4;   // beyond the 60 deg cap's base radius (1.28 R) plus the support
  cr.rig.add_wall({-half, -half, -3}, {half, half, 0});
  cr.rig.finalise(mu);
  cr.evaluate();
  double t = 0.0, sum = 0.0, sum_hV = 0.0;
  std::size_t steps = 0, n = 0;
  while (t < t_end_s) {
    const double dt = cr.dt();
    cr.step(dt);
    t += dt;
    if (++steps % 100 != 0 || t < 0.5 * t_end_s) continue;
    const Cap c = fit_cap(cr);
    sum += c.theta_deg;
    sum_hV += c.theta_hV_deg;
    ++n;
  }
  bool finite = true;
  const auto& b = cr.rig.b;
  for (std::size_t a = 0; a < b.n_fluid; ++a)
    finite = finite && std::isfinite(b.x[a] + b.y[a] + b.z[a] + b.vx[a] + b.vy[a] + b.vz[a] + b.rho[a]);
  const Sessile s{fit_cap(cr), sum / double(n), sum_hV / double(n), cr.rig.max_speed() * mu / sigma, finite};
  std::printf("sessile droplet%s, theta = %g deg, %zu sub-steps to t = %.3g s: mean over the second half: fit %.2f deg, "
              "height-volume %.2f deg; at the end: fit %.2f deg, footprint %.2f deg, R = %.3g p, V_cap/V = %.3f, "
              "v_max = %.3g sigma/mu\n",
              stabilised ? " (stabilised)" : "", theta_deg, steps, t, s.theta_mean_deg, s.theta_hV_mean_deg, s.cap.theta_deg, s.cap.theta_foot_deg,
              s.cap.R_m / p, s.cap.volume_ratio, s.v_max_over_sigma_per_mu);
  return s;
}

}  // namespace

TEST(SurfaceTensionWetting, SessileDropletSettlesAtTheContactAngle) {
#if defined(__SANITIZE_ADDRESS__)
  // 25 s of CPU in Release, ~10x that in the sanitizer build; its code path (the wall-adhesion
  // normal) is sanitizer-checked by SurfaceTensionScene.HotTrackWithAContactAngle..., which runs there.
  GTEST_SKIP() << "the sessile droplet runs in the Release suite";
#endif
  // Hemispheres of R = 8 p (1 000 particles) from 90 deg to 60 and to 120 deg. The condition
  // acts on the first layer, half a spacing above the face, where the cap's own angle differs
  // from its contact angle by ~ (p/2) / (R_cap sin theta) = 3-5 deg at these sizes: tolerance 5 deg.
  for (double theta : {60.0, 120.0}) {
    const Sessile s = run_sessile(theta, 8, 6e-3);
    ASSERT_TRUE(s.finite);
    EXPECT_NEAR(s.theta_mean_deg, theta, 5.0);
    EXPECT_NEAR(s.cap.volume_ratio, 1.0, 0.1);   // the fitted cap holds the droplet: it is one
  }
}

// The same droplets with the interface stabilisation on: 64.7 deg and 122.5 deg (63.0 and 119.4
// without). With the curvature's isotropic form (whose error on a deforming surface the balanced
// force passed on as pressure) and the row's own level's curvature for the capillary pressure it
// was 65.4 deg, and at 120 deg the droplet left the plate.
TEST(SurfaceTensionWetting, StabilisedSessileDropletSettlesAtTheContactAngle) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "the sessile droplet runs in the Release suite (as above)";
#endif
  for (double theta : {60.0, 120.0}) {
    const Sessile s = run_sessile(theta, 8, 6e-3, true);
    ASSERT_TRUE(s.finite);
    EXPECT_NEAR(s.theta_mean_deg, theta, 5.0);
    EXPECT_NEAR(s.cap.volume_ratio, 1.0, 0.1);
  }
}

TEST(SurfaceTensionWetting, AContactAngleOutsideZeroToOneEightyIsAClearError) {
  for (const char* bad : {"200", "-5"}) {
    try {
      io::load_scene_string(std::string("[surface_tension]\ncontact_angle_deg = ") + bad + "\n", "wet.toml", {});
      FAIL() << "contact_angle_deg = " << bad << " was accepted";
    } catch (const lpbf::Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("wet.toml"), std::string::npos) << m;
      EXPECT_NE(m.find("surface_tension.contact_angle_deg"), std::string::npos) << m;
      EXPECT_NE(m.find("expected >= 0"), std::string::npos) << m;
    }
  }
  const auto scene = io::load_scene_string("", "wet.toml", {});
  EXPECT_TRUE(scene.at("surface_tension").at("contact_angle_deg").is_null());   // unset: neutral wetting
  EXPECT_FALSE(sph::SurfaceTensionLaw::from_scene(scene).contact_angle_deg.has_value());
  EXPECT_EQ(*sph::SurfaceTensionLaw::from_scene(io::load_scene_string("", "wet.toml", {"surface_tension.contact_angle_deg=75"}))
                 .contact_angle_deg,
            75.0);
}
