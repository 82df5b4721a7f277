// The nitzler closed-form rate model (physics.md 1.9).
#include <gtest/gtest.h>

#include <cmath>

#include "tests/solver/kinetics/helpers.hpp"

using namespace lpbf::kinetics;
using namespace lpbf::kinetics::test;

// physics.md 1.9 regression table (explicit Euler, <= 0.5 K per step, 1400 K -> 300 K). Our
// integration is exact per process at constant T, so it differs from the Euler transcription
// by its discretisation error; tolerance 0.003 absolute (the table has three decimals).
TEST(Nitzler, RegressionTableOfPhysicsMd) {
  struct Row {
    double rate, alpha_s, alpha_m, beta;
  };
  const Row table[] = {{1, 0.899, 0.001, 0.100},   {10, 0.841, 0.059, 0.100},   {20, 0.698, 0.201, 0.101},
                       {50, 0.305, 0.593, 0.102},  {100, 0.111, 0.787, 0.103},  {410, 0.015, 0.882, 0.103},
                       {1e3, 0.005, 0.892, 0.103}, {1e4, 0.000, 0.897, 0.103}};
  for (const auto& r : table) {
    const auto f = cool("nitzler", default_params(), 1400, r.rate, 300);
    EXPECT_NEAR(f.alpha_gb + f.alpha_wid, r.alpha_s, 3e-3) << r.rate;
    EXPECT_NEAR(f.alpha_ms, r.alpha_m, 3e-3) << r.rate;
    EXPECT_NEAR(f.beta, r.beta, 3e-3) << r.rate;
  }
}

TEST(Nitzler, IsothermalGrowthIsExactForAnyStep) {
  const auto model = make_phase_model("nitzler", default_params());
  auto ref = one(1, 0, 0, 0);
  hold(*model, ref, 1000, 20, 1);
  for (int steps : {2, 20, 2000}) {
    auto s = one(1, 0, 0, 0);
    hold(*model, s, 1000, 20, steps);
    EXPECT_NEAR(s.alpha_wid[0] + s.alpha_gb[0], ref.alpha_wid[0] + ref.alpha_gb[0], 1e-12) << steps;
  }
  EXPECT_GT(ref.alpha_wid[0], 0.3);
}

// The closed form against a fine RK4 integration of dX_as/dt = k (X_as + eps)^a (X_eq - X_as)^b.
TEST(Nitzler, ClosedFormMatchesNumericalIntegration) {
  const Params p = default_params();
  const double T = 1100;
  const double k = p.nz_k_as_per_s / (1 + std::exp(-p.nz_k_as_slope_per_K * (T - p.nz_k_as_T_half_K)));
  const double Xeq = std::min(1 - std::exp(-p.nz_eq_rate_per_K * (p.nz_eq_T_K - T)), 0.9);
  const double a = (p.nz_c_a - 1) / p.nz_c_a, b = (p.nz_c_a + 1) / p.nz_c_a;
  auto rhs = [&](double x) { return k * std::pow(x + p.nz_seed, a) * std::pow(std::max(Xeq - x, 0.0), b); };
  double x = 0;
  const double h = 1e-4;
  for (int i = 0; i < 50000; ++i) {  // 5 s
    const double k1 = rhs(x), k2 = rhs(x + h / 2 * k1), k3 = rhs(x + h / 2 * k2), k4 = rhs(x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  const auto model = make_phase_model("nitzler", p);
  auto s = one(1, 0, 0, 0);
  hold(*model, s, T, 5, 1);
  EXPECT_NEAR(s.alpha_gb[0] + s.alpha_wid[0], x, 1e-6);
}

TEST(Nitzler, MartensiteOnHeatingReturnsToBetaAboveEquilibrium) {
  const auto model = make_phase_model("nitzler", default_params());
  auto s = one(0.103, 0, 0, 0.897);
  const double T0 = 300, T1 = 1100;
  model->update(s, &T0, &T1, 1e-3, nullptr, 1);
  // X_a,eq(1100 K) = 0.692: alpha' above it is gone within the step
  EXPECT_LE(s.alpha_ms[0] + s.alpha_gb[0] + s.alpha_wid[0], 1 - std::exp(-0.0068 * 173) + 1e-9);
}

TEST(Nitzler, StableAlphaIsReportedByFormationTemperature) {
  // alpha_s formed above the alpha_gb / alpha_wid 1 % crossing is alpha_gb.
  const Params p = default_params();
  EXPECT_GT(p.nz_gb_above_K, 1150);
  EXPECT_LT(p.nz_gb_above_K, p.beta_transus_K);
  const auto model = make_phase_model("nitzler", p);
  auto hi = one(1, 0, 0, 0), lo = one(1, 0, 0, 0);
  hold(*model, hi, p.nz_gb_above_K + 20, 5, 5);
  hold(*model, lo, p.nz_gb_above_K - 100, 5, 5);
  EXPECT_GT(hi.alpha_gb[0], 0.0);
  EXPECT_EQ(hi.alpha_wid[0], 0.0);
  EXPECT_GT(lo.alpha_wid[0], 0.0);
  EXPECT_EQ(lo.alpha_gb[0], 0.0);
  const auto slow = cool("nitzler", p, 1400, 1, 300);
  EXPECT_GT(slow.alpha_gb, 0.05);
  EXPECT_GT(slow.alpha_wid, slow.alpha_gb);
}

TEST(Nitzler, AhmedRackRegimes) {
  for (double rate : {410.0, 1e3, 1e4, 1e5}) EXPECT_GE(cool("nitzler", default_params(), 1400, rate, 300).alpha_ms, 0.85) << rate;
  double prev = -1;
  for (int i = 0; i <= 25; ++i) {
    const double ms = cool("nitzler", default_params(), 1400, std::pow(10.0, i * 0.2), 300).alpha_ms;
    EXPECT_GE(ms, prev - 1e-12);
    prev = ms;
  }
}
