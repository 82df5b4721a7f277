#pragma once
// Drive one material point through a temperature history with a PhaseModel: the `lpbf
// kinetics` verb, the nose-curve fit's cooling-rate check, tests and the demo sweep.
#include <cstddef>
#include <functional>
#include <vector>

#include "solver/kinetics/kinetics.hpp"

namespace lpbf::kinetics {

struct Fractions {
  double beta = 0, alpha_gb = 0, alpha_wid = 0, alpha_ms = 0;
};

struct HistoryResult {
  Fractions final;
  double peak_T_K = 0;
  double duration_s = 0;
  std::size_t steps = 0;
};

// Called at the first point and after every step: time, temperature, state (one particle).
using TraceFn = std::function<void(double t_s, double T_K, const PhaseState& state)>;

// t_s strictly increasing, same length as T_K, at least two points (checked: lpbf::Error).
HistoryResult run_history(const PhaseModel& model, const std::vector<double>& t_s, const std::vector<double>& T_K,
                          Initial initial, const TraceFn& trace = {});

struct RateHistory {
  std::vector<double> t_s, T_K;
};

// Linear ramp from_K -> to_K at |rate_K_per_s|, one point every step_K (and the end point).
// Throws lpbf::Error for a non-positive or non-finite rate or equal end temperatures.
RateHistory constant_rate_history(double from_K, double rate_K_per_s, double to_K, double step_K = 1.0);

Fractions fractions_of(const PhaseState& s, std::size_t i);

}  // namespace lpbf::kinetics
