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

#include "campaign/sqlite.hpp"
#include "campaign/study.hpp"

namespace lpbf::campaign {

// Summary quantities the study compares, as the summary's dotted names.
const std::vector<std::string>& accuracy_quantities();

// Reads the study's campaign (study_campaign_name(req)) from `db`; rows of cases that did not
// finish carry their status and null numbers. Throws lpbf::Error if the campaign is not there.
nlohmann::json accuracy_report(Db& db, const StudyRequest& req);

std::string format_accuracy_table(const nlohmann::json& report);
std::string format_accuracy_csv(const nlohmann::json& report);

}  // namespace lpbf::campaign
