#pragma once
// What a finished calibration says: the `--out calib.json` document (keys `scene` and
// `parameters` reproduce the calibrated model with `lpbf solve SCENE --set k=v`, plus the
// uncertainty and the residual table) and the same as a printed summary.
#include <string>

#include <nlohmann/json.hpp>

#include "campaign/calibrate/calibration_file.hpp"
#include "campaign/calibrate/least_squares.hpp"
#include "campaign/calibrate/measured_data.hpp"
#include "campaign/calibrate/observations.hpp"

namespace lpbf::calibrate {

struct RunCounts {
  int solver_evaluations = 0;   // parameter vectors evaluated by the solver
  int solver_cases_run = 0;     // cases the engine had to solve in this run
  std::size_t solver_cases = 0; // distinct cases behind the evaluations (run now or read back)
  int surrogate_evaluations = 0;
  int rounds = 0;               // surrogate mode: optimise-validate rounds
  std::string campaign;         // campaign holding the cases
};

nlohmann::json calibration_result_json(const CalibrationSpec& spec, const CalibrationProblem& problem,
                                       const MeasuredTable& table, const FitResult& fit, const RunCounts& counts);

// The summary table: parameters with sd and 95 % interval, correlation, residuals per row in
// the data's own units, chi^2, and the solver runs used.
std::string format_calibration_summary(const nlohmann::json& result);

}  // namespace lpbf::calibrate
