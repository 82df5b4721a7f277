#pragma once
// Shared helpers of the kinetics tests: run one particle through a history, hold it, sweep.
#include <cstdint>
#include <string_view>
#include <vector>

#include "solver/kinetics/history.hpp"
#include "solver/kinetics/kinetics.hpp"

namespace lpbf::kinetics::test {

inline Fractions cool(std::string_view model_name, const Params& p, double from_K, double rate, double to_K,
                      Initial init = Initial::beta) {
  const auto model = make_phase_model(model_name, p);
  const auto h = constant_rate_history(from_K, rate, to_K, 1.0);
  return run_history(*model, h.t_s, h.T_K, init).final;
}

// A one-particle state with the given fractions (X_m0 = alpha_ms, rate 0).
inline PhaseState one(double beta, double gb, double wid, double ms) {
  PhaseState s;
  s.resize(1, Initial::beta);
  s.beta[0] = beta;
  s.alpha_gb[0] = gb;
  s.alpha_wid[0] = wid;
  s.alpha_ms[0] = ms;
  s.alpha_ms_at_decomp_start[0] = ms;
  return s;
}

// Hold particle 0 at T for `total` seconds in `steps` equal calls.
inline void hold(const PhaseModel& m, PhaseState& s, double T, double total, int steps) {
  for (int i = 0; i < steps; ++i) m.update(s, &T, &T, total / steps, nullptr, 1);
}

inline double sum_of(const PhaseState& s, std::size_t i) {
  return s.beta[i] + s.alpha_gb[i] + s.alpha_wid[i] + s.alpha_ms[i];
}

}  // namespace lpbf::kinetics::test
