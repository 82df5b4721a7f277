#pragma once
// Per-particle thermal history (structure of arrays), updated every step on the particles the
// step touched: peak temperature and when, whether the particle melted, and two cooling rates
// (physics.md section 10), each an interval rate of the LAST cooling pass:
//   transus_to_ms:  (T_b - Ms) / (t_Ms - t_Tb), T crossing T_b then Ms downward (the interval that
//                   decides martensite, comparable with the Ahmed & Rack 20 / 410 K/s thresholds);
//   solidification: |dT/dt| as T crosses the solidus on cooling, lightly smoothed as the secant
//                   over the first dT below it: dT / (t(T_s - dT) - t(T_s)), dT = solidification_window_K
//                   (fully solid there, so no latent-heat kink inside the window).
// Crossing times are interpolated linearly between successive updates of the particle, so a
// particle left out of some updates (an inactive, cold particle) is still handled exactly.
// Rates are NaN until the pass completes.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace lpbf::metrics {

struct ThermalThresholds {
  double solidus_K = 1878.0;
  double beta_transus_K = 1268.0;
  double martensite_start_K = 848.0;
  double solidification_window_K = 10.0;   // dT of the solidification secant
};

// One downward interval clock per particle: time of crossing `upper`, rate when crossing `lower`.
struct CoolingIntervalClock {
  double upper_K, lower_K;
  std::vector<double> upper_crossed_s;   // NaN: not below upper on the current pass
  std::vector<double> rate_K_per_s;      // NaN: no completed pass

  void resize(std::size_t n);
  // Advance one particle from (t0, T0) to (t1, T1).
  void advance(std::size_t i, double t0_s, double T0_K, double t1_s, double T1_K);
};

class ThermalHistory {
 public:
  ThermalHistory(std::size_t n, const ThermalThresholds& thresholds, const double* initial_T_K, double t0_s = 0.0);

  // Record the state at time t_s for the listed particles (unique indices into T_K; OpenMP over the
  // list, so a repeated index would race).
  void update(double t_s, const double* T_K, const std::uint32_t* index, std::size_t count);
  void update_all(double t_s, const double* T_K);

  std::size_t size() const { return peak_T_K_.size(); }
  const ThermalThresholds& thresholds() const { return thresholds_; }
  const std::vector<double>& peak_T_K() const { return peak_T_K_; }
  const std::vector<double>& peak_time_s() const { return peak_time_s_; }
  const std::vector<std::uint8_t>& melted() const { return melted_; }   // peak T >= solidus
  const std::vector<double>& rate_transus_to_ms_K_per_s() const { return transus_to_ms_.rate_K_per_s; }
  const std::vector<double>& rate_at_solidification_K_per_s() const { return solidification_.rate_K_per_s; }

 private:
  void record(std::size_t i, double t_s, double T_K);

  ThermalThresholds thresholds_;
  std::vector<double> last_t_s_, last_T_K_;
  std::vector<double> peak_T_K_, peak_time_s_;
  std::vector<std::uint8_t> melted_;
  CoolingIntervalClock transus_to_ms_, solidification_;
};

}  // namespace lpbf::metrics
