#pragma once
// JMAK (Avrami) kinetics with fictitious-time additivity (physics.md 1.3) and the
// parametrised TTT nose curves that give k(T), n(T) for alpha_gb and alpha_wid.
//
// Progress is carried as L = -ln(1 - Y), Y the normalised fraction: isothermally
// L(t) = k t^n. A step maps L to its fictitious time t* = (L/k)^(1/n), adds dt and returns
// the increase of L. At constant T this reproduces the isothermal curve for any dt.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "solver/kinetics/kinetics.hpp"

namespace lpbf::kinetics {

// ln(ln(1 - 0.01) / ln(1 - 0.5)) and ln(-ln(1 - 0.01)): the two-point formula constants.
inline constexpr double kLnRatio1To50 = -4.2336363061949145;  // ln(0.0145004)
inline constexpr double kLnMinusLn099 = -4.600149226776579;   // ln(0.01005034)

struct JmakRate {
  double ln_k = 0;   // ln of k [ln(time^-n)]
  double n = 1;      // Avrami exponent
  double inv_n = 1;  // 1 / n
};

inline JmakRate jmak_rate(double ln_k, double n) { return {ln_k, n, 1.0 / n}; }

// 1 - exp(-x) for x >= 0; the series below 1e-4 (error < x^4/24) saves the expm1 call that
// SPH-sized increments would otherwise pay.
inline double one_minus_exp_neg(double x) {
  return x < 1e-4 ? x * (1.0 - 0.5 * x * (1.0 - x / 3.0)) : -std::expm1(-x);
}

// Increase of L over a step h for L(t) = k t^n, given ln L and ln h: L ((1 + u)^n - 1) with
// u = h / t*, t* = (L/k)^(1/n). For u < 1e-3 (SPH steps against seconds of transformation)
// the binomial series to u^3 is used (relative error < u^3); otherwise log1p/expm1, which keep
// full relative precision for increments far below L.
inline double jmak_delta_L(double L, double ln_L, JmakRate r, double ln_h) {
  if (!(L > 0)) return std::exp(r.ln_k + r.n * ln_h);
  const double ln_u = ln_h - (ln_L - r.ln_k) * r.inv_n;
  if (ln_u > 30) return std::exp(r.ln_k + r.n * ln_h) - L;  // t* negligible against h
  const double u = std::exp(ln_u);
  if (u < 1e-3) return L * r.n * u * (1.0 + 0.5 * (r.n - 1.0) * u * (1.0 + (r.n - 2.0) * u / 3.0));
  return L * std::expm1(r.n * std::log1p(u));
}

inline double jmak_delta_L(double L, JmakRate r, double dt) {
  if (dt <= 0) return 0.0;
  return jmak_delta_L(L, L > 0 ? std::log(L) : 0.0, r, std::log(dt));
}

// Bounds of the Avrami exponent derived from two TTT curves: where the 1 % and 50 % curves
// come close the two-point formula diverges; the clamp keeps the rate law well defined.
inline constexpr double kNoseMinN = 0.3;
inline constexpr double kNoseMaxN = 5.0;

// ln t_f(T) of one iso-fraction curve of a NoseCurve (see kinetics.hpp), T < T_top_K.
inline double nose_ln_time(double T_K, double T_top_K, double ln_t0, double Q_K, double B_K3, double p) {
  const double under = T_top_K - T_K;
  return ln_t0 + Q_K / T_K + B_K3 / (T_K * under * under) - p * std::log(under);
}

// Whether the nose's kinetics are active at T (below both curves' T_top and the transus,
// above T_min).
inline bool nose_active(const NoseCurve& c, double T_K, double transus_K) {
  return T_K >= c.T_min_K && T_K < std::min({c.T_top_1pct_K, c.T_top_50pct_K, transus_K});
}

inline double nose_ln_t1(const NoseCurve& c, double T_K) {
  return nose_ln_time(T_K, c.T_top_1pct_K, c.ln_t0_1pct, c.Q_1pct_K, c.B_1pct_K3, c.p_1pct);
}
inline double nose_ln_t50(const NoseCurve& c, double T_K) {
  return nose_ln_time(T_K, c.T_top_50pct_K, c.ln_t0_50pct, c.Q_50pct_K, c.B_50pct_K3, c.p_50pct);
}

// n(T), ln k(T) from the 1 % and 50 % times (physics.md 1.3): n = ln(0.0145)/ln(t1/t50),
// k = -ln(0.99)/t1^n. Only valid where nose_active().
inline JmakRate nose_rate(const NoseCurve& c, double T_K) {
  const double lt1 = nose_ln_t1(c, T_K);
  const double lt50 = nose_ln_t50(c, T_K);
  const double gap = lt1 - lt50;  // < 0 where the curves are ordered
  const double n = gap < 0 ? std::clamp(kLnRatio1To50 / gap, kNoseMinN, kNoseMaxN) : kNoseMaxN;
  return jmak_rate(kLnMinusLn099 - n * lt1, n);
}

// nose_rate on a uniform 0.1 K grid of ln t_1% and ln t_50% (linear interpolation), so the
// per-particle cost is two loads and a division instead of two logarithms and four divisions.
// Interpolation error in ln t: h^2/8 |d2 ln t/dT2| < 2e-3 even 10 K below T_top (elsewhere
// < 1e-5); at a fixed T the value is fixed, so isothermal holds stay exact.
class NoseTable {
 public:
  static constexpr double kStep_K = 0.1;
  NoseTable() = default;
  NoseTable(const NoseCurve& c, double transus_K)
      : T_lo_(c.T_min_K), T_hi_(std::min({c.T_top_1pct_K, c.T_top_50pct_K, transus_K})) {
    const auto n = static_cast<std::size_t>(std::ceil((T_hi_ - T_lo_) / kStep_K)) + 2;
    lt_.resize(2 * n);
    for (std::size_t i = 0; i < n; ++i) {
      // the last node lies beyond T_hi (never used for T < T_hi): clamp it inside the curves
      const double T = std::min(T_lo_ + kStep_K * static_cast<double>(i), T_hi_ - 1e-3);
      lt_[2 * i] = nose_ln_t1(c, T);
      lt_[2 * i + 1] = nose_ln_t50(c, T);
    }
  }
  bool active(double T_K) const { return T_K >= T_lo_ && T_K < T_hi_; }
  // Only where active().
  JmakRate rate(double T_K) const {
    const double x = (T_K - T_lo_) * (1.0 / kStep_K);
    const auto i = static_cast<std::size_t>(x);
    const double f = x - static_cast<double>(i);
    const double* v = &lt_[2 * i];
    const double lt1 = v[0] + f * (v[2] - v[0]);
    const double lt50 = v[1] + f * (v[3] - v[1]);
    return rate_from_times(lt1, lt50);
  }
  // The two-point formula written through 1/n, as the vectorised kernel evaluates it.
  static JmakRate rate_from_times(double lt1, double lt50) {
    const double inv_n = std::clamp((lt1 - lt50) * (1.0 / kLnRatio1To50), 1.0 / kNoseMaxN, 1.0 / kNoseMinN);
    const double n = 1.0 / inv_n;
    return {kLnMinusLn099 - n * lt1, n, inv_n};
  }
  double T_lo() const { return T_lo_; }
  double T_hi() const { return T_hi_; }
  const double* data() const { return lt_.data(); }
  int nodes() const { return static_cast<int>(lt_.size() / 2); }

 private:
  double T_lo_ = 0, T_hi_ = 0;
  std::vector<double> lt_;  // interleaved ln t_1%, ln t_50%
};

}  // namespace lpbf::kinetics
