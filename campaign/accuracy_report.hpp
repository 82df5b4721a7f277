#pragma once
// The accuracy study's report, read from the results database: for every (rung, spacing) the
// attempt's wall time, CPU time and peak memory, the case's particles and steps, and the signed
// relative error (x - x_ref) / |x_ref| of each quantity against the reference (the finest
// spacing of the fullest rung); per rung with >= 3 spacings, the observed order and Richardson
// extrapolation of each quantity over its three finest spacings (richardson.hpp).
//   {"reference": {...}, "rows": [{"rung", "spacing_m", "wall_s", "cpu_s", "peak_rss_kb",
//    "particles", "steps", "error": {"melt_pool.width_m": e, ...}, ...}], "convergence": [...]}
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "campaign/store/results_reader.hpp"
#include "campaign/study.hpp"

namespace lpbf::campaign {

// Summary quantities the study compares, as the summary's dotted names.
const std::vector<std::string>& accuracy_quantities();

// One row per point of the study's campaign, in point order: rung, physics, spacing_m (null for
// rung 0), case_id, point (the design point's values), status, reason, wall_s, cpu_s,
// peak_rss_kb, particles, steps, per_module_s and "values" of accuracy_quantities() and `extra`
// (null unless the case finished "ok"). Throws lpbf::Error if the campaign has no points.
nlohmann::json accuracy_case_rows(ResultsReader& rd, const std::string& campaign, const std::vector<std::string>& extra = {});

// What every study report starts with: study, campaign, db, scene, and unavailable_rungs (the
// rungs this build cannot run, with the reason).
nlohmann::json study_report_head(const std::string& db, const std::string& campaign, const StudyRequest& req);

// Signed (x - ref) / |ref|; null unless both are numbers; a zero reference only compares equal.
nlohmann::json relative_error(const nlohmann::json& x, const nlohmann::json& ref);

// A table cell: scale * v in fmt `spec`, or "-" when v is not a number.
std::string report_cell(const nlohmann::json& v, const char* spec, double scale = 1.0);

// A CSV cell: empty for null, the text of a string, the JSON of anything else.
std::string csv_cell(const nlohmann::json& v);

// The first CSV columns of a report row: rung, spacing, physics (joined by +), status.
std::string csv_row_head(const nlohmann::json& row);

// One line per rung the study could not run, with the reason.
std::string unavailable_rungs_text(const nlohmann::json& report);

// Reads the study's campaign (study_campaign_name(req)) from `db`; rows of cases that did not
// finish carry their status and null numbers. Throws lpbf::Error if the campaign is not there.
nlohmann::json accuracy_report(ResultsReader& rd, const StudyRequest& req);

std::string format_accuracy_table(const nlohmann::json& report);
std::string format_accuracy_csv(const nlohmann::json& report);

}  // namespace lpbf::campaign
