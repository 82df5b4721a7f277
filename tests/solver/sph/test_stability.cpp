// Hard case: the explicit conduction step at 0.99 x its true stability limit for 10^4 steps stays
// finite, bounded and conservative; just above the limit it does not (so the limit is real).
// The limit is dt* = 2 / lambda_max of the discrete operator (power iteration).
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "tests/solver/sph/thermal_rig.hpp"

using lpbf::test::ThermalRig;

namespace {
constexpr double kP = 5e-6;
constexpr double k = 25.0, rho = 4000.0, c = 700.0;

void make_block(ThermalRig& rig) {
  rig.add_block({0, 0, 0}, {8, 8, 8});
  rig.finalise(1000.0);
}

// Largest eigenvalue of -dT/dt = L T (positive semi-definite) by power iteration.
double lambda_max(ThermalRig& rig) {
  const std::size_t n = rig.s.n;
  const double mc = rig.s.mass_kg[0] * c;
  std::vector<double> x(n), P(n);
  std::mt19937 rng(1);
  std::normal_distribution<double> N(0.0, 1.0);
  for (auto& v : x) v = N(rng);
  double lambda = 0.0;
  for (int it = 0; it < 400; ++it) {
    std::fill(P.begin(), P.end(), 0.0);
    rig.op.add_power(x.data(), rig.s.k_W_per_mK.data(), P.data(), rig.rows.data(), n);
    double dot = 0.0, norm = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      dot += -P[i] / mc * x[i];
      norm += x[i] * x[i];
    }
    lambda = dot / norm;
    double len = 0.0;
    for (std::size_t i = 0; i < n; ++i) len += P[i] * P[i];
    for (std::size_t i = 0; i < n; ++i) x[i] = -P[i] / std::sqrt(len);
  }
  return lambda;
}

struct Run {
  double amplitude_ratio;   // final / initial max |T - mean|
  double energy_error_rel;
  bool finite;
};

Run run_at(double dt_factor) {
  ThermalRig rig(lpbf::core::MaterialSpec::constant(k, rho, c, 0.0, 1878.0, 1933.0), false, kP);
  make_block(rig);
  const double dt = dt_factor * 2.0 / lambda_max(rig);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-100.0, 100.0);
  for (std::size_t i = 0; i < rig.s.n; ++i) rig.set_T(i, 1000.0 + U(rng));
  auto amplitude = [&] {
    double mean = 0.0, amp = 0.0;
    for (double T : rig.s.T_K) mean += T;
    mean /= rig.s.n;
    for (double T : rig.s.T_K) amp = std::max(amp, std::abs(T - mean));
    return amp;
  };
  const double a0 = amplitude(), E0 = rig.stored_J();
  bool finite = true;
  for (int n = 0; n < 10000 && finite; ++n) finite = rig.step(dt).finite;
  return {amplitude() / a0, std::abs(rig.stored_J() - E0) / E0, finite};
}
}  // namespace

TEST(Stability, NinetyNinePercentOfTheLimitForTenThousandSteps) {
  const auto r = run_at(0.99);
  EXPECT_TRUE(r.finite);
  EXPECT_LT(r.amplitude_ratio, 1.0);       // bounded: no mode grows
  EXPECT_LT(r.energy_error_rel, 1e-12);    // conservative
  // ... and beyond the limit the highest mode grows (the limit is the real one).
  const auto over = run_at(1.05);
  EXPECT_GT(over.amplitude_ratio, 1e3);
}

TEST(Stability, DeclaredConductionBoundIsBelowTheTrueLimit) {
  // physics.md 2.3 bound C_d rho c h^2 / k with C_d = 0.1 against dt* = 2 / lambda_max.
  ThermalRig rig(lpbf::core::MaterialSpec::constant(k, rho, c, 0.0, 1878.0, 1933.0), false, kP);
  make_block(rig);
  const double true_limit = 2.0 / lambda_max(rig);
  const double declared = rig.stable_dt(1000.0, 0.1);
  RecordProperty("declared_over_true_limit", ::testing::PrintToString(declared / true_limit));
  EXPECT_LT(declared, true_limit);
  EXPECT_GT(declared, 0.05 * true_limit);   // conservative, not absurdly so
}
