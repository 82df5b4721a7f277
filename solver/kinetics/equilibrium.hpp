#pragma once
// Equilibrium alpha fraction X_a,eq(T) (physics.md 1.2) and the Koistinen-Marburger curve
// (physics.md 1.5). Inline: they are evaluated per particle per sub-step.
#include <algorithm>
#include <cmath>

#include "solver/kinetics/kinetics.hpp"

namespace lpbf::kinetics {

// Murgau et al. 2012 polynomial as implemented in the van der Linde code [V], x = T[C]/1000,
// evaluated in Horner form (large cancelling coefficients). Raw value, not clipped.
inline double alpha_eq_murgau_polynomial(double T_K) {
  constexpr double P[9] = {-31188.514, 170526.26, -388991.69, 471927.45, -315178.49,
                           99079.891,  1667.1991, -9726.8403, 1884.728};
  const double x = (T_K - 273.15) / 1000.0;
  double y = P[0];
  for (int i = 1; i < 9; ++i) y = y * x + P[i];
  return y;
}

// The piecewise Murgau curve: plateau 0.9157 below 924 K, polynomial clipped >= 0 up to
// 1273 K, zero above (it reaches zero near 1271.6 K, 3.6 K above the 1268 K transus).
inline double alpha_eq_murgau(double T_K) {
  if (T_K < 924.0) return 0.9157;
  if (T_K >= 1273.0) return 0.0;
  return std::max(0.0, alpha_eq_murgau_polynomial(T_K));
}

// Kelly & Kampe 2004 exponential fit (T in C in the source, same form in K): [R]
inline double alpha_eq_kelly(double T_K, double transus_K) {
  return T_K < transus_K ? 0.925 * (1.0 - std::exp(-0.0085 * (transus_K - T_K))) : 0.0;
}

// Nitzler 2021 / Proell 2024 eq. 15 form: min(max(1 - exp(-c (T_eq - T)), 0), cap) [V]
inline double alpha_eq_nitzler(double T_K, double rate_per_K, double T_eq_K, double cap) {
  return std::clamp(1.0 - std::exp(-rate_per_K * (T_eq_K - T_K)), 0.0, cap);
}

inline double alpha_eq(const Params& p, double T_K) {
  switch (p.equilibrium) {
    case Equilibrium::kelly: return alpha_eq_kelly(T_K, p.kelly_transus_K);
    case Equilibrium::nitzler: return alpha_eq_nitzler(T_K, p.nz_eq_rate_per_K, p.nz_eq_T_K, p.nz_alpha_cap);
    case Equilibrium::murgau: break;
  }
  return alpha_eq_murgau(T_K);
}

// Koistinen-Marburger fraction of the parent that is martensite at T: 1 - exp(-b (Ms - T)).
inline double km_fraction(double T_K, double Ms_K, double b_per_K) {
  return T_K < Ms_K ? -std::expm1(-b_per_K * (Ms_K - T_K)) : 0.0;
}

}  // namespace lpbf::kinetics
