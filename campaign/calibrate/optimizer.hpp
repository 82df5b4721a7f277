#pragma once
// NLopt in the unit box for calibration objectives (docs/design.md §4):
// bobyqa (LN_BOBYQA, default), cobyla (LN_COBYLA), sbplx (LN_SBPLX) run locally from the start;
// direct (GN_DIRECT_L) and crs2 (GN_CRS2_LM) search the whole box with 2/3 of the budget, then
// BOBYQA polishes their best point with the rest (the NLopt docs' advice for global methods).
// Points are clamped into the box before evaluation (BOBYQA can step a rounding outside, nlopt
// #625), exceptions from the objective stop the run and are rethrown unchanged, and the best
// point ever evaluated is returned whatever NLopt's exit.
#include <functional>
#include <string>

#include <Eigen/Dense>

namespace lpbf::calibrate {

enum class Algorithm { Bobyqa, Cobyla, Sbplx, Direct, Crs2 };
std::string algorithm_name(Algorithm a);  // "bobyqa", "cobyla", "sbplx", "direct", "crs2"
bool is_global(Algorithm a);

struct OptimiserOptions {
  Algorithm algorithm = Algorithm::Bobyqa;
  int max_evaluations = 60;   // hard budget of objective evaluations (all phases)
  double xtol = 1e-3;         // absolute, per parameter, in the unit box
  double ftol_abs = 0;        // 0: off
  double initial_step = 0.15; // local methods' first step, unit box
  unsigned seed = 1;          // nlopt::srand for CRS2
};

struct OptimiserResult {
  Eigen::VectorXd u;     // best point (unit box)
  double value = 0;      // objective there
  int evaluations = 0;
  std::string stop;      // why it stopped, in words
};

using UnitObjective = std::function<double(const Eigen::VectorXd& u)>;

OptimiserResult minimise_in_unit_box(const UnitObjective& f, const Eigen::VectorXd& u0, const OptimiserOptions& options);

}  // namespace lpbf::calibrate
