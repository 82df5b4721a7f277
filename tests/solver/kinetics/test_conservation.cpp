// Hard cases for both models and every option: fractions stay in [0, 1] and sum to 1 after
// every batch update; results converge as the caller's step shrinks on a laser-like history.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <string>

#include "tests/solver/kinetics/helpers.hpp"

using namespace lpbf::kinetics;
using namespace lpbf::kinetics::test;

namespace {

// Every above_transus convention with every equilibrium (mask / 4 and mask % 3 cover all pairs).
std::vector<Params> variants() {
  std::vector<Params> out;
  for (int mask = 0; mask < 12; ++mask) {
    Params p = default_params();
    if (mask & 1) p.alpha_split = AlphaSplit::parallel;
    if (mask & 2) p.decomposition_time_unit = TimeUnit::seconds;
    p.above_transus = mask / 4 == 0 ? AboveTransus::dissolve : mask / 4 == 1 ? AboveTransus::decay : AboveTransus::reset;
    p.equilibrium = mask % 3 == 0 ? Equilibrium::murgau : mask % 3 == 1 ? Equilibrium::kelly : Equilibrium::nitzler;
    out.push_back(p);
  }
  return out;
}

// Laser-like pulse: 300 K -> peak -> 300 K within `duration` (smooth, peak at 30 %).
double pulse(double t, double duration, double peak) {
  const double x = t / duration;
  const double shape = x < 0.3 ? std::sin(M_PI / 2 * x / 0.3) : std::exp(-std::pow((x - 0.3) / 0.25, 2) * 2.5);
  return 300 + (peak - 300) * std::max(shape, 0.0) * (x <= 1.0 ? 1.0 : 0.0);
}

Fractions run_pulse(const PhaseModel& m, int steps, double peak, double duration, Initial init) {
  std::vector<double> t, T;
  for (int i = 0; i <= steps; ++i) {
    t.push_back(duration * i / steps);
    T.push_back(pulse(t.back(), duration, peak));
  }
  return run_history(m, t, T, init).final;
}

}  // namespace

TEST(Conservation, FractionsBoundedAndSumToOneAfterEveryUpdate) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> Tdist(250, 2100), u(0, 1), logdt(-8, -1);
  const std::size_t n = 256;
  for (const auto& p : variants())
    for (const char* name : {"murgau", "nitzler"}) {
      const auto model = make_phase_model(name, p);
      PhaseState s;
      s.resize(n, Initial::alpha_ms);
      for (std::size_t i = 0; i < n; i += 2) s.set(i, Initial::beta);
      std::vector<double> T0(n), T1(n);
      for (auto& T : T0) T = Tdist(rng);
      std::vector<std::uint32_t> idx(n / 2);
      for (std::size_t j = 0; j < idx.size(); ++j) idx[j] = static_cast<std::uint32_t>(2 * j + 1);
      for (int step = 0; step < 40; ++step) {
        for (std::size_t i = 0; i < n; ++i) {
          // mix of jumps (up to 1800 K), small steps and holds
          const double r = u(rng);
          T1[i] = r < 0.2 ? Tdist(rng) : r < 0.4 ? T0[i] : std::clamp(T0[i] + (u(rng) - 0.6) * 40, 250.0, 2100.0);
        }
        const double dt = std::pow(10.0, logdt(rng));
        if (step % 3 == 0)
          model->update(s, T0.data(), T1.data(), dt, idx.data(), idx.size());
        else
          model->update(s, T0.data(), T1.data(), dt, nullptr, n);
        for (std::size_t i = 0; i < n; ++i) {
          for (double x : {s.beta[i], s.alpha_gb[i], s.alpha_wid[i], s.alpha_ms[i]}) {
            ASSERT_GE(x, 0.0) << name << " particle " << i << " step " << step;
            ASSERT_LE(x, 1.0) << name << " particle " << i << " step " << step;
          }
          ASSERT_NEAR(sum_of(s, i), 1.0, 1e-12) << name << " particle " << i << " step " << step;
          ASSERT_TRUE(std::isfinite(s.cooling_rate_K_per_s[i]));
        }
        if (step % 3 == 0)
          for (auto j : idx) T0[j] = T1[j];
        else
          T0 = T1;
      }
    }
}

namespace {

// The vectorised fast path of murgau (murgau_kernel.hpp) against the scalar path, on SPH-like
// steps (dt 1e-7..1e-5 s, |dT| up to 6 K, an index list) from mixed states (`pure_beta_share`
// of them pure beta) at T in [T_lo, T_hi]: the same equations, so the same fractions up to the
// series truncations (< 1e-9 relative) and the few-ulp exp/log. Returns the worst difference.
double kernel_vs_scalar(AboveTransus mode, double T_lo, double T_hi, double pure_beta_share) {
  Params vec = default_params();
  vec.above_transus = mode;
  Params scalar = vec;
  scalar.vector_kernel = false;
  const auto mv = make_phase_model("murgau", vec), ms = make_phase_model("murgau", scalar);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> Tdist(T_lo, T_hi), u(0, 1);
  const std::size_t n = 4096;
  PhaseState a;
  a.resize(n, Initial::beta);
  for (std::size_t i = 0; i < n; ++i) {
    a.cooling_rate_K_per_s[i] = std::pow(10.0, 6 * u(rng));
    if (u(rng) < pure_beta_share) continue;
    const double gb = 0.05 * u(rng), w = 0.4 * u(rng), m = i % 3 ? 0.0 : 0.3 * u(rng);
    a.alpha_gb[i] = gb;
    a.alpha_wid[i] = w;
    a.alpha_ms[i] = m;
    a.alpha_ms_at_decomp_start[i] = m;
    a.beta[i] = 1 - gb - w - m;
  }
  PhaseState b = a;
  std::vector<double> T0(n), T1(n);
  for (auto& T : T0) T = Tdist(rng);
  std::vector<std::uint32_t> idx;
  for (std::uint32_t i = 0; i < n; i += 3) idx.push_back(i);
  double worst = 0;
  for (int step = 0; step < 30; ++step) {
    for (std::size_t i = 0; i < n; ++i) T1[i] = T0[i] + (u(rng) - 0.7) * 8.5;
    const double dt = std::pow(10.0, -7 + 2 * u(rng));
    const std::uint32_t* list = step % 2 ? idx.data() : nullptr;
    const std::size_t count = step % 2 ? idx.size() : n;
    mv->update(a, T0.data(), T1.data(), dt, list, count);
    ms->update(b, T0.data(), T1.data(), dt, list, count);
    for (std::size_t i = 0; i < n; ++i) {
      for (auto [x, y] : {std::pair{a.beta[i], b.beta[i]}, std::pair{a.alpha_gb[i], b.alpha_gb[i]},
                          std::pair{a.alpha_wid[i], b.alpha_wid[i]}, std::pair{a.alpha_ms[i], b.alpha_ms[i]},
                          std::pair{a.alpha_ms_at_decomp_start[i], b.alpha_ms_at_decomp_start[i]}})
        worst = std::max(worst, std::abs(x - y));
      EXPECT_NEAR(a.cooling_rate_K_per_s[i], b.cooling_rate_K_per_s[i], 1e-9 * std::abs(b.cooling_rate_K_per_s[i]) + 1e-9);
    }
    if (step % 2)
      for (auto i : idx) T0[i] = T1[i];
    else
      T0 = T1;
  }
  return worst;
}

}  // namespace

TEST(Conservation, MurgauVectorKernelMatchesTheScalarPath) {
  // every temperature, and the band around the transus (1268 K; the Murgau equilibrium reaches 0
  // at 1271.6 K) where dissolve and reset differ from the cooling branch the kernel computes
  for (AboveTransus mode : {AboveTransus::dissolve, AboveTransus::decay, AboveTransus::reset}) {
    const double all = kernel_vs_scalar(mode, 300, 1950, 0.0);
    const double band = kernel_vs_scalar(mode, 1255, 1290, 0.5);
    EXPECT_LT(all, 1e-12) << static_cast<int>(mode);
    EXPECT_LT(band, 1e-12) << static_cast<int>(mode);
    RecordProperty("worst_abs_difference_" + std::to_string(static_cast<int>(mode)), std::to_string(std::max(all, band)));
  }
}

TEST(Conservation, NonFiniteTemperatureGivesNonFiniteFractionsNotGarbage) {
  const auto model = make_phase_model("murgau", default_params());
  auto s = one(1, 0, 0, 0);
  const double T0 = 1000, T1 = std::nan("");
  model->update(s, &T0, &T1, 1e-6, nullptr, 1);
  EXPECT_TRUE(std::isnan(s.beta[0]));
}

TEST(Conservation, BadStepIsRejected) {
  const auto model = make_phase_model("nitzler", default_params());
  auto s = one(1, 0, 0, 0);
  const double T = 1000;
  EXPECT_THROW(model->update(s, &T, &T, 0.0, nullptr, 1), std::invalid_argument);
}

// Issue 2: laser-like history 300 -> 2000 -> 300 K within 1 ms (melts: beta, then alpha'), a
// sub-solidus 1 ms pulse to 1250 K on martensite (decomposition and dissolution paths) and a
// slower 1 s pulse to 1500 K from beta (diffusional growth while cooling at ~2000 K/s): the final
// fractions converge as the caller's step shrinks. The 1 ms melt pulse is converged to ~2e-7 at
// every step (its diffusional alpha is ~1e-6), so below a 1e-6 floor only the bound is checked.
TEST(Convergence, LaserLikeHistoryConvergesWithTheCallerStep) {
  struct Case {
    double peak, duration;
    Initial init;
  };
  const Case cases[] = {{2000, 1e-3, Initial::beta}, {1250, 1e-3, Initial::alpha_ms}, {1500, 1.0, Initial::beta}};
  for (const char* name : {"murgau", "nitzler"})
    for (const auto& c : cases) {
      const auto model = make_phase_model(name, default_params());
      const auto ref = run_pulse(*model, 20000, c.peak, c.duration, c.init);
      double prev = 1e9;
      for (int steps : {20, 200, 2000}) {
        const auto f = run_pulse(*model, steps, c.peak, c.duration, c.init);
        const double err = std::abs(f.alpha_ms - ref.alpha_ms) + std::abs(f.alpha_wid - ref.alpha_wid) +
                           std::abs(f.alpha_gb - ref.alpha_gb) + std::abs(f.beta - ref.beta);
        EXPECT_LE(err, std::max(prev, 1e-6)) << name << " peak " << c.peak << " steps " << steps;
        prev = err;
      }
      EXPECT_LT(prev, 1e-4) << name << " peak " << c.peak;
      if (c.peak > 1900) {
        EXPECT_GT(ref.alpha_ms, 0.85) << name;  // ~1e6 K/s through Ms
      }
    }
}
