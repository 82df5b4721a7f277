#pragma once
// Surrogate mode (docs/design.md §4.5, EGO-style): evaluate the simulator on a
// space-filling design of the parameters, fit one GP per observation (simulated value as a
// function of the parameters, unit box), minimise the surrogate chi^2 (DIRECT-L over the box,
// then BOBYQA, thousands of cheap evaluations), run the simulator at that optimum, add it to
// the training set, refit, and repeat until the simulator-evaluated chi^2 stops improving.
// The answer is the best simulator-evaluated point; its uncertainty is the Gauss-Newton
// covariance from the surrogate's Jacobian there (no extra simulator runs).
#include <vector>

#include "campaign/calibrate/least_squares.hpp"
#include "campaign/surrogate/gaussian_process.hpp"

namespace lpbf::calibrate {

struct SurrogateLoopOptions {
  int initial_samples = 0;       // 0: 4 n + 2 (the start point + Sobol' points)
  int max_rounds = 12;           // optimise-validate rounds after the design
  double improvement_rel = 1e-3; // a round "improves" when chi^2 drops by this fraction ...
  double improvement_abs = 1e-3; // ... and by at least this much
  int patience = 2;              // stop after this many rounds without improvement
  double xtol = 1e-3;            // a proposal this close (unit box) to an evaluated point is no new information
  surrogate::GpOptions gp{};
};

struct SurrogateLoopResult {
  FitResult fit;                 // evaluations = simulator evaluations
  int rounds = 0;
  std::vector<double> best_chi2_history;  // after the design, then after each round
};

SurrogateLoopResult fit_with_surrogate(const Simulator& sim, const LeastSquaresProblem& p,
                                       const SurrogateLoopOptions& options, double fd_step_unit,
                                       const EvaluationLog& log = {});

}  // namespace lpbf::calibrate
