#pragma once
// `lpbf study accuracy SCENE --against DATA.toml`: the accuracy study run at every measured row
// of a data file and reported against the measurements as well as against the finest run.
// DATA.toml is the measured side of a calibration file (calibration_file.hpp
// load_measurement_map); its rows are built as a calibration builds them (observations.hpp
// build_problem: filters, empty target cells, unit and range checks), each row's inputs become
// scene settings of its cases (StudyRequest::row_settings), and the file's `set` goes before the
// command line's --set.
//   {"study": "accuracy", "against": {...}, "reference": {"rung", "spacing_m"}, "quantities": [...],
//    "rows": [{"rung", "spacing_m", "cases", "cases_ok", "wall_s", "wall_s_total", ...,
//              "error_vs_reference": {q: mean |e| over rows}, "measured_error": {q: {"mean_rel_error",
//              "mean_signed_rel_error", "rows_used", "rows_empty", "rows_no_value"}},
//              "data_rows": [{"line", "case_id", "values", "error", "measured", ...}]}]}
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "campaign/calibrate/calibration_file.hpp"
#include "campaign/calibrate/measured_data.hpp"
#include "campaign/calibrate/observations.hpp"
#include "campaign/store/results_reader.hpp"
#include "campaign/study.hpp"

namespace lpbf::campaign {

struct MeasuredStudy {
  calibrate::CalibrationSpec spec;
  calibrate::MeasuredTable table;
  calibrate::CalibrationProblem problem;
};

// Reads DATA.toml and its CSV and builds the measured rows; sets req.row_settings and
// req.rows_label and puts the file's `set` before req.sets. Throws lpbf::Error naming the
// file and line (or CSV line and column): a calibration-only key, an unknown column, a missing
// file, a measured value of 0 (no relative error), a `set` of a key a data column sets per row.
MeasuredStudy load_measured_study(const std::filesystem::path& data_toml, StudyRequest& req);

// The report of a study loaded with load_measured_study, read from `db`.
nlohmann::json against_report(ResultsReader& rd, const StudyRequest& req, const MeasuredStudy& m);

std::string format_against_table(const nlohmann::json& report);
std::string format_against_csv(const nlohmann::json& report);

}  // namespace lpbf::campaign
