// Equilibrium curves and Koistinen-Marburger values against the numbers of physics.md 1.2,
// 1.5 and 1.11 (items 2, 3), computed there from the published coefficients.
#include <gtest/gtest.h>

#include <cmath>

#include "solver/kinetics/equilibrium.hpp"

using namespace lpbf::kinetics;

TEST(Equilibrium, MurgauPolynomialValues) {
  const std::pair<double, double> table[] = {{1000, 0.8716}, {1100, 0.7452}, {1150, 0.5956}, {1200, 0.3524},
                                             {1250, 0.0915}, {1265, 0.0264}, {1270, 0.0062}};
  for (const auto& [T, X] : table) EXPECT_NEAR(alpha_eq_murgau(T), X, 6e-5) << T;
}

TEST(Equilibrium, MurgauCurveIsContinuousAndClipped) {
  // 1.11 item 3: the polynomial meets the 0.9157 plateau at 924 K and is -0.0062 at 1273.15 K.
  EXPECT_NEAR(alpha_eq_murgau_polynomial(924.0), 0.9157, 1e-4);
  EXPECT_NEAR(alpha_eq_murgau_polynomial(1273.15), -0.0062, 1e-4);
  EXPECT_EQ(alpha_eq_murgau(1273.15), 0.0);
  EXPECT_EQ(alpha_eq_murgau(300.0), 0.9157);
  // No jump anywhere on a 0.01 K grid (the steepest slope is ~0.005 per K near 1200 K).
  double prev = alpha_eq_murgau(300.0), worst = 0;
  for (double T = 300.01; T < 1400; T += 0.01) {
    const double x = alpha_eq_murgau(T);
    worst = std::max(worst, std::abs(x - prev));
    prev = x;
  }
  EXPECT_LT(worst, 1e-4);
}

TEST(Equilibrium, KellyAndNitzlerFits) {
  const double Tb = 980 + 273.15;
  const std::pair<double, double> kelly[] = {{25, 0.925}, {600, 0.888}, {800, 0.725}, {900, 0.456}, {950, 0.208}};
  for (const auto& [T_C, X] : kelly) EXPECT_NEAR(alpha_eq_kelly(T_C + 273.15, Tb), X, 1e-3) << T_C;
  EXPECT_EQ(alpha_eq_kelly(Tb + 1, Tb), 0.0);
  const std::pair<double, double> nitzler[] = {{935, 0.90}, {1000, 0.844}, {1100, 0.692}, {1200, 0.391}, {1250, 0.145}};
  for (const auto& [T, X] : nitzler) EXPECT_NEAR(alpha_eq_nitzler(T, 0.0068, 1273, 0.9), X, 1e-3) << T;
  EXPECT_EQ(alpha_eq_nitzler(1300, 0.0068, 1273, 0.9), 0.0);
}

TEST(Equilibrium, KoistinenMarburgerValues) {
  const double Ms = 848.15;
  const std::pair<double, double> b005[] = {{800, 0.214}, {700, 0.523}, {500, 0.825}, {300, 0.9355}};
  for (const auto& [T, X] : b005) EXPECT_NEAR(km_fraction(T, Ms, 0.005), X, 6e-4) << T;
  EXPECT_NEAR(km_fraction(300, Ms, 0.005), 1 - std::exp(-0.005 * 548.15), 1e-15);
  EXPECT_NEAR(km_fraction(300, Ms, 0.00415), 0.8972, 1e-4);
  EXPECT_NEAR(km_fraction(300, Ms, 0.003), 0.807, 1e-3);
  EXPECT_EQ(km_fraction(Ms, Ms, 0.005), 0.0);
  EXPECT_EQ(km_fraction(900, Ms, 0.005), 0.0);
}
