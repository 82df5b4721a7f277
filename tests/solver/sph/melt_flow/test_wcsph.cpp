// WCSPH verification on lattice blocks (flow_rig.hpp): hydrostatic column at rest, Poiseuille
// flow between no-slip plates vs the analytic profile, momentum conservation of the pair forces,
// and the step bound: 10^4 sub-steps at 0.99x it stay finite, bounded and conservative.
#include <cmath>
#include <iostream>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "tests/solver/sph/melt_flow/flow_rig.hpp"

using lpbf::test::FlowRig;

namespace {
constexpr double kP = 5e-6;
constexpr double kRho0 = 4000.0;
}  // namespace

TEST(Wcsph, HydrostaticColumnStaysAtRestWithTheHydrostaticPressure) {
  // 16 layers of melt on 3 wall layers, periodic 9 x 9 cells, started at the hydrostatic density,
  // gravity scaled so the bottom pressure is 7 % of B (a 1 % density change): far above round-off.
  // The start is the continuum equilibrium, not exactly the discrete one, so the column rings in
  // its slowest acoustic mode (period ~4.5 H / c_0, barely damped by a 3.3 mPa s melt); the
  // pressure is therefore judged time-averaged over the second half of 24 acoustic transits.
  const int nz = 16;
  const double c0 = 30.0, H = nz * kP;
  FlowRig rig(kP, kRho0, c0);
  const double B = rig.c.B_Pa();
  const double g = 0.07 * B / (kRho0 * H);
  rig.c.gravity[2] = -g;
  rig.add_fluid({0, 0, 0}, {9, 9, nz});
  rig.add_wall({0, 0, -3}, {9, 9, 0});
  rig.finalise(3.3e-3, {9, 9});
  const std::size_t nf = rig.b.n_fluid;
  for (std::size_t a = 0; a < nf; ++a) rig.b.rho[a] = lpbf::sph::tait_density(kRho0 * g * (H - rig.b.z[a]), kRho0, B);
  rig.evaluate();
  const double t_acoustic = H / c0, v_ref = std::sqrt(2.0 * g * H), p_bottom = kRho0 * g * H;
  std::vector<double> p_sum(nf, 0.0);
  double t = 0.0, t_avg = 0.0, v_max = 0.0;
  std::size_t steps = 0;
  while (t < 24.0 * t_acoustic) {
    const double dt = rig.stable_dt();
    rig.step(dt);
    t += dt;
    ++steps;
    v_max = std::max(v_max, rig.max_speed());
    if (t > 12.0 * t_acoustic) {
      for (std::size_t a = 0; a < nf; ++a) p_sum[a] += rig.b.p[a] * dt;
      t_avg += dt;
    }
  }
  double err_mean = 0.0, err_mid = 0.0, err_now = 0.0;
  for (std::size_t a = 0; a < nf; ++a) {
    const double exact = kRho0 * g * (H - rig.b.z[a]);
    const double e = std::abs(p_sum[a] / t_avg - exact) / p_bottom;
    err_mean = std::max(err_mean, e);
    if (std::abs(rig.b.z[a] - 0.5 * H) < kP) err_mid = std::max(err_mid, e);
    err_now = std::max(err_now, std::abs(rig.b.p[a] - exact) / p_bottom);
  }
  RecordProperty("steps", ::testing::PrintToString(steps));
  RecordProperty("max_speed_over_free_fall", ::testing::PrintToString(v_max / v_ref));
  RecordProperty("mean_pressure_error_over_bottom_pressure", ::testing::PrintToString(err_mean));
  RecordProperty("mid_column_mean_pressure_error", ::testing::PrintToString(err_mid));
  RecordProperty("final_pressure_error", ::testing::PrintToString(err_now));
  std::cout << "hydrostatic: steps " << steps << " v/v_ff " << v_max / v_ref << " mean p err " << err_mean << " mid "
            << err_mid << " now " << err_now << "\n";
  EXPECT_LT(v_max / v_ref, 0.005);   // spurious currents below 0.5 % of the free-fall speed
  EXPECT_LT(err_mean, 0.025);        // worst layer: the one next to the wall
  EXPECT_LT(err_mid, 0.01);
  EXPECT_LT(err_now, 0.04);          // the ringing on top of it
}

TEST(Wcsph, PoiseuilleFlowBetweenNoSlipPlatesMatchesTheParabola) {
  // Body force f along x between plates 20 p apart: u(z) = f z (H - z) / (2 nu), the plates'
  // surfaces half a spacing beyond their outer particles (z = 0 and z = H). mu = 1 Pa s makes the
  // viscous bound limit the step and the flow steady within ~1000 sub-steps.
  const int nz = 20;
  const double H = nz * kP, mu = 1.0, nu = mu / kRho0, u_max = 0.1;
  const double f = 8.0 * nu * u_max / (H * H);
  FlowRig rig(kP, kRho0, 30.0);
  rig.c.gravity[0] = f;
  rig.c.gravity[2] = 0.0;
  rig.add_fluid({0, 0, 0}, {10, 10, nz});
  rig.add_wall({0, 0, -3}, {10, 10, 0});
  rig.add_wall({0, 0, nz}, {10, 10, nz + 3});
  rig.finalise(mu, {10, 10});
  rig.evaluate();
  const double t_end = 0.6 * H * H / nu;   // slowest mode decayed to exp(-pi^2 0.6) = 0.3 %
  double t = 0.0;
  std::size_t steps = 0;
  while (t < t_end) {
    const double dt = rig.stable_dt();
    rig.step(dt);
    t += dt;
    ++steps;
  }
  double err = 0.0;
  for (std::size_t a = 0; a < rig.b.n_fluid; ++a) {
    const double z = rig.b.z[a];
    const double exact = f * z * (H - z) / (2.0 * nu);
    err = std::max(err, std::abs(rig.b.vx[a] - exact) / u_max);
  }
  RecordProperty("steps", ::testing::PrintToString(steps));
  RecordProperty("max_error_over_u_max", ::testing::PrintToString(err));
  std::cout << "poiseuille: steps " << steps << " err " << err << "\n";
  EXPECT_LT(err, 0.02);
}

TEST(Wcsph, DensityLimiterHoldsFluidRowsAtTheBandAndCountsEachSide) {
  // rho_0 (1 +- 0.3): a row driven past either edge is held there and counted (the low side apart:
  // expansion, not compression), a row inside the band advances freely, a wall row is never touched.
  lpbf::sph::FlowConstants c;
  c.rho0_kg_per_m3 = kRho0;
  c.density_band = 0.3;
  lpbf::sph::FlowBlock b;
  b.resize(4, 3);
  for (std::size_t a = 0; a < b.n; ++a) b.rho[a] = kRho0;
  b.drho = {2e9, -2e9, 1e6, 2e9};   // [kg/m^3/s], over 1 us: +2000, -2000, +1
  lpbf::sph::advance_density(c, b, 1e-6);
  EXPECT_DOUBLE_EQ(b.rho[0], 1.3 * kRho0);
  EXPECT_DOUBLE_EQ(b.rho[1], 0.7 * kRho0);
  EXPECT_DOUBLE_EQ(b.rho[2], kRho0 + 1.0);
  EXPECT_EQ(b.rho[3], kRho0);
  EXPECT_EQ(b.density_limited, 2u);
  EXPECT_EQ(b.density_limited_low, 1u);
  lpbf::sph::advance_density(c, b, 1e-6);   // still driven out: held, counted again
  EXPECT_EQ(b.density_limited, 4u);
  EXPECT_EQ(b.density_limited_low, 2u);
}

TEST(Wcsph, PairForcesConserveMomentumToRoundOff) {
  // A disordered melt block next to walls, with mixed viscosities (liquid and capped mushy),
  // random velocities, densities and wall velocities: sum m dv/dt without body forces = 0.
  FlowRig rig(kP, kRho0, 30.0);
  rig.add_fluid({0, 0, 0}, {8, 8, 8});
  rig.add_wall({-3, -3, -3}, {11, 11, 0});
  rig.finalise(3.3e-3);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  double mom_scale = 0.0;
  for (std::size_t a = 0; a < rig.b.n; ++a) {
    rig.b.x[a] += 0.2 * kP * U(rng);
    rig.b.y[a] += 0.2 * kP * U(rng);
    rig.b.z[a] += (a < rig.b.n_fluid ? 0.2 : 0.0) * kP * U(rng);
    rig.b.vx[a] = U(rng);
    rig.b.vy[a] = U(rng);
    rig.b.vz[a] = U(rng);
    if (a < rig.b.n_fluid) {
      rig.b.rho[a] = kRho0 * (1.0 + 0.01 * U(rng));
      rig.b.mu[a] = U(rng) > 0 ? 3.3e-3 : 10e-3;
      rig.b.ext_ax[a] = 1e3 * U(rng);
    } else {
      rig.b.vx[a] *= 0.1;
    }
  }
  rig.rebuild();
  rig.c.gravity[2] = -9.81;
  rig.evaluate(true);
  for (std::size_t a = 0; a < rig.b.n; ++a)
    mom_scale += rig.b.mass[a] * std::sqrt(rig.b.ax[a] * rig.b.ax[a] + rig.b.ay[a] * rig.b.ay[a] + rig.b.az[a] * rig.b.az[a]);
  double sum[3];
  lpbf::sph::pair_momentum_rate(rig.c, rig.b, sum);
  for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(sum[k]) / mom_scale, 1e-13) << k;
  RecordProperty("relative_residual_z", ::testing::PrintToString(std::abs(sum[2]) / mom_scale));
}

namespace {
struct Energy {
  double kinetic_J = 0.0, internal_J = 0.0;
  double total() const { return kinetic_J + internal_J; }
};
// Kinetic energy plus the Tait compression energy m int p / rho^2 drho.
Energy energy(const FlowRig& rig) {
  Energy e;
  const double rho0 = rig.c.rho0_kg_per_m3, B = rig.c.B_Pa();
  for (std::size_t a = 0; a < rig.b.n_fluid; ++a) {
    const double m = rig.b.mass[a], r = rig.b.rho[a] / rho0;
    e.kinetic_J += 0.5 * m * (rig.b.vx[a] * rig.b.vx[a] + rig.b.vy[a] * rig.b.vy[a] + rig.b.vz[a] * rig.b.vz[a]);
    // int_rho0^rho B ((s/rho0)^7 - 1) / s^2 ds = B/rho0 [ (r^6 - 1)/6 + 1/r - 1 ]
    e.internal_J += m * B / rho0 * ((std::pow(r, 6) - 1.0) / 6.0 + 1.0 / r - 1.0);
  }
  return e;
}
}  // namespace

namespace {
// A free cube of melt (no walls, no gravity) stirred at 1 m/s: every sub-step at 0.99 x the
// declared bound. Total energy (kinetic + compression) may only fall (viscosity, density
// diffusion); momentum is conserved to round-off; density stays within the WCSPH band.
void stirred_cube_at_the_bound(int sub_steps) {
  FlowRig rig(kP, kRho0, 30.0);
  rig.c.gravity[2] = 0.0;
  rig.add_fluid({0, 0, 0}, {8, 8, 8});
  rig.finalise(3.3e-3);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (std::size_t a = 0; a < rig.b.n; ++a) {
    rig.b.vx[a] = U(rng);
    rig.b.vy[a] = U(rng);
    rig.b.vz[a] = U(rng);
  }
  double P0[3] = {0, 0, 0}, Pscale = 0.0;
  for (std::size_t a = 0; a < rig.b.n; ++a) {
    P0[0] += rig.b.mass[a] * rig.b.vx[a];
    P0[1] += rig.b.mass[a] * rig.b.vy[a];
    P0[2] += rig.b.mass[a] * rig.b.vz[a];
    Pscale += rig.b.mass[a] * std::sqrt(rig.b.vx[a] * rig.b.vx[a] + rig.b.vy[a] * rig.b.vy[a] + rig.b.vz[a] * rig.b.vz[a]);
  }
  rig.evaluate();
  const double E0 = energy(rig).total();
  double E_max = E0, rho_dev = 0.0;
  bool finite = true;
  for (int n = 0; n < sub_steps && finite; ++n) {
    rig.step(0.99 * rig.stable_dt());
    if (n % 100 == 0) {
      const double E = energy(rig).total();
      finite = std::isfinite(E);
      E_max = std::max(E_max, E);
    }
    for (std::size_t a = 0; a < rig.b.n; ++a) rho_dev = std::max(rho_dev, std::abs(rig.b.rho[a] / kRho0 - 1.0));
  }
  double P[3] = {0, 0, 0};
  for (std::size_t a = 0; a < rig.b.n; ++a) {
    P[0] += rig.b.mass[a] * rig.b.vx[a];
    P[1] += rig.b.mass[a] * rig.b.vy[a];
    P[2] += rig.b.mass[a] * rig.b.vz[a];
  }
  EXPECT_TRUE(finite);
  EXPECT_LE(E_max, E0 * (1.0 + 1e-3));
  EXPECT_LT(energy(rig).total(), E0);
  // Linear acoustics: a velocity jump |v| launches density perturbations |v| / c_0 (5.8 % here).
  EXPECT_LT(rho_dev, std::sqrt(3.0) * 1.0 / 30.0);
  for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(P[k] - P0[k]) / Pscale, 1e-12) << k;
  ::testing::Test::RecordProperty("max_density_deviation", ::testing::PrintToString(rho_dev));
  ::testing::Test::RecordProperty("final_energy_over_initial", ::testing::PrintToString(energy(rig).total() / E0));
  std::cout << "stability: rho_dev " << rho_dev << " E/E0 " << energy(rig).total() / E0 << " Emax/E0 " << E_max / E0
            << " rebuilds " << rig.rebuilds << "\n";
}
}  // namespace

TEST(Wcsph, TenThousandSubStepsAtNinetyNinePercentOfTheBoundStayFiniteBoundedConservative) {
  stirred_cube_at_the_bound(10000);
}

// Issue 5's hard case at its full length (2.6 viscous decay times of the cube; ~40 s).
TEST(SlowWcsph, HundredThousandSubStepsAtNinetyNinePercentOfTheBoundStayFiniteBoundedConservative) {
  stirred_cube_at_the_bound(100000);
}
