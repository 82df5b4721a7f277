#pragma once
// The per-particle driver shared by the phase models: load a particle's fractions into
// registers, split the caller's step into sub-steps of at most Params::substep_max_K (T
// linear in time), update the smoothed cooling rate, reset melted material to beta, let the
// model advance each sub-step, then clamp and renormalise. The batch loop runs over an index
// list with OpenMP; the model's sub-step is a template parameter (inlined, no virtual call).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "solver/kinetics/kinetics.hpp"

namespace lpbf::kinetics {

struct Local {
  double b, gb, w, m;  // beta, alpha_gb, alpha_wid, alpha_ms
  double m0;           // alpha_ms when its decomposition began
  double rate;         // smoothed cooling rate [K/s]
};

inline void set_beta(Local& x) {
  x.b = 1.0;
  x.gb = x.w = x.m = x.m0 = 0.0;
}

// Clamp the alpha phases to [0, 1] and give beta the rest, so the sum is 1 to rounding.
inline void normalise(Local& x) {
  x.gb = std::clamp(x.gb, 0.0, 1.0);
  x.w = std::clamp(x.w, 0.0, 1.0);
  x.m = std::clamp(x.m, 0.0, 1.0);
  const double a = x.gb + x.w + x.m;
  if (a > 1.0) {
    const double s = 1.0 / a;
    x.gb *= s;
    x.w *= s;
    x.m *= s;
    x.b = 0.0;
  } else {
    x.b = 1.0 - a;
  }
}

// Largest number of sub-steps per call: only reached for |dT| > 5e5 K with the default 5 K.
inline constexpr int kMaxSubsteps = 100000;

// The sub-step length and its logarithm (JMAK needs ln h; computed once per particle step).
struct Substep {
  double h, ln_h;
};

template <class Model>
inline void advance_particle(const Model& model, const Params& p, Local& x, double T0, double T1, double dt,
                             double ln_dt) {
  if (!std::isfinite(T0) || !std::isfinite(T1)) {
    // Let the caller's non-finite checks see it rather than inventing a state.
    x.b = x.gb = x.w = x.m = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  const double span = std::abs(T1 - T0);
  const int nsub = span <= p.substep_max_K ? 1 : static_cast<int>(std::min<double>(std::ceil(span / p.substep_max_K), kMaxSubsteps));
  const Substep st{dt / nsub, nsub == 1 ? ln_dt : ln_dt - std::log(static_cast<double>(nsub))};
  const double dT = (T1 - T0) / nsub;
  // Exponential-like smoothing over a temperature window (physics.md 10: a few steps), so the
  // smoothed rate does not depend on how the caller splits a constant-rate history.
  const double sub_span = std::abs(dT);
  const double weight = sub_span > 0 ? sub_span / (sub_span + p.rate_smoothing_K) : 0.0;
  const double rate = -dT / st.h;
  for (int j = 0; j < nsub; ++j) {
    const double Ta = T0 + dT * j;
    const double Tb = j + 1 == nsub ? T1 : T0 + dT * (j + 1);
    x.rate += weight * (rate - x.rate);
    if (Tb >= p.solidus_K) {
      set_beta(x);  // melt: the solid that reforms is bcc beta (physics.md 1.7)
      continue;
    }
    model.substep(x, Ta, Tb, st);
    normalise(x);
  }
}

// Raw pointers into a PhaseState, so the batch loops load and store a particle in one line.
struct StateView {
  double *b, *gb, *w, *m, *m0, *rate;
  explicit StateView(PhaseState& s)
      : b(s.beta.data()), gb(s.alpha_gb.data()), w(s.alpha_wid.data()), m(s.alpha_ms.data()),
        m0(s.alpha_ms_at_decomp_start.data()), rate(s.cooling_rate_K_per_s.data()) {}
  Local load(std::size_t i) const { return {b[i], gb[i], w[i], m[i], m0[i], rate[i]}; }
  void store(std::size_t i, const Local& x) const {
    b[i] = x.b;
    gb[i] = x.gb;
    w[i] = x.w;
    m[i] = x.m;
    m0[i] = x.m0;
    rate[i] = x.rate;
  }
};

// Batch loop: idx == nullptr means particles 0..n-1. Small batches stay on one thread.
template <class Model>
void advance_batch(const Model& model, const Params& p, PhaseState& s, const double* T_prev_K, const double* T_new_K,
                   double dt_s, const std::uint32_t* idx, std::size_t n) {
  const StateView v(s);
  const auto count = static_cast<std::ptrdiff_t>(n);
  const double ln_dt = std::log(dt_s);
#pragma omp parallel for schedule(static) if (count >= 4096)
  for (std::ptrdiff_t j = 0; j < count; ++j) {
    const std::size_t i = idx ? idx[j] : static_cast<std::size_t>(j);
    Local x = v.load(i);
    advance_particle(model, p, x, T_prev_K[i], T_new_K[i], dt_s, ln_dt);
    v.store(i, x);
  }
}

}  // namespace lpbf::kinetics
