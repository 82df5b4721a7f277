// JMAK with fictitious-time additivity (physics.md 1.3) and the fitted nose curves against the
// TTT-derived n(T), k(T) table of data/.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <vector>
#include <sstream>
#include <string>

#include "solver/kinetics/jmak.hpp"
#include "solver/kinetics/kinetics.hpp"

using namespace lpbf::kinetics;

namespace {

// physics.md 1.3 worked example: n = 1.25, t_50 = 10 s, X_eq = 0.8, X_avail = 1.
const JmakRate kWorked = jmak_rate(std::log(std::log(2.0) / std::pow(10.0, 1.25)), 1.25);
constexpr double kXeq = 0.8;

double step_hold(double total, double dt) {
  double X = 0;
  const int n = static_cast<int>(std::lround(total / dt));
  for (int i = 0; i < n; ++i) {
    const double L = -std::log1p(-X / kXeq);
    X = kXeq * -std::expm1(-(L + jmak_delta_L(L, kWorked, dt)));
  }
  return X;
}

}  // namespace

TEST(Jmak, WorkedIsothermalNumbers) {
  EXPECT_NEAR(std::exp(kWorked.ln_k), 0.038979, 1e-6);
  const std::pair<double, double> table[] = {{1, 0.03058}, {5, 0.2022}, {10, 0.4000}, {20, 0.6461}, {100, 0.80000}};
  for (const auto& [t, X] : table) EXPECT_NEAR(step_hold(t, t), X, 6e-5) << t;
}

TEST(Jmak, FictitiousTimeIsExactForAnyStep) {
  // physics.md 1.11 item 1: X(20 s) = 0.646143 for dt = 10 s, 1 s and 0.01 s alike.
  const double exact = kXeq * (1 - std::exp(-std::exp(kWorked.ln_k) * std::pow(20.0, 1.25)));
  for (double dt : {10.0, 1.0, 0.01}) {
    EXPECT_NEAR(step_hold(20.0, dt), 0.646143, 5e-7) << dt;
    EXPECT_NEAR(step_hold(20.0, dt), exact, 1e-12) << dt;
  }
}

TEST(Jmak, TinyStepsKeepRelativePrecision) {
  // An SPH step is ~1e-7 s against seconds of transformation: the increment must not vanish.
  const double L = 0.3, dt = 1e-7;
  const double t_star = std::pow(L / std::exp(kWorked.ln_k), 1 / kWorked.n);
  const double expected = kWorked.n * L / t_star * dt;  // dL/dt * dt to first order
  EXPECT_NEAR(jmak_delta_L(L, kWorked, dt) / expected, 1.0, 1e-6);
}

// The fitted nose curves against data/ti64_jmak_n_k_derived_from_ttt.csv (t_1%, t_50%
// on a 10 C grid from the same digitisation), rows flagged "ok" (away from the transus and the
// axis edge). The digitised alpha_wid 1 % curve has a shoulder at 830-860 C that a smooth
// five-parameter C-curve does not follow (0.29 decade there, the fit's largest core deviation);
// elsewhere the fit is within ~0.1 decade (data: +-0.05 decade digitisation scatter). Bounds:
// RMS <= 0.12 decade per curve, no row beyond 0.3 decade.
TEST(Jmak, NoseCurvesReproduceTheDerivedTttTable) {
  const Params p = default_params();
  std::ifstream in(std::string(LPBF_DATA_DIR) + "/ti64_jmak_n_k_derived_from_ttt.csv");
  ASSERT_TRUE(in) << "shared data missing";
  std::string line;
  std::getline(in, line);
  std::map<std::string, std::pair<double, int>> sq;  // curve -> (sum of squares, rows)
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<std::string> c;
    for (std::string cell; std::getline(ss, cell, ',');) c.push_back(cell);
    if (c.size() < 9 || c[8] != "ok") continue;
    const std::string& phase = c[0];
    const NoseCurve& nose = phase == "alpha_gb" ? p.nose_gb : p.nose_wid;
    const double T = std::stod(c[2]);
    ASSERT_TRUE(nose_active(nose, T, p.beta_transus_K)) << phase << " " << T;
    const double d1 = (nose_ln_t1(nose, T) - std::log(std::stod(c[3]))) / std::log(10.0);
    const double d50 = (nose_ln_t50(nose, T) - std::log(std::stod(c[4]))) / std::log(10.0);
    EXPECT_LT(std::abs(d1), 0.3) << phase << " " << c[1] << " C, 1 %";
    EXPECT_LT(std::abs(d50), 0.3) << phase << " " << c[1] << " C, 50 %";
    for (const auto& [key, d] : {std::pair{phase + " 1%", d1}, std::pair{phase + " 50%", d50}}) {
      sq[key].first += d * d;
      sq[key].second += 1;
    }
  }
  ASSERT_EQ(sq.size(), 4u);
  for (const auto& [key, v] : sq) {
    EXPECT_GT(v.second, 25) << key;
    const double rms = std::sqrt(v.first / v.second);
    EXPECT_LT(rms, 0.12) << key;
    RecordProperty("rms_decades " + key, std::to_string(rms));
  }
}

TEST(Jmak, NoseRateIsTheTwoPointFormula) {
  // alpha_wid at 700 C in the data README: n = 2.250, k = 1.25e-2 from t1 = 0.96 s, t50 = 6.0 s.
  const Params p = default_params();
  const double T = 973.15;
  const JmakRate r = nose_rate(p.nose_wid, T);
  const double t1 = std::exp(nose_ln_t1(p.nose_wid, T)), t50 = std::exp(nose_ln_t50(p.nose_wid, T));
  EXPECT_NEAR(1 - std::exp(-std::exp(r.ln_k) * std::pow(t1, r.n)), 0.01, 1e-12);
  EXPECT_NEAR(1 - std::exp(-std::exp(r.ln_k) * std::pow(t50, r.n)), 0.5, 1e-12);
  EXPECT_NEAR(r.n, 2.25, 0.35);
  EXPECT_NEAR(std::log10(std::exp(r.ln_k)), std::log10(1.25e-2), 0.4);
}
