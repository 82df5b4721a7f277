// Free-surface flows on the WCSPH rig (flow_rig.hpp): the collapse of a water column, whose surge
// front is held against Martin & Moyce's (1952) measurements, and a ball of liquid falling onto a
// plate and spreading, whose momentum gravity and the plate's SPH impulse account for to round-off.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/solver/sph/melt_flow/flow_rig.hpp"

using lpbf::test::FlowRig;

namespace {

constexpr double kG_m_per_s2 = 9.81;
constexpr double kRho0 = 1000.0;   // water
constexpr double kMuWater_Pa_s = 1.0e-3;

// Martin & Moyce 1952, Phil. Trans. R. Soc. A 244, 312-324, Figure 3, the n^2 = 2 column (height
// 2a, width a) with a = 2.25 in, as digitised in PySPH (pysph/examples/db_exp_data.py, mm_data_2).
// T = t sqrt(2 g / a), Z = surge-front distance from the back wall / a.
struct FrontPoint {
  double T, Z;
};
constexpr FrontPoint kMartinMoyce[] = {
    {0.832, 1.217}, {1.219, 1.474},  {1.997, 2.292},  {2.547, 2.995},  {3.345, 4.134},
    {4.034, 4.944}, {4.418, 5.881},  {5.091, 6.980},  {5.685, 7.945},  {6.306, 8.966},
    {6.822, 9.986}, {7.439, 10.963}, {8.031, 11.977}, {8.633, 13.005}, {9.237, 13.970}};

double fluid_mass_kg(const FlowRig& rig) {
  double M = 0.0;
  for (std::size_t a = 0; a < rig.b.n_fluid; ++a) M += rig.b.mass[a];
  return M;
}

// Largest |(P - P0) + J - M g t| over the three components, relative to the largest of those terms
// in any component: the residual of a component the flow barely drives is judged against the
// momentum actually exchanged, not against its own round-off-sized terms.
double ledger_residual(const FlowRig& rig, const std::array<double, 3>& P0, double t_s) {
  const double M = fluid_mass_kg(rig);
  const auto P = rig.fluid_momentum();
  const auto J = rig.wall_impulse();
  double scale = 0.0, worst = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double dP = P[k] - P0[k], Gt = M * rig.c.gravity[k] * t_s;
    scale = std::max({scale, std::abs(dP), std::abs(J[k]), std::abs(Gt)});
    worst = std::max(worst, std::abs(dP + J[k] - Gt));
  }
  return worst / scale;
}

struct DamBreak {
  std::vector<double> T, Z;   // front history in Martin & Moyce's units, every sub-step
  double min_x_over_p = 1e300, min_z_over_p = 1e300;   // fluid centres vs the wall faces x = 0, z = 0
  double mass_change = 0.0, ledger = 0.0;
  bool finite = true;
  std::size_t steps = 0, rebuilds = 0, fluid = 0;

  double Z_at(double T_at) const {
    const auto it = std::lower_bound(T.begin(), T.end(), T_at);
    if (it == T.begin() || it == T.end()) return NAN;
    const std::size_t i = it - T.begin();
    const double w = (T_at - T[i - 1]) / (T[i] - T[i - 1]);
    return (1.0 - w) * Z[i - 1] + w * Z[i];
  }
  double T_reaching(double Z_front) const {   // first arrival
    for (std::size_t i = 1; i < T.size(); ++i)
      if (Z[i] >= Z_front) return T[i - 1] + (Z_front - Z[i - 1]) / (Z[i] - Z[i - 1]) * (T[i] - T[i - 1]);
    return NAN;
  }
};

// Quasi-2D collapse of a column a wide and 2a high (n_a spacings across) against a back wall at
// x = 0 on a floor z = 0, both 3 layers (the kernel's reach, 2.6 p) thick, periodic in y over 9
// cells, the fewest the cell grid accepts (3 search radii of 2.9 p). a is the experiment's 2.25 in:
// the sub-step count depends on a / p only (dt ~ p / c_0, t ~ sqrt(a / g), c_0 ~ sqrt(g a)), so the
// real size costs nothing and keeps the experiment's Reynolds number (sqrt(g a) a / nu ~ 4e4 with
// water's 1 mPa s); at that Re viscosity does not set the surge (Martin & Moyce's a = 1.125 in and
// 2.25 in columns collapse alike), and here mu = 0 or 10 mPa s moves Z (T <= 1.2, 14 spacings) by
// < 0.1 %. The floor ends at 4.5 a, an a beyond the front at T_end.
DamBreak collapse_column(int n_a, double T_end) {
  const double a_m = 2.25 * 0.0254, p_m = a_m / n_a, H_m = 2.0 * a_m;
  // The front (~2.2 sqrt(g a)) stays below Mach 0.16: density changes below ~2.5 %. Doubling c_0
  // moves Z (T <= 1.2) by < 1 %.
  const double c0 = 10.0 * std::sqrt(kG_m_per_s2 * H_m);
  const int ny = 9, nz = 2 * n_a, n_floor = static_cast<int>(std::ceil(4.5 * n_a));
  FlowRig rig(p_m, kRho0, c0);
  rig.c.gravity[2] = -kG_m_per_s2;
  rig.add_fluid({0, 0, 0}, {n_a, ny, nz});
  rig.add_wall({-3, 0, -3}, {n_floor, ny, 0});   // floor, and the corner under the back wall
  rig.add_wall({-3, 0, 0}, {0, ny, nz});         // back wall
  rig.finalise(kMuWater_Pa_s, {0, ny});
  const std::size_t nf = rig.b.n_fluid;
  // Hydrostatic at t = 0, as behind the gate: the collapse starts at once instead of after the
  // column first settles acoustically.
  for (std::size_t a = 0; a < nf; ++a)
    rig.b.rho[a] = lpbf::sph::tait_density(kRho0 * kG_m_per_s2 * (H_m - rig.b.z[a]), kRho0, rig.c.B_Pa());
  rig.evaluate(true);
  const double M0 = fluid_mass_kg(rig);
  const auto P0 = rig.fluid_momentum();
  const double T_per_s = std::sqrt(2.0 * kG_m_per_s2 / a_m);
  DamBreak r;
  r.fluid = nf;
  const auto sample = [&](double t_s) {
    // Martin & Moyce followed the leading edge of the liquid on the plane: the front is the farthest
    // fluid within 3 spacings of the floor, plus the half spacing a particle fills beyond its centre.
    // The tongue's tip rides 1-3 spacings up (the no-slip bottom row lags it by ~p); it is a coherent
    // sheet (two particles thick at T = 1.2, 20 spacings), not a lone particle thrown ahead: through
    // T = 3 the farthest fluid at any height is within this band.
    double front = 0.0;
    for (std::size_t a = 0; a < nf; ++a) {
      const double x = rig.b.x[a], z = rig.b.z[a];
      r.finite = r.finite && std::isfinite(x) && std::isfinite(z) && std::isfinite(rig.b.vx[a]);
      if (z < 3.0 * p_m) front = std::max(front, x);
      r.min_x_over_p = std::min(r.min_x_over_p, x / p_m);
      r.min_z_over_p = std::min(r.min_z_over_p, z / p_m);
    }
    r.T.push_back(t_s * T_per_s);
    r.Z.push_back((front + 0.5 * p_m) / a_m);
  };
  double t_s = 0.0;
  sample(t_s);
  while (t_s * T_per_s < T_end && r.finite) {
    const double dt = rig.stable_dt();
    rig.step(dt, true);
    t_s += dt;
    ++r.steps;
    sample(t_s);
  }
  r.mass_change = std::abs(fluid_mass_kg(rig) - M0) / M0;
  r.ledger = ledger_residual(rig, P0, t_s);
  r.rebuilds = rig.rebuilds;
  return r;
}

// The simulated gate vanishes at t = 0; Martin & Moyce's release took time, so a simulation of an
// instantaneous one runs ahead of their data by a time offset gained while the toe accelerates
// (T < ~1) and kept afterwards. Here that offset is dT ~ 0.17-0.29, 9-19 % in Z: more than the
// 10-15 % a direct comparison of Z would allow. It is no resolution error (it grows a little from
// 12 to 30 spacings, mean dT 0.19 -> 0.27) and no artefact of the parameters (Z moves < 1 % with
// c_0 x 2, mu = 0 .. 10 mPa s or delta = 0). So the test holds the release and the surge apart:
//  - the simulation leads at every point (a lag means drag, a leak or a wrong g);
//  - the offsets agree: shifted by their mean, the simulated front matches every point within 5 %
//    (a wrong g, a wrong time unit or a front slowed by the walls bend Z(T), they do not shift it);
//  - the developed surge (T 2.0 -> 2.55) runs within 10 % of the measured speed (SPH runs a few
//    per cent fast there);
//  - the mean offset stays below 0.4 (22 ms at a = 2.25 in): not a validated number (the release
//    transient is not documented well enough to predict it) but a guard on the one found here.
void check_dam_break(int n_a) {
  const double T_end = 2.6;
  const DamBreak r = collapse_column(n_a, T_end);
  std::printf("dam break n_a = %d: %zu fluid, %zu sub-steps, %zu rebuilds, min x / p %.3f, min z / p %.3f, "
              "ledger %.2e\n",
              n_a, r.fluid, r.steps, r.rebuilds, r.min_x_over_p, r.min_z_over_p, r.ledger);
  ASSERT_TRUE(r.finite);
  std::vector<FrontPoint> data;
  for (const FrontPoint& d : kMartinMoyce)
    if (d.T <= T_end) data.push_back(d);
  ASSERT_EQ(data.size(), 4u);
  double dT_mean = 0.0;
  for (const FrontPoint& d : data) dT_mean += (d.T - r.T_reaching(d.Z)) / data.size();
  std::printf("  T      Z_MM    Z_sim   (Z_sim-Z_MM)/Z_MM  dT = T_MM - T_sim(Z_MM)  shifted by mean dT\n");
  for (const FrontPoint& d : data) {
    const double Z = r.Z_at(d.T), rel = (Z - d.Z) / d.Z, dT = d.T - r.T_reaching(d.Z);
    const double rel_shifted = (r.Z_at(d.T - dT_mean) - d.Z) / d.Z;
    std::printf("  %.3f  %.3f   %.3f   %+.3f              %.3f                    %+.3f\n", d.T, d.Z, Z, rel, dT,
                rel_shifted);
    EXPECT_GT(rel, 0.0) << "T = " << d.T;
    EXPECT_LT(std::abs(rel_shifted), 0.05) << "T = " << d.T;
    ::testing::Test::RecordProperty("Z_rel_err_T" + std::to_string(d.T), ::testing::PrintToString(rel));
  }
  const FrontPoint &p2 = data[2], &p3 = data[3];
  const double speed = (r.Z_at(p3.T) - r.Z_at(p2.T)) / (p3.T - p2.T), speed_mm = (p3.Z - p2.Z) / (p3.T - p2.T);
  std::printf("  mean dT %.3f, surge speed dZ/dT %.3f vs %.3f (%+.3f)\n", dT_mean, speed, speed_mm,
              speed / speed_mm - 1.0);
  EXPECT_LT(std::abs(speed / speed_mm - 1.0), 0.10);
  EXPECT_LT(dT_mean, 0.4);
  EXPECT_EQ(r.mass_change, 0.0);
  // Adami walls hold the fluid's centres ~p/2 off a face, but a thin sheet in tension is drawn in
  // towards it (its own negative pressure, not the wall's, pulls); a centre past the wall's first
  // particle row (p/2 inside the face) has gone through it.
  EXPECT_GT(r.min_x_over_p, -0.5);
  EXPECT_GT(r.min_z_over_p, -0.5);
  // Wall rows take the exact opposite of every fluid-wall pair force: round-off; the first half kick
  // without the walls' share (evaluate() instead of evaluate(true)) leaves 4e-4 = 1 / (2 sub-steps).
  EXPECT_LT(r.ledger, 1e-9);
  ::testing::Test::RecordProperty("mean_time_offset_T", ::testing::PrintToString(dT_mean));
  ::testing::Test::RecordProperty("surge_speed_rel_err", ::testing::PrintToString(speed / speed_mm - 1.0));
  ::testing::Test::RecordProperty("sub_steps", ::testing::PrintToString(r.steps));
  ::testing::Test::RecordProperty("momentum_ledger_residual", ::testing::PrintToString(r.ledger));
}

}  // namespace

// 12 spacings across a (~10 s on one core): the front within 5 % of the 30-spacing run's at every
// data point, the criteria below met with margin at both.
TEST(FreeSurface, DamBreakFrontFollowsMartinAndMoyce) { check_dam_break(12); }

TEST(SlowFreeSurface, DamBreakFrontFollowsMartinAndMoyceAtThirtySpacingsPerWidth) { check_dam_break(30); }

TEST(FreeSurface, BallFallingOntoThePlateSpreadsWithItsMomentumLedgerClosed) {
  // A lattice ball of water (2176 particles, radius R = 8 spacings, p = 0.5 mm) released 2 spacings
  // above a plate of 3 layers, mirror-symmetric about x = 0 and y = 0 to the bit (centres at
  // +-(i + 1/2) p). The melt model has no surface tension, so the ball neither bounces nor beads: it
  // collapses into a spreading sheet like an axisymmetric dam break, the plate taking the momentum
  // it loses.
  // t_end: the free-fall time of the ball's top; by then it has collapsed to a sheet a few
  // particles thick, before its edge (~3.3 R) nears the plate's (4.25 R).
  const double p_m = 0.5e-3;
  const int R = 8, gap = 2, W = 34;
  const double h_top_m = (2 * R + gap) * p_m;
  const double c0 = 10.0 * std::sqrt(kG_m_per_s2 * h_top_m);
  FlowRig rig(p_m, kRho0, c0);
  rig.c.gravity[2] = -kG_m_per_s2;
  for (int k = 0; k < 2 * R; ++k)
    for (int j = -R; j < R; ++j)
      for (int i = -R; i < R; ++i) {
        const double x = i + 0.5, y = j + 0.5, z = k + 0.5 - R;
        if (x * x + y * y + z * z <= R * R) rig.fluid.push_back({x * p_m, y * p_m, (k + 0.5 + gap) * p_m});
      }
  rig.add_wall({-W, -W, -3}, {W, W, 0});
  rig.finalise(kMuWater_Pa_s);
  const std::size_t nf = rig.b.n_fluid;
  rig.evaluate(true);
  const double M = fluid_mass_kg(rig);
  const auto P0 = rig.fluid_momentum();
  double z_cm0 = 0.0;
  for (std::size_t a = 0; a < nf; ++a) z_cm0 += rig.b.mass[a] * rig.b.z[a] / M;
  const double v_ff = std::sqrt(2.0 * kG_m_per_s2 * h_top_m);
  const double t_end = std::sqrt(2.0 * h_top_m / kG_m_per_s2);
  double t_s = 0.0, v_max = 0.0, P_horiz = 0.0, ledger = 0.0, ke_over_work = 0.0, z_min = 1e300;
  double foot = 0.0, z_cm = z_cm0;
  bool finite = true;
  std::size_t steps = 0;
  while (t_s < t_end && finite) {
    const double dt = rig.stable_dt();
    rig.step(dt, true);
    t_s += dt;
    ++steps;
    const auto P = rig.fluid_momentum();
    P_horiz = std::max({P_horiz, std::abs(P[0]), std::abs(P[1])});
    ledger = std::max(ledger, ledger_residual(rig, P0, t_s));
    v_max = std::max(v_max, rig.max_speed());
    double r_max = -1.0, ke = 0.0;
    z_cm = 0.0;
    for (std::size_t a = 0; a < nf; ++a) {
      const double x = rig.b.x[a], y = rig.b.y[a], z = rig.b.z[a];
      finite = finite && std::isfinite(x) && std::isfinite(y) && std::isfinite(z);
      z_min = std::min(z_min, z);
      if (z < 2.0 * p_m) r_max = std::max(r_max, std::hypot(x, y));   // the wetted footprint
      ke += 0.5 * rig.b.mass[a] * (rig.b.vx[a] * rig.b.vx[a] + rig.b.vy[a] * rig.b.vy[a] + rig.b.vz[a] * rig.b.vz[a]);
      z_cm += rig.b.mass[a] * z / M;
    }
    if (z_cm0 - z_cm > 0.0) ke_over_work = std::max(ke_over_work, ke / (M * kG_m_per_s2 * (z_cm0 - z_cm)));
    if (r_max >= 0.0) foot = r_max + 0.5 * p_m;
  }
  // A sheet of volume V whose centre of mass is z_cm above the plate covers at least
  // V / (2 z_cm) (Cauchy-Schwarz on V = int h dA, z_cm V = int h^2 / 2 dA).
  const double V_m3 = nf * p_m * p_m * p_m;
  const double foot_min = std::sqrt(V_m3 / (2.0 * M_PI * z_cm));
  std::printf("ball: %zu fluid, %zu sub-steps, %zu rebuilds, footprint %.2f R (>= %.2f R), z_cm %.2f R, "
              "v_max %.3f v_ff, |P_xy| %.1e M v_ff, KE / gravity work <= %.4f, ledger %.2e, min z / p %.3f\n",
              nf, steps, rig.rebuilds, foot / (R * p_m), foot_min / (R * p_m), z_cm / (R * p_m), v_max / v_ff,
              P_horiz / (M * v_ff), ke_over_work, ledger, z_min / p_m);
  ASSERT_TRUE(finite);
  // The momentum gravity and the plate gave the fluid: round-off (a half kick without the plate's
  // share during contact would leave ~1 / (2 sub-steps) ~ 5e-4).
  EXPECT_LT(ledger, 1e-9);
  // The mirror symmetry survives to round-off: no net sideways push.
  EXPECT_LT(P_horiz / (M * v_ff), 1e-10);
  // Collapsed and spread: the centre of mass below R / 2 (from R + 2 p), the footprint past the
  // ball's own radius twice over and no smaller than the sheet's volume requires.
  EXPECT_LT(z_cm, 0.5 * R * p_m);
  EXPECT_GT(foot, 2.0 * R * p_m);
  EXPECT_GE(foot, foot_min);
  EXPECT_LT(foot, (W - 3) * p_m);   // still on the plate, a kernel's reach from its edge
  // Bounded: kinetic energy never above the work gravity has done (the plate is still; compression
  // and viscosity only take), to 1 % for the Adami wall pressure, an extrapolation rather than a
  // potential. A single particle may outrun free fall from the top (the sheet's edge is driven by
  // the pressure behind it), but not the 2 sqrt(g h) front of a dam break of the ball's full height
  // (Ritter), sqrt(2) v_ff.
  EXPECT_LT(ke_over_work, 1.01);
  EXPECT_LT(v_max, std::sqrt(2.0) * v_ff);
  EXPECT_GT(z_min, -0.5 * p_m);   // not past the plate's first particle row
  RecordProperty("momentum_ledger_residual", ::testing::PrintToString(ledger));
  RecordProperty("footprint_over_R", ::testing::PrintToString(foot / (R * p_m)));
  RecordProperty("v_max_over_free_fall", ::testing::PrintToString(v_max / v_ff));
}
