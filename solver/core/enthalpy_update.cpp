#include "solver/core/enthalpy_update.hpp"

#include <algorithm>
#include <cmath>

#include "solver/core/active_set.hpp"
#include "solver/base/parallel.hpp"

namespace lpbf::core {

EnthalpyUpdate advance_enthalpy(ParticleStore& s, const Material& mat, double dt, const std::uint32_t* rows,
                                std::size_t nrows, const HotBand& band, bool volume_follows_density) {
  double* H = s.H_J_per_kg.data();
  double* T = s.T_K.data();
  double* Tp = s.T_prev_K.data();
  double* k = s.k_W_per_mK.data();
  double* V = s.volume_m3.data();
  double* P = s.power_W.data();
  const double* m = s.mass_kg.data();
  // Melt parked outside the domain conducts with nothing (conduction_operator.hpp): it keeps
  // its last temperature, and must not bound the conduction step (a droplet parked at the recoil
  // cap, 4650 K, held a whole cool-down at 0.75 us).
  const std::int32_t* grain = s.grain_id.size() == s.n ? s.grain_id.data() : nullptr;
  const std::uint8_t* fl = s.flags.data();
  const double H_cap = mat.H_cap();
  std::uint8_t* hot = band.flags;
  const double T_ref = band.T_ref_K, thr = band.threshold_K;

  struct Partial {
    double evap = 0.0, fixed = 0.0, min_ratio = std::numeric_limits<double>::infinity();
    double max_T = -std::numeric_limits<double>::infinity();
    std::size_t nonfinite = 0, newly = 0;
  };
  ThreadSlots<Partial> part;
#pragma omp parallel if (nrows >= kParallelMin)
  {
    part.note_team();
    Partial q;
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < nrows; ++i) {
      const std::uint32_t a = rows[i];
      Tp[a] = T[a];
      if (fl[a] & flag::fixed_T) {
        q.fixed += P[a] * dt;
        P[a] = 0.0;
        continue;
      }
      double h = H[a] + dt * P[a] / m[a];
      P[a] = 0.0;
      if (h > H_cap) {
        q.evap += m[a] * (h - H_cap);
        h = H_cap;
      }
      H[a] = h;
      const double t = mat.T_of_H(h);
      T[a] = t;
      const double kk = mat.k(t), rho = mat.rho(t);
      k[a] = kk;
      if (volume_follows_density) V[a] = m[a] / rho;
      if (!grain || grain[a] != kDepartedGrain) q.min_ratio = std::min(q.min_ratio, rho * mat.cp(t) / kk);
      q.max_T = std::max(q.max_T, t);
      if (!std::isfinite(t)) ++q.nonfinite;   // NaN fails the max and min above; count it here
      if (hot && hot[a] == ActiveSet::kMember && std::abs(t - T_ref) > thr) {
        hot[a] = ActiveSet::kPending;
        ++q.newly;
      }
    }
    part.mine() = q;
  }
  Partial sum;
  for (int t = 0; t < part.used; ++t) {
    const Partial& q = part.slot[static_cast<std::size_t>(t)];
    sum.evap += q.evap;
    sum.fixed += q.fixed;
    sum.min_ratio = std::min(sum.min_ratio, q.min_ratio);
    sum.max_T = std::max(sum.max_T, q.max_T);
    sum.nonfinite += q.nonfinite;
    sum.newly += q.newly;
  }
  const double evap = sum.evap, fixed = sum.fixed, min_ratio = sum.min_ratio, max_T = sum.max_T;
  const std::size_t nonfinite = sum.nonfinite, newly = sum.newly;
  EnthalpyUpdate u;
  u.evaporated_J = evap;
  u.fixed_J = fixed;
  u.min_rhoc_over_k = min_ratio;
  u.max_T_K = max_T;
  u.finite = nonfinite == 0;
  u.newly_hot = newly;
  return u;
}

void initialise_thermal_state(ParticleStore& s, const Material& m, double T_K, std::string_view owner) {
  for (Field f : {Field::enthalpy, Field::temperature, Field::temperature_prev, Field::conductivity, Field::volume,
                  Field::power})
    s.require(f, owner);
  std::fill(s.H_J_per_kg.begin(), s.H_J_per_kg.end(), m.H(T_K));
  refresh_from_enthalpy(s, m);
  for (std::size_t a = 0; a < s.n; ++a) s.volume_m3[a] = s.mass_kg[a] / m.rho(T_K);
  std::copy(s.T_K.begin(), s.T_K.end(), s.T_prev_K.begin());
}

void refresh_from_enthalpy(ParticleStore& s, const Material& m) {
  const std::size_t n = s.n;
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t a = 0; a < n; ++a) {
    const double t = m.T_of_H(s.H_J_per_kg[a]);
    s.T_K[a] = t;
    s.k_W_per_mK[a] = m.k(t);
  }
}

double stored_enthalpy_J(const ParticleStore& s) {
  return ordered_sum(s.n, [&](std::size_t a) { return s.mass_kg[a] * s.H_J_per_kg[a]; });
}

}  // namespace lpbf::core
