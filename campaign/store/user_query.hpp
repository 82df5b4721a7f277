#pragma once
// A statement typed by a user (`lpbf query`): exactly one, read-only, and reading only this
// database. Everything is decided at prepare time, before a step could create or change a file
// (VACUUM INTO writes its target even on a read-only connection).
#include <string_view>

#include "campaign/store/sqlite.hpp"

namespace lpbf::campaign {

// The statement help texts show.
inline constexpr const char* kExampleQuery = "SELECT power_W, speed_m_per_s, melt_depth_m FROM results";
inline constexpr const char* kListModelsQuery = "SELECT model_id, kind, response, cv_rmse FROM surrogate";

// Throws lpbf::Error, with nothing run, for a second statement, a statement that would write
// (INSERT..., VACUUM, a PRAGMA that sets) or one that reaches another file (ATTACH).
Stmt prepare_user_query(Db& db, std::string_view sql);

}  // namespace lpbf::campaign
