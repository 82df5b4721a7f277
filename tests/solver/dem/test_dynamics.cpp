// Contact law and rigid-body integration against closed-form mechanics: restitution of a
// head-on collision (both end-of-contact rules, physics.md 9.1), Coulomb sliding and the
// sliding-to-rolling transition of a sphere, energy of closed systems (also with the hard
// shapes), free rotation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "solver/dem/contact_law.hpp"
#include "solver/dem/world.hpp"

namespace dem = lpbf::dem;
using Eigen::Vector3d;

namespace {
constexpr double kRho = 4420;

dem::Domain open_box(double half = 1e-3, bool gravity = false) {
  dem::Domain d;
  d.x = {-half, half, false};
  d.y = {-half, half, false};
  d.plate_z = -half;
  if (!gravity) d.gravity.setZero();
  return d;
}

dem::ContactLaw law(double k, double zeta, bool clamp, double mu = 0.4, double mu_roll = 0.0) {
  dem::ContactLaw l;
  l.stiffness_N_per_m = k;
  l.damping_ratio = zeta;
  l.clamp_tension = clamp;
  l.friction = mu;
  l.rolling_friction = mu_roll;
  return l;
}

// Two equal grains approach head-on along x; returns -(v_rel after)/(v_rel before).
double head_on(const dem::Superquadric& s, const dem::ContactLaw& l, double speed, double steps_per_contact) {
  dem::World w(open_box(), l, kRho);
  const double gap = 0.2e-6;
  w.add({s, Vector3d(-s.a - gap, 0, 0), Eigen::Quaterniond::Identity(), Vector3d(speed, 0, 0)});
  w.add({s, Vector3d(s.a + gap, 0, 0), Eigen::Quaterniond::Identity(), Vector3d(-speed, 0, 0), Vector3d::Zero(), 1});
  w.set_time_step(w.stable_time_step(steps_per_contact));
  const double t_end = 4 * gap / speed + 10 * dem::contact_time(l.stiffness_N_per_m, 0.5 * w.mass[0], l.damping_ratio);
  while (w.time() < t_end) w.step();
  return (w.v[1].x() - w.v[0].x()) / (2 * speed);
}
}  // namespace

TEST(ContactLaw, ClampedRestitutionClosedForm) {
  const double zeta = dem::damping_ratio_zero_overlap(0.5);
  EXPECT_NEAR(zeta, 0.21545, 1e-5);
  EXPECT_NEAR(dem::restitution_clamped(zeta), 0.550, 5e-4);
  EXPECT_NEAR(dem::restitution_clamped(dem::damping_ratio_for_restitution(0.5, true)), 0.5, 1e-12);
  EXPECT_NEAR(dem::restitution_clamped(0.0), 1.0, 1e-15);
}

TEST(ContactLaw, HeadOnRestitutionMatchesTheEndOfContactRule) {
  const dem::Superquadric ball{18.75e-6, 18.75e-6, 18.75e-6, 2.0};
  const double zeta_textbook = dem::damping_ratio_zero_overlap(0.5);
  const double zeta_clamped = dem::damping_ratio_for_restitution(0.5, true);
  for (const auto& [k, v] : {std::pair{100.0, 0.05}, std::pair{1000.0, 0.3}}) {
    // the rule the code uses: clamped, zeta calibrated -> e = 0.5
    EXPECT_NEAR(head_on(ball, law(k, zeta_clamped, true), v, 200), 0.5, 3e-3) << k;
    EXPECT_NEAR(head_on(ball, law(k, zeta_clamped, true), v, 20), 0.5, 0.02) << k;
    // textbook zeta with the clamp: 0.550; without it: 0.500 (physics.md 9.1)
    EXPECT_NEAR(head_on(ball, law(k, zeta_textbook, true), v, 200), 0.550, 3e-3) << k;
    EXPECT_NEAR(head_on(ball, law(k, zeta_textbook, false), v, 200), 0.500, 3e-3) << k;
  }
  // same for blocky grains meeting face to face (super-quadric narrow phase)
  const dem::Superquadric block{18e-6, 16e-6, 15e-6, 3.0};
  EXPECT_NEAR(head_on(block, law(300, zeta_clamped, true), 0.1, 200), 0.5, 3e-3);
}

// One sphere of radius R on the plate of a periodic 2 x 1 mm tile, at its static overlap m g / k
// and left 0.2 ms to come to rest there.
static dem::World ball_resting_on_plate(double R, const dem::ContactLaw& l) {
  dem::Domain d;
  d.x = {0, 2e-3, true};
  d.y = {0, 1e-3, true};
  dem::World w(d, l, kRho);
  const dem::Superquadric ball{R, R, R, 2.0};
  const double m = kRho * dem::volume(ball);
  w.add({ball, Vector3d(1e-4, 5e-4, R - m * 9.81 / l.stiffness_N_per_m)});
  w.set_time_step(w.stable_time_step(50));
  while (w.time() < 2e-4) w.step();
  return w;
}

// A sphere launched without spin slides, decelerating at mu g, until v = 5/7 v0 at
// t = 2 v0 / (7 mu g); then it rolls on (no rolling resistance in the model).
TEST(ContactLaw, SlidingSphereDeceleratesAtMuGThenRolls) {
  const double R = 20e-6, mu = 0.4, g = 9.81, v0 = 0.02;
  const auto l = law(200, dem::damping_ratio_for_restitution(0.5, true), true, mu);
  dem::World w = ball_resting_on_plate(R, l);
  // launch from rest
  w.v[0] = Vector3d(v0, 0, 0);
  w.L[0].setZero();
  const double t0 = w.time(), t_roll = 2 * v0 / (7 * mu * g);
  while (w.time() - t0 < 0.5 * t_roll) w.step();
  const double a = (v0 - w.v[0].x()) / (w.time() - t0);
  EXPECT_NEAR(a / (mu * g), 1.0, 0.01);
  while (w.time() - t0 < 3 * t_roll) w.step();
  EXPECT_NEAR(w.v[0].x() / v0, 5.0 / 7.0, 0.01);
  EXPECT_NEAR(w.omega[0].y() * R / w.v[0].x(), 1.0, 0.01);  // rolling without slip
}

// With rolling resistance mu_r a rolling sphere feels the couple mu_r R N: it decelerates at
// a = mu_r g / (1 + I/(m R^2)) = (5/7) mu_r g while the spring is at its cap.
TEST(ContactLaw, RollingResistanceDeceleratesARollingSphere) {
  const double R = 20e-6, mu_r = 0.05, g = 9.81, v0 = 0.01;
  const auto l = law(200, dem::damping_ratio_for_restitution(0.5, true), true, 0.4, mu_r);
  dem::World w = ball_resting_on_plate(R, l);
  const double m = w.mass[0];
  // launch rolling without slip: omega_y = v / R
  w.v[0] = Vector3d(v0, 0, 0);
  w.L[0] = Vector3d(0, 0.4 * m * R * R * v0 / R, 0);
  w.step(200);  // the rolling spring reaches its cap within microseconds
  const double t0 = w.time(), u0 = w.v[0].x();
  const double t_stop = v0 / (5.0 / 7.0 * mu_r * g);
  while (w.time() - t0 < 0.5 * t_stop) w.step();
  EXPECT_NEAR((u0 - w.v[0].x()) / (w.time() - t0) / (5.0 / 7.0 * mu_r * g), 1.0, 0.02);
  while (w.time() - t0 < 1.3 * t_stop) w.step();
  EXPECT_LT(std::abs(w.v[0].x()), 0.01 * v0);  // and it stops (no creep)
}

// A flat-bottomed block (m = 8) slides to rest in v0^2 / (2 mu g).
TEST(ContactLaw, SlidingBlockStopsAfterCoulombDistance) {
  const double mu = 0.4, g = 9.81, v0 = 0.02;
  dem::Domain d;
  d.x = {0, 2e-3, true};
  d.y = {0, 1e-3, true};
  const auto l = law(200, dem::damping_ratio_for_restitution(0.5, true), true, mu);
  dem::World w(d, l, kRho);
  const dem::Superquadric block{30e-6, 20e-6, 10e-6, 8.0};
  const double m = kRho * dem::volume(block);
  w.add({block, Vector3d(1e-4, 5e-4, block.c - m * g / l.stiffness_N_per_m)});
  w.set_time_step(w.stable_time_step(50));
  while (w.time() < 2e-4) w.step();
  w.v[0] = Vector3d(v0, 0, 0);
  const double x0 = w.x[0].x(), t0 = w.time(), t_stop = v0 / (mu * g);
  while (w.time() - t0 < 0.5 * t_stop) w.step();
  EXPECT_NEAR((v0 - w.v[0].x()) / (w.time() - t0) / (mu * g), 1.0, 0.03);
  while (w.time() - t0 < 1.5 * t_stop) w.step();
  EXPECT_NEAR((w.x[0].x() - x0) / (v0 * v0 / (2 * mu * g)), 1.0, 0.03);
  EXPECT_LT(std::abs(w.v[0].x()), 1e-3 * v0);
}

TEST(Integrator, FreeAsymmetricTopConservesMomentumAndEnergy) {
  dem::World w(open_box(), law(100, 0.2, true), kRho);
  const dem::Superquadric s{20e-6, 14e-6, 9e-6, 3.0};
  // spin mostly about the intermediate axis plus a little about the others: tumbling
  w.add({s, Vector3d::Zero(), Eigen::Quaterniond::Identity(), Vector3d::Zero(), Vector3d(50, 3000, 80)});
  w.set_time_step(1e-7);
  const Vector3d L0 = w.L[0];
  const double E0 = w.kinetic_energy();
  double Emax = E0, Emin = E0;
  for (int k = 0; k < 20000; ++k) {
    w.step();
    Emax = std::max(Emax, w.kinetic_energy());
    Emin = std::min(Emin, w.kinetic_energy());
  }
  EXPECT_NEAR((w.L[0] - L0).norm() / L0.norm(), 0.0, 1e-14);
  EXPECT_LT((Emax - Emin) / E0, 1e-4);
  EXPECT_NEAR(w.q[0].norm(), 1.0, 1e-14);
}

namespace {
// Grains thrown around a walled box: with e = 1 and mu = 0 the mechanical energy is kept
// (up to the integrator's O(dt^2) error); with e = 0.5 and friction it never grows and decays.
struct BoxEnergy {
  double worst_growth = 0;  // largest rise above the running maximum, / E0
  double end_over_start = 0;
  std::uint64_t fallbacks = 0;
};

template <class ShapeOf>
BoxEnergy closed_box(bool dissipative, ShapeOf shape_of) {
  dem::Domain d = open_box(0.15e-3, true);
  const auto l = dissipative ? law(100, dem::damping_ratio_for_restitution(0.5, true), true, 0.4) : law(100, 0.0, true, 0.0);
  dem::World w(d, l, kRho);
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  int k = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int h = 0; h < 3; ++h) {
        w.add({shape_of(k), Vector3d(-0.11e-3 + i * 0.074e-3, -0.11e-3 + j * 0.074e-3, -0.1e-3 + h * 0.074e-3),
               Eigen::Quaterniond(1, u(rng), u(rng), u(rng)).normalized(), 0.05 * Vector3d(u(rng), u(rng), u(rng)),
               Vector3d(u(rng), u(rng), u(rng)) * 1e3, k});
        ++k;
      }
  w.set_time_step(w.stable_time_step(50));
  auto energy = [&] { return w.kinetic_energy() + w.potential_energy() + w.elastic_energy(); };
  w.step();
  const double E0 = energy();
  double E_prev_max = E0;
  BoxEnergy out;
  for (int n = 0; n < 400; ++n) {
    w.step(50);
    const double E = energy();
    EXPECT_TRUE(std::isfinite(E)) << "energy not finite after " << 50 * (n + 1) << " steps";
    out.worst_growth = std::max(out.worst_growth, (E - E_prev_max) / E0);
    E_prev_max = std::max(E_prev_max, E);
  }
  out.end_over_start = energy() / E0;
  out.fallbacks = w.narrow_stats().fallbacks;
  // bounded: every grain still inside the box (walls at +-0.15 mm, plate at -0.15 mm)
  for (std::size_t i = 0; i < w.size(); ++i)
    EXPECT_LT(w.x[i].cwiseAbs().maxCoeff(), 0.15e-3) << "grain " << i << " left the box";
  return out;
}

void expect_box_energy(const char* name, bool dissipative, const BoxEnergy& e) {
  std::printf("[ box      ] %s, %s: worst growth %.2e E0, end %.4f E0, %llu fallbacks\n", name,
              dissipative ? "e = 0.5, mu = 0.4" : "e = 1, mu = 0", e.worst_growth, e.end_over_start,
              (unsigned long long)e.fallbacks);
  if (dissipative) {
    EXPECT_LT(e.worst_growth, 2e-3) << name;
    EXPECT_LT(e.end_over_start, 0.9) << name;
  } else {
    EXPECT_NEAR(e.end_over_start, 1.0, 0.01) << name;
  }
  EXPECT_EQ(e.fallbacks, 0u) << name;
}
}  // namespace

TEST(Integrator, EnergyOfAClosedBoxNeverGrows) {
  for (const bool dissipative : {false, true})
    expect_box_energy("m 2.5/3", dissipative,
                      closed_box(dissipative, [](int k) { return dem::Superquadric{18e-6, 16e-6, 15e-6, 2.5 + 0.5 * (k % 2)}; }));
}

// The hard shapes in the same box: very blocky (m = 8), elongated 2:1:1, and mixed
// sizes 20-60 um: finite, inside the box, and the energy never grows.
TEST(Integrator, HardShapesInAClosedBoxStayBoundedAndConservative) {
  for (const bool dissipative : {false, true}) {
    expect_box_energy("m = 8", dissipative, closed_box(dissipative, [](int) { return dem::Superquadric{18e-6, 18e-6, 18e-6, 8.0}; }));
    expect_box_energy("aspect 2:1:1", dissipative,
                      closed_box(dissipative, [](int) { return dem::Superquadric{24e-6, 12e-6, 12e-6, 3.0}; }));
    expect_box_energy("d 20-60 um", dissipative, closed_box(dissipative, [](int k) {
                        const double r = 10e-6 + 20e-6 * (k % 7) / 6.0;  // 10 .. 30 um radius
                        return dem::Superquadric{r, r, r, 2.5};
                      }));
  }
}
