#pragma once
// JMAK (Avrami) kinetics with fictitious-time additivity (physics.md 1.3) and the
// parametrised TTT nose curves that give k(T), n(T) for alpha_gb and alpha_wid.
//
// Progress is carried as L = -ln(1 - Y), Y the normalised fraction: isothermally
// L(t) = k t^n. A step maps L to its fictitious time t* = (L/k)^(1/n), adds dt and returns
// the increase of L. At constant T this reproduces the isothermal curve for any dt.
#include <algorithm>
#include <cmath>

#include "solver/kinetics/kinetics.hpp"

namespace lpbf::kinetics {

// ln(ln(1 - 0.01) / ln(1 - 0.5)) and ln(-ln(1 - 0.01)): the two-point formula constants.
inline constexpr double kLnRatio1To50 = -4.2336363061949145;  // ln(0.0145004)
inline constexpr double kLnMinusLn099 = -4.600149226776579;   // ln(0.01005034)

struct JmakRate {
  double ln_k = 0;  // ln of k [ln(time^-n)]
  double n = 1;     // Avrami exponent
};

// Increase of L over dt for L(t) = k t^n (written with log1p/expm1 so that increments far
// below L, as in an SPH step of 1e-7 s, keep full relative precision).
inline double jmak_delta_L(double L, JmakRate r, double dt) {
  if (dt <= 0) return 0.0;
  const double ln_dt = std::log(dt);
  if (L <= 0) return std::exp(r.ln_k + r.n * ln_dt);
  // u = dt / t*, t* = (L/k)^(1/n)
  const double ln_u = ln_dt - (std::log(L) - r.ln_k) / r.n;
  if (ln_u > 30) return std::exp(r.ln_k + r.n * ln_dt) - L;  // t* negligible against dt
  return L * std::expm1(r.n * std::log1p(std::exp(ln_u)));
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
  return {kLnMinusLn099 - n * lt1, n};
}

}  // namespace lpbf::kinetics
