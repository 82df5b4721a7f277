#pragma once
// The calibration file (DESIGN.md "Calibration file"): which scene parameters to fit, against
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
  std::vector<ParameterSpec> parameters;
  std::vector<InputSpec> inputs;
  std::vector<TargetSpec> targets;
};

// Throws lpbf::Error "file:line: ..." on anything wrong; does not read the data file.
CalibrationSpec load_calibration(const std::filesystem::path& file);
CalibrationSpec parse_calibration(std::string_view toml_text, const std::filesystem::path& file);

}  // namespace lpbf::calibrate
