#pragma once
// `campaign status`: per campaign, cases by state (derived from attempts and results), the
// manager's liveness, an ETA, and every failure with its reason. Read-only.
#include <string>

#include <nlohmann/json.hpp>

#include "campaign/store/results_reader.hpp"

namespace lpbf::campaign {

// `db_file`: the database's path as the user named it (its writer lock lives beside its real
// path); empty: the reader's own path.
nlohmann::json campaign_status(ResultsReader& rd, const std::string& campaign = "", const std::string& db_file = "");
std::string format_status(const nlohmann::json& status, const std::string& db_path);

}  // namespace lpbf::campaign
