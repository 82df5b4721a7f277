#include "solver/kinetics/history.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/core.h>

#include "solver/core/error.hpp"

namespace lpbf::kinetics {

Fractions fractions_of(const PhaseState& s, std::size_t i) {
  return {s.beta[i], s.alpha_gb[i], s.alpha_wid[i], s.alpha_ms[i]};
}

HistoryResult run_history(const PhaseModel& model, const std::vector<double>& t_s, const std::vector<double>& T_K,
                          Initial initial, const TraceFn& trace) {
  if (t_s.size() != T_K.size() || t_s.size() < 2)
    throw Error(fmt::format("temperature history: expected at least two (t_s, T_K) points, got {}", t_s.size()));
  PhaseState s;
  s.resize(1, initial);
  HistoryResult r;
  r.peak_T_K = T_K[0];
  if (trace) trace(t_s[0], T_K[0], s);
  for (std::size_t k = 1; k < t_s.size(); ++k) {
    const double dt = t_s[k] - t_s[k - 1];
    if (!(dt > 0)) throw Error(fmt::format("temperature history: time must increase (point {})", k + 1));
    model.update(s, &T_K[k - 1], &T_K[k], dt, nullptr, 1);
    r.peak_T_K = std::max(r.peak_T_K, T_K[k]);
    if (trace) trace(t_s[k], T_K[k], s);
  }
  r.final = fractions_of(s, 0);
  r.duration_s = t_s.back() - t_s.front();
  r.steps = t_s.size() - 1;
  return r;
}

RateHistory constant_rate_history(double from_K, double rate_K_per_s, double to_K, double step_K) {
  if (!std::isfinite(rate_K_per_s) || !(rate_K_per_s > 0))
    throw Error(fmt::format("--rate {}: expected a finite rate magnitude > 0 K/s", rate_K_per_s));
  for (double T : {from_K, to_K})
    if (!std::isfinite(T) || !(T > 0)) throw Error(fmt::format("temperature {}: expected a finite value > 0 K", T));
  if (from_K == to_K) throw Error("--from and --to are equal: a ramp needs two temperatures (use --history for a hold)");
  if (!(step_K > 0)) throw Error("ramp step must be > 0 K");
  const double span = std::abs(to_K - from_K);
  const auto n = static_cast<std::size_t>(std::ceil(span / step_K));
  RateHistory h;
  h.t_s.reserve(n + 1);
  h.T_K.reserve(n + 1);
  for (std::size_t i = 0; i <= n; ++i) {
    const double f = static_cast<double>(i) / static_cast<double>(n);
    h.T_K.push_back(i == n ? to_K : from_K + f * (to_K - from_K));
    h.t_s.push_back(f * span / rate_K_per_s);
  }
  return h;
}

}  // namespace lpbf::kinetics
