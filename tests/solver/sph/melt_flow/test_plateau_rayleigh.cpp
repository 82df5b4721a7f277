// Plateau-Rayleigh: a liquid column under surface tension (surface_tension.hpp) grows where
// kR < 1 at the rate of the column's linear dispersion relation. Inviscid (Rayleigh 1878, "On
// the instability of jets"):
//   omega^2 = sigma / (rho R^3) x (1 - x^2) I1(x) / I0(x),  x = kR,
// growth (omega^2 > 0) below x = 1, an oscillation (omega^2 < 0) above it; the tests run where
// viscosity matters and compare with the viscous relation (Rayleigh 1892, Chandrasekhar 1961,
// Hydrodynamic and Hydromagnetic Stability, ch. XII), viscous_omega below.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <utility>
#include <vector>

#include "tests/solver/sph/melt_flow/capillary_rig.hpp"

using namespace lpbf;
using lpbf::test::CapillaryRig;

namespace {

// Rayleigh's omega^2 in units of sigma / (rho R^3).
double rayleigh_omega2(double kR) {
  return kR * (1.0 - kR * kR) * std::cyl_bessel_i(1.0, kR) / std::cyl_bessel_i(0.0, kR);
}

// Modified Bessel I_n(z), n = 0, 1, of a complex argument by its power series (|z| < 10 here).
std::complex<double> bessel_i(int n, std::complex<double> z) {
  std::complex<double> term = n == 0 ? 1.0 : 0.5 * z, sum = term;
  const std::complex<double> q = 0.25 * z * z;
  for (int m = 1; m < 80; ++m) {
    term *= q / double(m * (m + n));
    sum += term;
    if (std::abs(term) < 1e-17 * std::abs(sum)) break;
  }
  return sum;
}

// The viscous column's dispersion relation (Rayleigh 1892, Chandrasekhar 1961 ch. XII; from the
// linearised Navier-Stokes equations with the potential part I0(kr) and the vortical part
// r I1(lr), l^2 = k^2 + omega / nu, and zero shear stress at the surface):
//   w^2 + 2 Oh x^2 w [I1'(x)/I0(x) - 2xy/(x^2+y^2) I1(x)/I0(x) I1'(y)/I1(y)]
//       = x (1 - x^2) I1(x)/I0(x) (y^2 - x^2)/(y^2 + x^2),   y^2 = x^2 + w / Oh,
// w = omega sqrt(rho R^3 / sigma), Oh = mu / sqrt(rho sigma R). The root w from Rayleigh's
// (Oh -> 0) by the secant method: real for x < 1 (growth), complex for x > 1 (a damped
// oscillation at frequency Im w).
std::complex<double> viscous_omega(double x, double Oh) {
  const auto f = [&](std::complex<double> w) {
    const std::complex<double> y = std::sqrt(x * x + w / Oh);
    const std::complex<double> I0x = bessel_i(0, x), I1x = bessel_i(1, x), I1y = bessel_i(1, y);
    const std::complex<double> dI1x = I0x - I1x / x, dI1y = bessel_i(0, y) - I1y / y;
    const std::complex<double> s = x * x + y * y;
    return w * w + 2.0 * Oh * x * x * w * (dI1x / I0x - 2.0 * x * y / s * (I1x / I0x) * (dI1y / I1y)) -
           x * (1.0 - x * x) * (I1x / I0x) * (y * y - x * x) / s;
  };
  const double w2 = rayleigh_omega2(x);
  std::complex<double> w0 = w2 > 0.0 ? std::complex<double>(std::sqrt(w2), 0.0) : std::complex<double>(0.0, std::sqrt(-w2));
  std::complex<double> w1 = 0.95 * w0, f0 = f(w0), f1 = f(w1);
  for (int it = 0; it < 100 && std::abs(f1) > 1e-14; ++it) {
    const std::complex<double> w = w1 - f1 * (w1 - w0) / (f1 - f0);
    w0 = w1, f0 = f1, w1 = w, f1 = f(w1);
  }
  return w1;
}

struct ColumnRun {
  double kR = 0.0;
  double omega_rayleigh = 0.0;        // inviscid: sqrt(|omega^2|) [1/s]
  double omega_viscous = 0.0;         // viscous: growth rate (kR < 1) or frequency (kR > 1) [1/s]
  double omega_sph = 0.0;             // growth rate fitted (unstable) or pi / half period (stable) [1/s]
  double a0_over_R = 0.0, a_max_over_R = 0.0, a_end_over_R = 0.0;
  double volume_change_rel = 0.0;     // max |sum m/rho - V0| / V0
  double mass_change_rel = 0.0;
  std::size_t sub_steps = 0;
  bool finite = true;
  // The start state's surface-row curvature fitted as kappa = A + B cos(kx): B / (A eps), against
  // the surface's own -(1 - (kR)^2) (kappa = (1/R)(1 - eps (1 - (kR)^2) cos kx) to first order).
  double kappa_mode_rel = 0.0, kappa_mode_rel_exact = 0.0;
};

// A column of radius R = 6 p along x, periodic over one wavelength lambda = n_x p, started in the
// linear mode of amplitude eps R: displaced by the incompressible field xi = grad psi,
// psi ~ I0(k r) cos(k x) (xi_r(R) = eps R cos kx), and for kR < 1 moving at omega xi (the growing
// mode, so that the amplitude grows as exp(omega t) from the start); above kR = 1 at rest. Run
// to t_end_omega / omega (unstable: or until |a| = a_stop R).
// sigma = 1 N/m, rho = 1000 kg/m^3, mu = 0.05 Pa s: Ohnesorge mu / sqrt(rho sigma R) = 0.065.
// At the Ohnesorge numbers of a liquid metal (0.003 here) the column at rest is not stable in
// this model: without an interface stabilisation the surface rows' noise (v_max 0.2 m/s) grows
// it even above the cutoff. At 0.065 viscosity slows the growth by 7-12 % (kR = 0.45-0.7), so the
// reference is the viscous relation, not Rayleigh's inviscid one.
// c_0 = 10 m/s: the Laplace pressure sigma / R compresses the column by sigma / (R rho c_0^2)
// = 1.7 %, the mode's speeds stay below 0.1 m/s and the acoustic time R / c_0 is 1/20 of 1 / omega.
// `stabilised`: with the interface stabilisation (CapillaryRig::stabilise).
ColumnRun run_column(int n_x, double eps, double t_end_omega, double a_stop = 0.25, bool stabilised = false) {
  const int R_cells = 6;
  const double p = 1e-4, rho = 1000.0, sigma = 1.0, mu = 0.05, c0 = 10.0;
  CapillaryRig cr(p, rho, c0, sigma, 0.0);
  if (stabilised) cr.stabilise();
  lpbf::test::add_packed_cylinder(cr.rig, R_cells, n_x);
  const double R = std::sqrt(double(cr.rig.fluid.size()) / (n_x * std::numbers::pi)) * p;
  const double lambda = n_x * p, k = 2.0 * std::numbers::pi / lambda;
  ColumnRun out;
  out.kR = k * R;
  const double tau = std::sqrt(rho * R * R * R / sigma), Oh = mu / std::sqrt(rho * sigma * R);
  const std::complex<double> w = viscous_omega(out.kR, Oh);
  const bool unstable = out.kR < 1.0;
  out.omega_rayleigh = std::sqrt(std::abs(rayleigh_omega2(out.kR))) / tau;
  out.omega_viscous = (unstable ? w.real() : w.imag()) / tau;
  const double B = eps * R / (k * std::cyl_bessel_i(1.0, k * R));   // psi = B I0(kr) cos(kx) / k
  const auto xi = [&](double x, double y, double z, double& dx, double& dy, double& dz) {
    const double r = std::hypot(y, z), xr = k * x;
    const double xi_r = B * k * std::cyl_bessel_i(1.0, k * r) * std::cos(xr);
    dx = -B * k * std::cyl_bessel_i(0.0, k * r) * std::sin(xr);
    dy = r > 0.0 ? xi_r * y / r : 0.0;
    dz = r > 0.0 ? xi_r * z / r : 0.0;
  };
  for (auto& q : cr.rig.fluid) {
    double dx, dy, dz;
    xi(q.x, q.y, q.z, dx, dy, dz);
    q.x += dx, q.y += dy, q.z += dz;
  }
  cr.rig.finalise(mu, {n_x, 0});
  auto& b = cr.rig.b;
  const double rho_laplace = sph::tait_density(sigma / R, rho, cr.rig.c.B_Pa());
  const double growth = unstable ? out.omega_viscous : 0.0;
  for (std::size_t a = 0; a < b.n_fluid; ++a) {
    b.rho[a] = rho_laplace;
    double dx, dy, dz;
    xi(b.x[a], b.y[a], b.z[a], dx, dy, dz);
    b.vx[a] = growth * dx, b.vy[a] = growth * dy, b.vz[a] = growth * dz;
  }
  // The mode's amplitude from the liquid's shape: for an incompressible column with surface
  // R + a cos(kx), sum_a V_a r_a^2 cos(k x_a) = integral of r^2 cos(kx) over the liquid
  // = pi R^3 a lambda (+ O(a^3)), which depends on the surface only; r from the column's axis.
  const auto volume = [&] {
    double V = 0.0;
    for (std::size_t a = 0; a < b.n_fluid; ++a) V += b.mass[a] / b.rho[a];
    return V;
  };
  const auto mass = [&] {
    double m = 0.0;
    for (std::size_t a = 0; a < b.n_fluid; ++a) m += b.mass[a];
    return m;
  };
  const auto amplitude = [&] {
    double cy = 0.0, cz = 0.0;
    for (std::size_t a = 0; a < b.n_fluid; ++a) cy += b.y[a], cz += b.z[a];
    cy /= b.n_fluid, cz /= b.n_fluid;
    std::complex<double> M = 0.0;
    for (std::size_t a = 0; a < b.n_fluid; ++a) {
      const double r2 = (b.y[a] - cy) * (b.y[a] - cy) + (b.z[a] - cz) * (b.z[a] - cz);
      M += b.mass[a] / b.rho[a] * r2 * std::polar(1.0, k * b.x[a]);
    }
    return M / (std::numbers::pi * R * R * R * lambda);
  };
  const double V0 = volume(), m0 = mass();
  const double omega_ref = out.omega_viscous;
  out.a0_over_R = std::abs(amplitude()) / R;
  cr.evaluate();
  {
    double S1 = 0, Sc = 0, Scc = 0, Sk = 0, Skc = 0;
    for (std::size_t a = 0; a < b.n_fluid; ++a) {
      if (cr.rows.nx[a] == 0.0 && cr.rows.ny[a] == 0.0 && cr.rows.nz[a] == 0.0) continue;
      const double c = std::cos(k * b.x[a]), kap = cr.rows.kappa_per_m[a];
      S1 += 1, Sc += c, Scc += c * c, Sk += kap, Skc += kap * c;
    }
    const double det = S1 * Scc - Sc * Sc, A = (Scc * Sk - Sc * Skc) / det, Bk = (S1 * Skc - Sc * Sk) / det;
    out.kappa_mode_rel = Bk / (A * eps);
    out.kappa_mode_rel_exact = -(1.0 - out.kR * out.kR);
  }
  std::vector<double> ts{0.0}, as{std::abs(amplitude())}, ac{amplitude().real()}, vs{0.0};
  double t = 0.0;
  while (t < t_end_omega / omega_ref) {
    const double dt = cr.dt();
    cr.step(dt);
    t += dt;
    ++out.sub_steps;
    const auto A = amplitude();
    ts.push_back(t);
    as.push_back(std::abs(A));
    ac.push_back(A.real());
    vs.push_back(cr.rig.max_speed());
    out.volume_change_rel = std::max(out.volume_change_rel, std::abs(volume() / V0 - 1.0));
    if (!std::isfinite(A.real()) || !std::isfinite(vs.back())) {
      out.finite = false;
      return out;
    }
    if (unstable && std::abs(A) > a_stop * R) break;
  }
  for (std::size_t a = 0; a < b.n_fluid; ++a)
    out.finite = out.finite && std::isfinite(b.x[a] + b.y[a] + b.z[a] + b.vx[a] + b.vy[a] + b.vz[a] + b.rho[a]);
  out.mass_change_rel = std::abs(mass() / m0 - 1.0);
  out.a_end_over_R = as.back() / R;
  for (double a : as) out.a_max_over_R = std::max(out.a_max_over_R, a / R);
  for (std::size_t i = 0; i < ts.size(); i += std::max<std::size_t>(1, ts.size() / 12))
    std::printf("  t omega = %.3f  a/R = %+.5f  v_max = %.3g m/s\n", ts[i] * omega_ref, ac[i] / R, vs[i]);
  if (unstable) {
    // Least-squares slope of ln |a| past t = 0.25 / omega (the start state does not carry the
    // mode's pressure field, which settles acoustically in a few R / c_0).
    double S = 0, St = 0, Sy = 0, Stt = 0, Sty = 0;
    for (std::size_t i = 0; i < ts.size(); ++i) {
      if (ts[i] * omega_ref < 0.25) continue;
      const double y = std::log(as[i]);
      S += 1, St += ts[i], Sy += y, Stt += ts[i] * ts[i], Sty += ts[i] * y;
    }
    out.omega_sph = (S * Sty - St * Sy) / (S * Stt - St * St);
  } else {
    // A (damped) standing oscillation: the half period between its first two zero crossings.
    std::vector<double> zeros;
    for (std::size_t i = 1; i < ts.size() && zeros.size() < 2; ++i)
      if ((ac[i - 1] > 0.0) != (ac[i] > 0.0)) zeros.push_back(ts[i] - (ts[i] - ts[i - 1]) * ac[i] / (ac[i] - ac[i - 1]));
    if (zeros.size() == 2) out.omega_sph = std::numbers::pi / (zeros[1] - zeros[0]);
  }
  std::printf("column kR = %.4f (lambda = %d p, R = %.3f p, %zu particles, eps = %.3g, Oh = %.3g): %zu sub-steps to t omega = "
              "%.3f%s; omega_sph = %.5g 1/s = %.4f x viscous (%.5g; inviscid Rayleigh %.5g); a/R %.4f -> %.4f (max %.4f), "
              "max |dV/V| = %.3g; start curvature mode B / (A eps) = %.4f (surface: %.4f)\n",
              out.kR, n_x, R / p, b.n_fluid, eps, Oh, out.sub_steps, t * omega_ref, stabilised ? " (stabilised)" : "", out.omega_sph,
              out.omega_sph / out.omega_viscous, out.omega_viscous, out.omega_rayleigh, out.a0_over_R, out.a_end_over_R,
              out.a_max_over_R, out.volume_change_rel, out.kappa_mode_rel, out.kappa_mode_rel_exact);
  return out;
}

void expect_conserved(const ColumnRun& r) {
  EXPECT_EQ(r.mass_change_rel, 0.0) << "kR = " << r.kR;
  EXPECT_LT(r.volume_change_rel, 0.01) << "kR = " << r.kR;   // the Tait density stays within 1 %
}

}  // namespace

TEST(PlateauRayleigh, ViscousDispersionRelationHasRayleighsWebersAndStokesLimits) {
  // The reference itself, against its three closed-form limits: Rayleigh's inviscid relation
  // (Oh -> 0), Weber's long-wave one w^2 + 3 Oh x^2 w = x^2 (1 - x^2) / 2 (x << 1), and the
  // Stokes limit w = (1 - x^2) / (6 Oh) of a very viscous long thread.
  for (double x : {0.45, 0.7}) EXPECT_NEAR(viscous_omega(x, 1e-7).real(), std::sqrt(rayleigh_omega2(x)), 1e-5);
  EXPECT_NEAR(viscous_omega(1.3, 1e-7).imag(), std::sqrt(-rayleigh_omega2(1.3)), 1e-5);
  for (double Oh : {0.065, 1.0, 30.0}) {
    const double x = 0.1, weber = -1.5 * Oh * x * x + std::sqrt(2.25 * Oh * Oh * x * x * x * x + 0.5 * x * x * (1 - x * x));
    EXPECT_NEAR(viscous_omega(x, Oh).real() / weber, 1.0, 2e-3) << Oh;
  }
  // Stokes, less its inertia correction w / (3 Oh x^2) = 0.6 %.
  EXPECT_NEAR(viscous_omega(0.1, 30.0).real() * 6.0 * 30.0 / (1.0 - 0.01), 1.0, 0.01);
}

// The linear regime from a = 0.02 R to t = 1 / omega (a ~ 0.05 R): a fit of ln a over
// [0.25, 1] / omega, with the interface stabilisation (surface_tension.balanced_force and
// particle_shifting): 0.909 x the viscous rate. Later the rate rises (the disabled test below).
TEST(PlateauRayleigh, StabilisedColumnAtKROf0p7GrowsAtTheViscousRate) {
#if defined(__SANITIZE_ADDRESS__)
  // ~10 s of CPU in Release, ~10x that in the sanitizer build, on code paths the droplet tests
  // already run there (the column is test-side geometry).
  GTEST_SKIP() << "the Plateau-Rayleigh column runs in the Release suite";
#endif
  const ColumnRun r = run_column(54, 0.02, 1.0, 0.25, true);
  ASSERT_TRUE(r.finite);
  EXPECT_NEAR(r.omega_sph / r.omega_viscous, 1.0, 0.15);
  EXPECT_GT(r.a_end_over_R, 2.0 * r.a0_over_R);
  expect_conserved(r);
}

// Not passing (run with --gtest_also_run_disabled_tests): with the CSF alone the same column
// grows at 0.646 x the viscous rate (0.786 x at kR = 0.45). The CSF's area weight V_a |grad c_a|
// / I_flat does not follow the top layer's area on the mode: fitted as A + B cos kx on the start
// state its B / (A eps) is -0.55 at kR = 0.45 where the area per top-layer row has -1.03 (the
// mode stretches the layer by eps around the column and squeezes it by 2.03 eps along the
// axis), so the force per unit area carries about +0.5 eps of spurious restoring mode. With the
// curvature's isotropic form (-0.3 eps on every mode) the two errors nearly cancelled (0.949 x).
TEST(PlateauRayleigh, DISABLED_ColumnAtKROf0p7GrowsAtTheViscousRate) {
  const ColumnRun r = run_column(54, 0.02, 1.0);
  ASSERT_TRUE(r.finite);
  EXPECT_NEAR(r.omega_sph / r.omega_viscous, 1.0, 0.15);
  EXPECT_GT(r.a_end_over_R, 2.0 * r.a0_over_R);
  expect_conserved(r);
}

namespace {
// The trend, with the kR = 0.45 column (9 500 particles; slow label: with kR = 0.7 again it is
// ~2.5 x the fast test's work).
void expect_growth_trend(bool stabilised) {
  const ColumnRun lo = run_column(84, 0.02, 1.0, 0.25, stabilised), hi = run_column(54, 0.02, 1.0, 0.25, stabilised);
  for (const ColumnRun* r : {&lo, &hi}) {
    ASSERT_TRUE(r->finite);
    EXPECT_NEAR(r->omega_sph / r->omega_viscous, 1.0, 0.15) << "kR = " << r->kR;
    expect_conserved(*r);
  }
  // Viscous relation at Oh = 0.065: 0.262 (kR = 0.45) vs 0.301 (kR = 0.70) sqrt(sigma / (rho R^3)).
  EXPECT_GT(hi.omega_sph, lo.omega_sph);
}
}  // namespace

TEST(SlowPlateauRayleigh, StabilisedColumnGrowsFasterAtKROf0p7ThanAt0p45BothAtTheViscousRate) { expect_growth_trend(true); }

// Not passing: with the CSF alone 0.786 x and 0.646 x, and slower at kR = 0.70 than at 0.45
// (the fast disabled test above says why).
TEST(SlowPlateauRayleigh, DISABLED_ColumnGrowsFasterAtKROf0p7ThanAt0p45BothAtTheViscousRate) { expect_growth_trend(false); }

// Disabled (run with --gtest_also_run_disabled_tests): the CSF alone, fitted from a = 0.01 R to
// 0.15 R, grows at 0.720 x the viscous rate (the fast disabled test above says why; 1.14 x with
// the curvature's isotropic form, which rose from ~0.95 to ~1.5 x past t ~ 1.5 ms as the surface
// rows disordered: v_max 0.03 -> 0.2 m/s, rows passing the surface test 1890 -> 2200).
TEST(PlateauRayleigh, DISABLED_ColumnGrowsAtTheViscousRateThroughTheWholeLinearRegime) {
  const ColumnRun r = run_column(54, 0.01, 4.0, 0.15);
  ASSERT_TRUE(r.finite);
  EXPECT_NEAR(r.omega_sph / r.omega_viscous, 1.0, 0.15);
  expect_conserved(r);
}

// Not passing yet: at kR = 1.3 the CSF alone's column swings back (first zero crossing near
// t omega = 1.1, against 1.78 for the viscous relation's damped oscillation) and on to
// -2.15 a_0 at t omega = 3.3 before it turns: above the cutoff the model's column is not held
// at the linear rate (with the curvature's isotropic form it grew to 3.2 a_0 by t omega = 5).
TEST(PlateauRayleigh, DISABLED_ColumnAboveTheCutoffOscillatesAndDoesNotGrow) {
  const ColumnRun r = run_column(29, 0.04, 1.7 * std::numbers::pi);
  ASSERT_TRUE(r.finite);
  EXPECT_LT(r.a_max_over_R, 1.05 * r.a0_over_R);
  EXPECT_NEAR(r.omega_sph / r.omega_viscous, 1.0, 0.15);
  expect_conserved(r);
}

// The surface rows' curvature on the column started in the linear mode, fitted as
// kappa = A + B cos(kx), against the surface's B / A = -eps (1 - (kR)^2): the response to the
// radius (-1) and to the axial curvature ((kR)^2) both. Measured B / (A eps) = -0.802 (exact
// -0.799) at kR = 0.45, -0.523 (-0.513) at 0.70, +0.636 (+0.689) at 1.30. With the isotropic
// form of the tangential divergence instead of the tangent plane's gradient correction -1.089,
// -0.817, +0.339: the mode stretches the top layer around the column and squeezes it along the
// axis, and the isotropic form reads that anisotropy as curvature.
TEST(PlateauRayleigh, ColumnModeCurvatureFollowsTheSurfaceShape) {
  for (const auto& [n_x, eps] : {std::pair{84, 0.02}, std::pair{54, 0.02}, std::pair{29, 0.04}}) {
    const ColumnRun r = run_column(n_x, eps, 0.0);
    EXPECT_NEAR(r.kappa_mode_rel, r.kappa_mode_rel_exact, 0.1 * std::abs(r.kappa_mode_rel_exact)) << "kR = " << r.kR;
  }
}
