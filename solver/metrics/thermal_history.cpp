#include "solver/metrics/thermal_history.hpp"

#include <cmath>
#include <limits>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::metrics {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Below this many particles a parallel region costs more than it saves (and spins on a loaded machine).
constexpr std::int64_t kParallelMin = 4096;

// Time at which the straight line from (t0, T0) to (t1, T1) passes T (T0 != T1).
double crossing_s(double t0, double T0, double t1, double T1, double T) { return t0 + (t1 - t0) * (T0 - T) / (T0 - T1); }
}  // namespace

void CoolingIntervalClock::resize(std::size_t n) {
  upper_crossed_s.assign(n, kNaN);
  rate_K_per_s.assign(n, kNaN);
}

void CoolingIntervalClock::advance(std::size_t i, double t0, double T0, double t1, double T1) {
  // A crossing is from strictly above a threshold to at-or-below it, so a plateau exactly at the
  // threshold counts once.
  if (T0 > upper_K && T1 <= upper_K) upper_crossed_s[i] = crossing_s(t0, T0, t1, T1, upper_K);
  if (T1 > upper_K) upper_crossed_s[i] = kNaN;   // reheated: this pass is void, wait for the next
  if (T0 > lower_K && T1 <= lower_K && !std::isnan(upper_crossed_s[i])) {
    rate_K_per_s[i] = (upper_K - lower_K) / (crossing_s(t0, T0, t1, T1, lower_K) - upper_crossed_s[i]);
    upper_crossed_s[i] = kNaN;
  }
}

ThermalHistory::ThermalHistory(std::size_t n, const ThermalThresholds& th, const double* T0, double t0_s)
    : thresholds_(th) {
  if (!(th.beta_transus_K > th.martensite_start_K))
    throw Error(fmt::format("thermal history: beta transus {} K must be above Ms {} K", th.beta_transus_K,
                            th.martensite_start_K));
  if (!(th.solidification_window_K > 0.0))
    throw Error(fmt::format("thermal history: solidification window must be > 0 K, got {}", th.solidification_window_K));
  last_t_s_.assign(n, t0_s);
  last_T_K_.assign(T0, T0 + n);
  peak_T_K_.assign(T0, T0 + n);
  peak_time_s_.assign(n, t0_s);
  melted_.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) melted_[i] = T0[i] >= th.solidus_K;
  transus_to_ms_.upper_K = th.beta_transus_K;
  transus_to_ms_.lower_K = th.martensite_start_K;
  transus_to_ms_.resize(n);
  // One-sided window below the solidus: the material there is fully solid, so the curve is smooth
  // (no latent-heat kink) and every particle that melted and cooled through it gets a rate.
  solidification_.upper_K = th.solidus_K;
  solidification_.lower_K = th.solidus_K - th.solidification_window_K;
  solidification_.resize(n);
}

void ThermalHistory::record(std::size_t i, double t, double T) {
  const double t0 = last_t_s_[i], T0 = last_T_K_[i];
  if (T > peak_T_K_[i]) {
    peak_T_K_[i] = T;
    peak_time_s_[i] = t;
  }
  melted_[i] |= static_cast<std::uint8_t>(T >= thresholds_.solidus_K);
  if (t > t0) {
    transus_to_ms_.advance(i, t0, T0, t, T);
    solidification_.advance(i, t0, T0, t, T);
  }
  last_t_s_[i] = t;
  last_T_K_[i] = T;
}

void ThermalHistory::update(double t_s, const double* T, const std::uint32_t* index, std::size_t count) {
  const auto m = static_cast<std::int64_t>(count);
#pragma omp parallel for schedule(static) if (m > kParallelMin)
  for (std::int64_t k = 0; k < m; ++k) record(index[k], t_s, T[index[k]]);
}

void ThermalHistory::update_all(double t_s, const double* T) {
  const auto m = static_cast<std::int64_t>(size());
#pragma omp parallel for schedule(static) if (m > kParallelMin)
  for (std::int64_t i = 0; i < m; ++i) record(static_cast<std::size_t>(i), t_s, T[i]);
}

}  // namespace lpbf::metrics
