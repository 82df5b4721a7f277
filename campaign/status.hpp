#pragma once
// `campaign status`: per campaign, cases by state (derived from attempts and results), the
// manager's liveness, an ETA, and every failure with its reason. Read-only.
#include <string>

#include <nlohmann/json.hpp>

#include "campaign/sqlite.hpp"

namespace lpbf::campaign {

nlohmann::json campaign_status(Db& db, const std::string& campaign = "");
std::string format_status(const nlohmann::json& status, const std::string& db_path);

}  // namespace lpbf::campaign
