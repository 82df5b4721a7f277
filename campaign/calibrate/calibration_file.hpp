#pragma once
// The calibration file (docs/design.md "Calibration file"): which scene parameters to fit, against
// which measured CSV, mapped how. Parsing checks everything that can be checked before a
// solver runs: keys (unknown ones named with file:line and the closest known key), scene keys,
// data columns, units of the column -> key/quantity mappings, bounds containing the start,
// every data cell that will be used.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "campaign/calibrate/least_squares.hpp"
#include "campaign/calibrate/optimizer.hpp"

namespace lpbf::calibrate {

enum class Mode { Direct, Surrogate };
std::string mode_name(Mode m);  // "direct" | "surrogate"

struct ParameterSpec : FitParameter {
  int line = 0;
};

struct InputSpec {
  std::string column;  // data column
  std::string key;     // scene key set from it: value * scale
  double scale = 1.0;
  int line = 0;
};

struct TargetSpec {
  std::string column;    // measured column
  std::string quantity;  // dotted summary.json path, e.g. melt_pool.width_m
  double scale = 1.0;    // measured * scale is in the quantity's unit
  std::string sd_column;  // per-row standard deviation, same unit as `column`
  std::optional<double> sd;  // or one sd for all rows, in the quantity's unit (SI)
  int line = 0;
};

// Which data rows the fit uses: a row takes part only if every filter holds for its cell in
// `column` (e.g. calibrate on one scan speed and keep the other speeds to test the prediction).
// Inclusive [lo, hi] in the column's own unit; `equals = v` is [v, v]. An empty cell never holds.
struct RowFilter {
  std::string column;
  double lo = 0.0, hi = 0.0;
  int line = 0;
  bool holds(double v) const { return v >= lo && v <= hi; }
};

// What an empty target cell in a data row the calibration uses means: skip = not measured (the
// target is left out of that row, a row with no target left is skipped; both reported per row
// on stderr and in the result), error = refuse the calibration naming the row and column.
enum class OnMissing { Skip, Error };

struct CalibrationSpec {
  std::filesystem::path file;   // the calibration file itself
  std::string name;
  std::filesystem::path scene;  // resolved relative to the file
  std::filesystem::path data;
  std::vector<std::string> set;  // "key=value" overrides applied to the base scene of every case
  Mode mode = Mode::Direct;
  Algorithm algorithm = Algorithm::Bobyqa;
  int max_evaluations = 60;   // objective evaluations (each = one case per data row)
  double xtol = 1e-3;         // stop when parameters move less than this (unit box)
  double fd_step = 1e-2;      // finite-difference step for the Jacobian (unit box)
  int initial_samples = 0;    // surrogate mode: initial design (0: 4 n + 2)
  int max_rounds = 12;        // surrogate mode: refit/validate rounds after the initial design
  int seed = 1;
  OnMissing on_missing = OnMissing::Skip;
  std::vector<ParameterSpec> parameters;
  std::vector<InputSpec> inputs;
  std::vector<TargetSpec> targets;
  std::vector<RowFilter> filters;
};

// Throws lpbf::Error "file:line: ..." on anything wrong; does not read the data file.
CalibrationSpec load_calibration(const std::filesystem::path& file);
CalibrationSpec parse_calibration(std::string_view toml_text, const std::filesystem::path& file);

// The measured side of a calibration file alone (`lpbf study accuracy --against`): [calibration]
// data, set, on_missing, name (default: the file's stem) and the input, target and filter
// entries, checked as in a calibration file. Nothing is fitted and the scene comes from the
// command line, so [[calibration.parameter]], `scene` and the optimiser's keys are refused,
// naming the line; a target's sd / sd_column is optional (none: the observations' sd is 0).
CalibrationSpec load_measurement_map(const std::filesystem::path& file);
CalibrationSpec parse_measurement_map(std::string_view toml_text, const std::filesystem::path& file);

}  // namespace lpbf::calibrate
