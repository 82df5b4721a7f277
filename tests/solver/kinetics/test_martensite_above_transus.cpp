// alpha' at and above the beta transus (physics.md 1.6): the default kinetics.above_transus =
// dissolve sends alpha' (like alpha_wid, alpha_gb) to beta by the Kelly & Kampe parabolic law,
// X_b = f sqrt(t), f = 2.2e-31 T^9.89 s^-1/2 (T in K), complete at t_crit = f^-2; decay
// (alpha' decomposes by its tempering JMAK table) and reset (pure beta) stay as options.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "solver/kinetics/equilibrium.hpp"
#include "tests/solver/kinetics/helpers.hpp"

using namespace lpbf::kinetics;
using namespace lpbf::kinetics::test;

namespace {

// Kelly & Kampe 2004 as quoted in physics.md 1.6 (2), written out here independently of the model.
double f_diss(double T_K) { return 2.2e-31 * std::pow(T_K, 9.89); }

Params with(AboveTransus mode) {
  Params p = default_params();
  p.above_transus = mode;
  return p;
}

// Constant-rate cooling with every step's fractions checked: each in [0, 1], sum 1 to 1e-12.
Fractions cool_checked(std::string_view model_name, const Params& p, double from_K, double rate, double to_K,
                       Initial init) {
  const auto model = make_phase_model(model_name, p);
  const auto h = constant_rate_history(from_K, rate, to_K, 1.0);
  double worst_sum = 0, lowest = 0, highest = 1;
  const auto r = run_history(*model, h.t_s, h.T_K, init, [&](double, double, const PhaseState& s) {
    worst_sum = std::max(worst_sum, std::abs(sum_of(s, 0) - 1.0));
    for (double x : {s.beta[0], s.alpha_gb[0], s.alpha_wid[0], s.alpha_ms[0]}) {
      lowest = std::min(lowest, x);
      highest = std::max(highest, x);
    }
  });
  EXPECT_LE(worst_sum, 1e-12) << model_name << " from " << from_K << " at " << rate;
  EXPECT_GE(lowest, 0.0);
  EXPECT_LE(highest, 1.0);
  return r.final;
}

}  // namespace

// The regime test: 1300 K and 1400 K at 1 ... 1e4 K/s, both models, both initial states,
// default options. Diffusional alpha + beta at 1 K/s, martensite at 1e4 K/s (Ahmed & Rack 1998),
// alpha' never falls as the rate rises.
TEST(MartensiteAboveTransus, ConstantRateCoolingGivesTheAhmedRackRegimesFromAboveTheTransus) {
  const double rates[] = {1, 10, 100, 410, 1000, 1e4};
  for (const char* name : {"murgau", "nitzler"})
    for (Initial init : {Initial::alpha_ms, Initial::beta})
      for (double from : {1300.0, 1400.0}) {
        const std::string what = std::string(name) + (init == Initial::beta ? " beta" : " alpha_ms") + " from " +
                                 std::to_string(static_cast<int>(from)) + " K";
        double prev = -1;
        for (double rate : rates) {
          const auto f = cool_checked(name, default_params(), from, rate, 300, init);
          if (rate == 1) {
            EXPECT_LE(f.alpha_ms, 0.05) << what;
            EXPECT_GE(f.alpha_gb + f.alpha_wid, 0.8) << what;
          }
          if (rate >= 1e4) {
            EXPECT_GE(f.alpha_ms, 0.8) << what;
          }
          EXPECT_GE(f.alpha_ms, prev - 1e-12) << what << " at " << rate << " K/s";
          prev = f.alpha_ms;
        }
      }
}

// t_crit(1300 K) = f^-2 = 0.526 s: after 1 s the state is beta, in the scalar path and in the
// batch path (OpenMP over 5000 particles, blocked vector kernel, index list), split or not.
TEST(MartensiteAboveTransus, OneSecondAt1300KTurnsMartensiteIntoBeta) {
  ASSERT_LT(1.0 / std::pow(f_diss(1300), 2), 1.0);
  Params scalar = default_params();
  scalar.vector_kernel = false;
  for (int steps : {1, 7, 1000}) {
    auto s = one(0, 0, 0, 1);
    hold(*make_phase_model("murgau", scalar), s, 1300, 1.0, steps);
    EXPECT_GE(s.beta[0], 0.99) << steps;
    EXPECT_EQ(s.beta[0], 1.0) << steps;  // past t_crit X_b = X_b,eq exactly
    EXPECT_EQ(s.alpha_ms_at_decomp_start[0], 0.0);
  }
  const auto batch = make_phase_model("murgau", default_params());
  const std::size_t n = 5000;
  PhaseState s;
  s.resize(n, Initial::alpha_ms);
  std::vector<std::uint32_t> idx;
  for (std::uint32_t i = 0; i < n; i += 2) idx.push_back(i);
  const std::vector<double> T(n, 1300.0);
  for (int k = 0; k < 20; ++k) batch->update(s, T.data(), T.data(), 5e-2, idx.data(), idx.size());
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(s.alpha_ms[i], i % 2 ? 1.0 : 0.0) << i;  // only the listed ones
  for (int k = 0; k < 200; ++k) batch->update(s, T.data(), T.data(), 5e-3, nullptr, n);
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_GE(s.beta[i], 0.99) << i;
    ASSERT_EQ(s.beta[i], 1.0) << i;
    ASSERT_EQ(s.alpha_ms[i], 0.0) << i;
  }
}

// A few ms above the transus, as beside a melt pool, keeps most alpha': from alpha' = 1 the
// beta is f sqrt(t) (0.938 / 0.903 alpha' left after 2 / 5 ms at 1300 K, 0.872 / 0.797 at
// 1400 K); from the as-built quench state (KM at 300 K, beta 0.0645) the clock starts at
// t* = (0.0645 / f)^2. Exact for any split of the hold.
TEST(MartensiteAboveTransus, MillisecondExcursionKeepsTheParabolicFraction) {
  const auto model = make_phase_model("murgau", default_params());
  const double beta0 = std::exp(-0.005 * 548.15);  // KM b = 0.005, Ms - 300 K
  for (double T : {1300.0, 1400.0})
    for (double t : {2e-3, 5e-3}) {
      const double f = f_diss(T);
      const double from_one = 1 - f * std::sqrt(t);
      const double from_quench = 1 - f * std::sqrt(std::pow(beta0 / f, 2) + t);
      for (int steps : {1, 10, 1000}) {
        auto a = one(0, 0, 0, 1);
        hold(*model, a, T, t, steps);
        EXPECT_NEAR(a.alpha_ms[0], from_one, 1e-12) << T << " K " << t << " s in " << steps;
        EXPECT_NEAR(a.beta[0], 1 - from_one, 1e-12);
        EXPECT_NEAR(a.alpha_ms_at_decomp_start[0], a.alpha_ms[0], 1e-15);  // untempered: still X_m = X_m0
        auto q = one(beta0, 0, 0, 1 - beta0);
        hold(*model, q, T, t, steps);
        EXPECT_NEAR(q.alpha_ms[0], from_quench, 1e-12) << T << " K " << t << " s in " << steps;
      }
      RecordProperty("alpha_ms_left_" + std::to_string(static_cast<int>(T)) + "K_" +
                         std::to_string(static_cast<int>(t * 1e3)) + "ms",
                     std::to_string(from_one));
    }
  EXPECT_NEAR(1 - f_diss(1300) * std::sqrt(2e-3), 0.938, 5e-4);
  EXPECT_NEAR(1 - f_diss(1300) * std::sqrt(5e-3), 0.903, 5e-4);
  EXPECT_NEAR(1 - f_diss(1400) * std::sqrt(2e-3), 0.872, 5e-4);
  EXPECT_NEAR(1 - f_diss(1400) * std::sqrt(5e-3), 0.797, 5e-4);
}

// alpha' goes first (finest, least stable alpha), then alpha_wid, then alpha_gb; what leaves goes
// to beta.
TEST(MartensiteAboveTransus, DissolutionTakesMartensiteThenWidmanstattenThenGrainBoundaryAlpha) {
  const auto model = make_phase_model("murgau", default_params());
  const double T = 1300, f = f_diss(T);
  auto s = one(0.1, 0.2, 0.2, 0.5);
  const double t = 0.05;  // beta to f sqrt((0.1/f)^2 + t) = 0.328: all from alpha'
  hold(*model, s, T, t, 5);
  const double b = f * std::sqrt(std::pow(0.1 / f, 2) + t);
  EXPECT_NEAR(s.beta[0], b, 1e-12);
  EXPECT_NEAR(s.alpha_ms[0], 0.5 - (b - 0.1), 1e-12);
  EXPECT_EQ(s.alpha_wid[0], 0.2);
  EXPECT_EQ(s.alpha_gb[0], 0.2);
  hold(*model, s, T, 0.15, 3);  // total 0.2 s: beta 0.623, alpha' gone, alpha_wid partly
  const double b2 = f * std::sqrt(std::pow(0.1 / f, 2) + 0.2);
  ASSERT_GT(b2, 0.6);
  ASSERT_LT(b2, 0.8);
  EXPECT_EQ(s.alpha_ms[0], 0.0);
  EXPECT_NEAR(s.alpha_wid[0], 0.2 - (b2 - 0.6), 1e-12);
  EXPECT_EQ(s.alpha_gb[0], 0.2);
  EXPECT_NEAR(sum_of(s, 0), 1.0, 1e-15);
}

// X_m0 after a partial dissolution: the alpha' that is left keeps its tempering progress, so
// back below the transus its decomposition continues on the same JMAK curve,
// X_m(t1 + t2) = X_m,after exp(-k ((t1 + t2)^n - t1^n)), not on one advanced by the dissolved share.
TEST(MartensiteAboveTransus, PartialDissolutionKeepsTheDecompositionProgressOfTheRest) {
  Params p = default_params();
  p.decomposition_time_unit = TimeUnit::seconds;  // tempering within seconds; the logic is unit-free
  const auto model = make_phase_model("murgau", p);
  const double Tt = 1025.0;  // between the 700 C and 800 C table rows
  const double w = (Tt - 973.15) / 100.0;
  const double k = 0.02460 + w * (0.03053 - 0.02460), n = 1.252 + w * (1.326 - 1.252);
  const double Xb_eq = 1 - alpha_eq_murgau(Tt);
  const double t1 = 5.0, t2 = 5.0;

  auto s = one(0, 0, 0, 1);
  hold(*model, s, Tt, t1, 500);
  const double m1 = std::exp(-k * std::pow(t1, n));
  ASSERT_NEAR(s.alpha_ms[0], m1, 1e-9);
  ASSERT_EQ(s.alpha_ms_at_decomp_start[0], 1.0);
  const double b1 = s.beta[0];

  hold(*model, s, 1300, 2e-3, 4);  // a melt-pool-side excursion
  const double f = f_diss(1300);
  const double m2 = m1 - (f * std::sqrt(std::pow(b1 / f, 2) + 2e-3) - b1);
  ASSERT_GT(m2, 0.5 * m1);
  EXPECT_NEAR(s.alpha_ms[0], m2, 1e-12);
  EXPECT_NEAR(s.alpha_ms_at_decomp_start[0], m2 / m1, 1e-12);  // progress X_m / X_m0 unchanged

  hold(*model, s, Tt, t2, 500);
  ASSERT_LT(s.beta[0], Xb_eq);  // stayed on the recovery (decomposition) branch throughout
  const double m3 = m2 * std::exp(-k * (std::pow(t1 + t2, n) - std::pow(t1, n)));
  EXPECT_NEAR(s.alpha_ms[0], m3, 1e-9);
  // with X_m0 left at 1 the clock would restart at t* where exp(-k t*^n) = m2, later on the curve
  // (n > 1: faster decomposition)
  const double t_wrong = std::pow(-std::log(m2) / k, 1 / n);
  const double m3_wrong = m2 * std::exp(-k * (std::pow(t_wrong + t2, n) - std::pow(t_wrong, n)));
  ASSERT_GT(std::abs(m3 - m3_wrong), 1e-4);
  EXPECT_NEAR(sum_of(s, 0), 1.0, 1e-15);
}

// The two other conventions keep their results: decay (alpha' decays only by the tempering table,
// extrapolated above the transus) leaves 0.666 / 0.570 after 1 K/s cooling from 1300 / 1400 K;
// reset, like dissolve, none.
TEST(MartensiteAboveTransus, DecayAndResetOptionsKeepTheirResults) {
  const auto decay_1300 = cool_checked("murgau", with(AboveTransus::decay), 1300, 1, 300, Initial::alpha_ms);
  const auto decay_1400 = cool_checked("murgau", with(AboveTransus::decay), 1400, 1, 300, Initial::alpha_ms);
  EXPECT_NEAR(decay_1300.alpha_ms, 0.6661, 1e-3);
  EXPECT_NEAR(decay_1400.alpha_ms, 0.5701, 1e-3);
  for (double from : {1300.0, 1400.0}) {
    EXPECT_LT(cool_checked("murgau", with(AboveTransus::reset), from, 1, 300, Initial::alpha_ms).alpha_ms, 0.001);
    EXPECT_LT(cool_checked("murgau", with(AboveTransus::dissolve), from, 1, 300, Initial::alpha_ms).alpha_ms, 0.001);
  }
  // a 2 ms hold at 1300 K: decay keeps almost all alpha', dissolve the parabolic share, reset none
  for (AboveTransus mode : {AboveTransus::decay, AboveTransus::dissolve, AboveTransus::reset}) {
    auto s = one(0, 0, 0, 1);
    hold(*make_phase_model("murgau", with(mode)), s, 1300, 2e-3, 2);
    const double expect = mode == AboveTransus::decay ? 1.0 : mode == AboveTransus::reset ? 0.0 : 1 - f_diss(1300) * std::sqrt(2e-3);
    EXPECT_NEAR(s.alpha_ms[0], expect, mode == AboveTransus::decay ? 1e-3 : 1e-12);
  }
}

TEST(MartensiteAboveTransus, SceneKeyNamesTheThreeConventions) {
  using lpbf::io::load_scene_string;
  EXPECT_EQ(params_from_scene(load_scene_string("", "t.toml")).above_transus, AboveTransus::dissolve);
  const std::pair<const char*, AboveTransus> names[] = {
      {"dissolve", AboveTransus::dissolve}, {"decay", AboveTransus::decay}, {"reset", AboveTransus::reset}};
  for (const auto& [text, mode] : names)
    EXPECT_EQ(params_from_scene(load_scene_string(std::string("[kinetics]\nabove_transus = \"") + text + "\"\n", "t.toml"))
                  .above_transus,
              mode);
  EXPECT_THROW(load_scene_string("[kinetics]\nabove_transus = \"melt\"\n", "t.toml"), lpbf::Error);
}
