// The murgau model against physics.md 1.11 and the Ahmed & Rack 1998 regimes.
#include <gtest/gtest.h>

#include <cmath>

#include "solver/kinetics/equilibrium.hpp"
#include "solver/kinetics/jmak.hpp"
#include "tests/solver/kinetics/helpers.hpp"

using namespace lpbf::kinetics;
using namespace lpbf::kinetics::test;

TEST(Murgau, QuenchWithoutDiffusionalKineticsIsKoistinenMarburger) {
  // 1.11 item 4: > 410 K/s from 1300 K, k = 0: X_m(300 K) = 1 - exp(-b 548.15) = 0.9355.
  Params p = default_params();
  p.diffusional = false;
  const auto f = cool("murgau", p, 1300, 1000, 300);
  EXPECT_NEAR(f.alpha_ms, 1 - std::exp(-0.005 * 548.15), 1e-12);
  EXPECT_NEAR(f.beta, std::exp(-0.005 * 548.15), 1e-12);
  EXPECT_EQ(f.alpha_gb + f.alpha_wid, 0.0);
}

TEST(Murgau, FastQuenchApproachesTheKoistinenMarburgerLimit) {
  const double km = 1 - std::exp(-0.005 * 548.15);
  double prev_gap = 1;
  for (double rate : {1e3, 1e4, 1e5, 1e6}) {
    const auto f = cool("murgau", default_params(), 1300, rate, 300);
    const double gap = km - f.alpha_ms;
    EXPECT_GE(gap, -1e-12) << rate;
    EXPECT_LE(gap, prev_gap) << rate;
    prev_gap = gap;
  }
  EXPECT_LT(prev_gap, 1e-4);
}

TEST(Murgau, SlowCoolingGivesEquilibriumDiffusionalAlphaAndNoMartensite) {
  // 1.11 item 5: 1 K/s: X_m = 0, X_gb + X_w ~ X_a,eq(300 K), X_b ~ 0.08-0.10.
  const auto f = cool("murgau", default_params(), 1400, 1, 300);
  EXPECT_EQ(f.alpha_ms, 0.0);
  EXPECT_GE(f.alpha_gb + f.alpha_wid, 0.90);
  EXPECT_LE(f.alpha_gb + f.alpha_wid, 0.92);
  EXPECT_NEAR(f.alpha_gb + f.alpha_wid, alpha_eq_murgau(300), 1e-3);
  EXPECT_GE(f.beta, 0.08);
  EXPECT_LE(f.beta, 0.10);
  // grain-boundary alpha nucleates first near the transus, basket-weave alpha below
  EXPECT_GT(f.alpha_gb, 0.01);
  EXPECT_GT(f.alpha_wid, f.alpha_gb);
}

TEST(Murgau, AhmedRackRegimes) {
  // ti64_microstructure_vs_cooling_rate.csv rows 1-3; physics.md 1.11 item 7.
  for (double rate : {1.0, 5.0, 10.0, 19.0}) EXPECT_EQ(cool("murgau", default_params(), 1400, rate, 300).alpha_ms, 0.0) << rate;
  for (double rate : {410.0, 1e3, 1e4, 1e5}) EXPECT_GE(cool("murgau", default_params(), 1400, rate, 300).alpha_ms, 0.85) << rate;
  for (double rate : {1e4, 1e5}) EXPECT_GE(cool("murgau", default_params(), 1400, rate, 300).alpha_ms, 0.93) << rate;
}

TEST(Murgau, MartensiteNeverDecreasesWithCoolingRate) {
  double prev = -1;
  for (int i = 0; i <= 25; ++i) {
    const double rate = std::pow(10.0, i * 0.2);  // 1 .. 1e5 K/s
    const double ms = cool("murgau", default_params(), 1400, rate, 300).alpha_ms;
    EXPECT_GE(ms, prev - 1e-12) << rate;
    prev = ms;
  }
}

TEST(Murgau, ParabolicDissolutionIsSplitIndependent) {
  // 1.11 item 6: X_w = 0.7, X_b = 0.3 held at 1200 K. Analytic values agree to 1e-10 (the
  // Murgau polynomial cancels ~5e5-sized terms, so X_b,eq itself carries ~1e-11 rounding);
  // splits of the hold agree with each other to 1e-13.
  const auto model = make_phase_model("murgau", default_params());
  const double Xb_eq = 1 - alpha_eq_murgau(1200);
  const double f = 2.2e-31 * std::pow(1200.0, 9.89);
  const double t_star = std::pow(0.3 / (Xb_eq * f), 2);
  EXPECT_NEAR(Xb_eq, 0.6476, 1e-4);
  EXPECT_NEAR(f, 0.6245, 2e-4);
  EXPECT_NEAR(t_star, 0.550, 1e-3);
  const std::pair<double, double> table[] = {{0.01, 0.3027}, {0.5, 0.4145}, {2.0, 0.6458}};
  for (const auto& [t, Xb] : table) {
    const double analytic = Xb_eq * f * std::sqrt(t_star + t);
    EXPECT_NEAR(analytic, Xb, 1e-4);
    auto whole = one(0.3, 0, 0.7, 0);
    hold(*model, whole, 1200, t, 1);
    EXPECT_NEAR(whole.beta[0], analytic, 1e-10) << t;
    for (int steps : {10, 1000}) {
      auto s = one(0.3, 0, 0.7, 0);
      hold(*model, s, 1200, t, steps);
      EXPECT_NEAR(s.beta[0], whole.beta[0], 1e-13) << t << " s in " << steps;
      EXPECT_NEAR(s.alpha_wid[0], whole.alpha_wid[0], 1e-13);
    }
  }
  // t* + t >= t_crit = 1/f^2 = 2.564 s: equilibrium.
  auto s = one(0.3, 0, 0.7, 0);
  hold(*model, s, 1200, 2.1, 7);
  EXPECT_NEAR(s.beta[0], Xb_eq, 1e-10);
}

TEST(Murgau, DissolutionTakesWidmanstattenBeforeGrainBoundaryAlphaAndNeverMartensite) {
  const auto model = make_phase_model("murgau", default_params());
  auto s = one(0.3, 0.3, 0.05, 0.35);
  hold(*model, s, 1250, 0.05, 5);
  EXPECT_EQ(s.alpha_wid[0], 0.0);
  EXPECT_LT(s.alpha_gb[0], 0.3);
  EXPECT_GT(s.alpha_gb[0], 0.0);
  EXPECT_NEAR(s.alpha_ms[0], 0.35, 1e-6);  // only its own slow JMAK decay (~1e-7 here)
}

TEST(Murgau, AboveTransusConventions) {
  // A 1 ms excursion to 1300 K (ramp from 1000 K in 0.5 ms, 0.5 ms hold). decay: alpha'
  // survives; reset: pure beta; dissolve (default): beta f sqrt(t) with f = 2.2e-31 T^9.89,
  // between 0.5 ms at 1300 K and 0.56 ms (the ramp's 5 K sub-steps above 1268 K) at <= 1300 K.
  Params p = default_params();
  const std::vector<double> t = {0, 0.5e-3, 1e-3}, T = {1000, 1300, 1300};
  const auto dissolve = run_history(*make_phase_model("murgau", p), t, T, Initial::alpha_ms).final;
  const double f = 2.2e-31 * std::pow(1300.0, 9.89);
  EXPECT_GE(dissolve.beta, f * std::sqrt(0.5e-3));
  EXPECT_LE(dissolve.beta, f * std::sqrt(0.56e-3));
  EXPECT_NEAR(dissolve.alpha_ms, 1 - dissolve.beta, 1e-15);
  p.above_transus = AboveTransus::decay;
  const auto decay = run_history(*make_phase_model("murgau", p), t, T, Initial::alpha_ms).final;
  EXPECT_GT(decay.alpha_ms, 0.99);
  p.above_transus = AboveTransus::reset;
  const auto reset = run_history(*make_phase_model("murgau", p), t, T, Initial::alpha_ms).final;
  EXPECT_EQ(reset.beta, 1.0);
  EXPECT_EQ(reset.alpha_ms, 0.0);
}

TEST(Murgau, MeltingResetsToBetaAndResolidifiedMaterialStartsAsBeta) {
  const auto model = make_phase_model("murgau", default_params());
  auto s = one(0.1, 0.2, 0.3, 0.4);
  const double T0 = 1800, T1 = 1900;  // crosses the 1878 K solidus
  model->update(s, &T0, &T1, 1e-5, nullptr, 1);
  EXPECT_EQ(s.beta[0], 1.0);
  EXPECT_EQ(s.alpha_ms[0] + s.alpha_gb[0] + s.alpha_wid[0], 0.0);
}

// The in-situ heat treatment of the reference paper (Cummins 2021: powder next to the track at
// ~1025 K): alpha' above Ms decomposes by its JMAK law into alpha_wid + beta (physics.md 1.6(1)),
// then parabolic dissolution turns alpha_wid back into beta while beta lags its parabolic curve
// X_b,eq f sqrt(t). So in a few ms alpha' partly decomposes (exactly the JMAK amount) but the
// product is beta; alpha_wid is kept once the decomposition outruns the dissolution, after
// ~0.6 s with the seconds reading of the table. (The inconsistent public-code form removes all
// alpha' in one step above Ms, which is what makes alpha_wid visible within ms in the paper.)
TEST(Murgau, MartensiteHeatedTo1025KPartlyDecomposes) {
  const double T = 1025.0;
  const double f = (T - 973.15) / 100.0;  // between the 700 C and 800 C rows
  const double k = 0.02460 + f * (0.03053 - 0.02460), n = 1.252 + f * (1.326 - 1.252);
  const double Xb_eq = 1 - alpha_eq_murgau(T);
  const double fd = 2.2e-31 * std::pow(T, 9.89);
  for (TimeUnit unit : {TimeUnit::minutes, TimeUnit::seconds}) {
    Params p = default_params();
    p.decomposition_time_unit = unit;
    const auto model = make_phase_model("murgau", p);
    const double per_unit = unit == TimeUnit::minutes ? 60.0 : 1.0;
    // a few ms: the JMAK amount decomposes, all of it ends as beta
    auto s = one(0, 0, 0, 1);  // fully martensitic powder
    hold(*model, s, T, 5e-3, 50);
    const double decomposed = -std::expm1(-k * std::pow(5e-3 / per_unit, n));
    EXPECT_NEAR(1 - s.alpha_ms[0], decomposed, 1e-9 * decomposed);
    EXPECT_GT(decomposed, 0.0);
    EXPECT_LT(decomposed, 1e-4);
    EXPECT_NEAR(s.beta[0], decomposed, 1e-15);
    EXPECT_EQ(s.alpha_wid[0], 0.0);
    RecordProperty(unit == TimeUnit::minutes ? "decomposed_5ms_minutes" : "decomposed_5ms_seconds",
                   std::to_string(decomposed));
  }
  // seconds reading, 3 s: once the decomposition outruns beta's parabolic growth, alpha_wid is
  // kept. Reference: the continuous limit of the two laws, integrated with fine explicit Euler:
  //   D' = d/dt [1 - exp(-k t^n)],  b' = X_b,eq D' + r,  w' = (1 - X_b,eq) D' - r,
  //   r = (X_b,eq f)^2 / (2 b) (parabolic rate), limited to the inflow while w = 0.
  Params p = default_params();
  p.decomposition_time_unit = TimeUnit::seconds;
  const auto model = make_phase_model("murgau", p);
  auto s = one(0, 0, 0, 1);
  hold(*model, s, T, 3.0, 3000);
  const double c2 = std::pow(Xb_eq * fd, 2);
  double b = 0, w = 0;
  const double h = 1e-6;
  for (double t = 0; t < 3.0 - h / 2; t += h) {
    const double dD = std::exp(-k * std::pow(t, n)) - std::exp(-k * std::pow(t + h, n));
    double r = b > 0 ? c2 / (2 * b) * h : dD;  // beta starts from zero: the first step is all beta
    r = std::min(r, w + (1 - Xb_eq) * dD);
    b += Xb_eq * dD + r;
    w += (1 - Xb_eq) * dD - r;
  }
  EXPECT_NEAR(1 - s.alpha_ms[0], -std::expm1(-k * std::pow(3.0, n)), 1e-9);
  EXPECT_GT(w, 0.01);
  EXPECT_NEAR(s.alpha_wid[0], w, 0.02 * w);
  EXPECT_NEAR(s.beta[0], b, 0.02 * w);
}

TEST(Murgau, IsothermalHoldDoesNotDependOnTheStep) {
  // Both alpha_gb and alpha_wid grow in these holds: the sequential split is refined until its
  // error estimate is below 2e-7 per second of hold, so a 20 s hold in 2, 20 or 2000 calls
  // agrees with 20000 calls to 1e-5 in each phase.
  const auto model = make_phase_model("murgau", default_params());
  for (double T : {900.0, 1000.0, 1100.0, 1200.0}) {
    PhaseState ref = one(1, 0, 0, 0);
    hold(*model, ref, T, 20, 20000);
    EXPECT_GT(ref.alpha_wid[0], 0.04) << T;
    EXPECT_GT(ref.alpha_gb[0], 0.005) << T;
    for (int steps : {2, 20, 2000}) {
      auto s = one(1, 0, 0, 0);
      hold(*model, s, T, 20, steps);
      EXPECT_NEAR(s.alpha_gb[0], ref.alpha_gb[0], 1e-5) << T << " K in " << steps;
      EXPECT_NEAR(s.alpha_wid[0], ref.alpha_wid[0], 1e-5) << T << " K in " << steps;
    }
  }
}

TEST(Murgau, AlphaSplitOptions) {
  // parallel (reference code) may overshoot X_a,eq * A by one increment; sequential never does.
  Params p = default_params();
  for (AlphaSplit split : {AlphaSplit::sequential, AlphaSplit::parallel}) {
    p.alpha_split = split;
    const auto model = make_phase_model("murgau", p);
    auto s = one(1, 0, 0, 0);
    hold(*model, s, 1100, 200, 4);
    const double eq = alpha_eq_murgau(1100);
    if (split == AlphaSplit::sequential) {
      EXPECT_LE(s.alpha_gb[0] + s.alpha_wid[0], eq + 1e-12);
    }
    EXPECT_GT(s.alpha_gb[0] + s.alpha_wid[0], 0.9 * eq);
  }
}
