#include "solver/kinetics/history.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::kinetics {

Fractions fractions_of(const PhaseState& s, std::size_t i) {
  return {s.beta[i], s.alpha_gb[i], s.alpha_wid[i], s.alpha_ms[i]};
}

namespace {

// Every point inside the bounds run_history promises to integrate (history.hpp).
void check_history(const std::vector<double>& t_s, const std::vector<double>& T_K, const PointName& name) {
  for (std::size_t k = 0; k < t_s.size(); ++k) {
    const double t = t_s[k], T = T_K[k];
    if (!std::isfinite(t)) throw Error(fmt::format("{}: t_s = {} is not a finite time", name(k), t));
    if (!std::isfinite(T) || !(T > 0) || T > kMaxHistoryTemperature_K)
      throw Error(fmt::format("{}: T_K = {} must be a finite temperature in (0, {:g}] K", name(k), T, kMaxHistoryTemperature_K));
    if (k == 0) continue;
    const double dt = t - t_s[k - 1], span = t - t_s[0];
    if (!(dt > 0))
      throw Error(fmt::format("{}: t_s = {} must be greater than the previous point's {} (time strictly increasing)", name(k),
                              t, t_s[k - 1]));
    if (!(span <= kMaxHistoryDuration_s))
      throw Error(fmt::format("{}: t_s = {:g} is {:g} s after the first point: a history may span at most {:g} s (about 300 "
                              "years; t_s is in seconds)",
                              name(k), t, span, kMaxHistoryDuration_s));
    if (dt < kMinHistoryStep_s)
      throw Error(fmt::format("{}: the step from the previous point is {:g} s: steps shorter than {:g} s are not integrated "
                              "(t_s is in seconds)",
                              name(k), dt, kMinHistoryStep_s));
  }
}

bool finite(const Fractions& f) {
  return std::isfinite(f.beta) && std::isfinite(f.alpha_gb) && std::isfinite(f.alpha_wid) && std::isfinite(f.alpha_ms);
}

}  // namespace

HistoryResult run_history(const PhaseModel& model, const std::vector<double>& t_s, const std::vector<double>& T_K,
                          Initial initial, const TraceFn& trace, const PointName& name) {
  if (t_s.size() != T_K.size() || t_s.size() < 2)
    throw Error(fmt::format("temperature history: expected at least two (t_s, T_K) points, got {}", t_s.size()));
  const PointName point = name ? name : [](std::size_t k) { return fmt::format("temperature history point {}", k + 1); };
  check_history(t_s, T_K, point);
  PhaseState s;
  s.resize(1, initial);
  HistoryResult r;
  r.peak_T_K = T_K[0];
  if (trace) trace(t_s[0], T_K[0], s);
  for (std::size_t k = 1; k < t_s.size(); ++k) {
    model.update(s, &T_K[k - 1], &T_K[k], t_s[k] - t_s[k - 1], nullptr, 1);
    if (const Fractions f = fractions_of(s, 0); !finite(f))
      throw Error(fmt::format("{}: the phase fractions are not finite after the step to t_s = {:g}, T_K = {:g} (beta = {}, "
                              "alpha_gb = {}, alpha_wid = {}, alpha_ms = {})",
                              point(k), t_s[k], T_K[k], f.beta, f.alpha_gb, f.alpha_wid, f.alpha_ms));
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
  for (const auto& [option, T] : {std::pair{"--from", from_K}, std::pair{"--to", to_K}})
    if (!std::isfinite(T) || !(T > 0) || T > kMaxHistoryTemperature_K)
      throw Error(fmt::format("{} {}: expected a finite temperature in (0, {:g}] K", option, T, kMaxHistoryTemperature_K));
  if (from_K == to_K) throw Error("--from and --to are equal: a ramp needs two temperatures (use --history for a hold)");
  if (!(step_K > 0)) throw Error("ramp step must be > 0 K");
  const double span = std::abs(to_K - from_K);
  const auto n = static_cast<std::size_t>(std::ceil(span / step_K));
  const double duration_s = span / rate_K_per_s, step_s = duration_s / static_cast<double>(n);
  if (!(duration_s <= kMaxHistoryDuration_s))
    throw Error(fmt::format("--rate {:g}: the ramp from {:g} K to {:g} K would take {:g} s, longer than the {:g} s a history "
                            "may span (rate >= {:.3g} K/s)",
                            rate_K_per_s, from_K, to_K, duration_s, kMaxHistoryDuration_s, span / kMaxHistoryDuration_s));
  if (!(step_s >= kMinHistoryStep_s))
    throw Error(fmt::format("--rate {:g}: each {:g} K step of the ramp would last {:g} s, shorter than the {:g} s the "
                            "kinetics integrate (rate below {:.3g} K/s)",
                            rate_K_per_s, span / static_cast<double>(n), step_s, kMinHistoryStep_s,
                            span / static_cast<double>(n) / kMinHistoryStep_s));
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
