#pragma once
// The results database (campaign-notes §3.2): one writer (the campaign manager) with WAL,
// synchronous = NORMAL and numbered migrations applied in one transaction before any case runs;
// any number of read-only readers (status, query, export) that never block it.
#include <memory>
#include <string>
#include <vector>

#include "campaign/store/sqlite.hpp"

namespace lpbf::campaign {

inline constexpr int kApplicationId = 0x4C504246;  // 'LPBF' at header offset 68

// Highest migration compiled into this binary (results_schema/NNN_*.sql, embedded at build time).
int latest_schema_version();

// SQLite's name for a private database in memory (tests of the engine without files).
inline constexpr const char* kInMemory = ":memory:";

// Columns of the case_ table that mirror scene keys (typed, indexed process-window axes), in
// the table's column order.
struct CaseAxis {
  const char* key;
  const char* column;
  bool integer = false;  // INTEGER column; the others are REAL
};
const std::vector<CaseAxis>& case_axes();

// Creates the file if needed, applies pending migrations, regenerates the views.
// Refuses (lpbf::Error, nothing written) a database from a newer schema or another application,
// or one that fails PRAGMA quick_check.
std::unique_ptr<Db> open_writer(const std::string& path);

// Read-only, query_only; refuses a missing file, a newer schema or a foreign database.
// In a directory it cannot write, a cleanly closed database is still read (as immutable).
std::unique_ptr<Db> open_reader(const std::string& path);

// Missing, 0 bytes, or no tables and schema version 0 (left by `touch`, the sqlite3 shell or a
// first open that never got to the schema): writers start a new database in it.
bool is_new_database(const std::string& path);

// lpbf::Error naming the directory when the database's directory (or, if it is still to be
// made, its nearest existing ancestor) is not writable. The writer lock and open_writer call it
// before they create anything.
void require_writable_directory(const std::string& path);

// The SQL of the `results` / `campaign_results` views, generated from the scene key table
// (parameters as columns named by their keys' last parts, or quoted dotted keys where the last
// part is ambiguous) and the summary columns.
std::string results_view_sql();

// Column name used for a scene key in the views ("laser.power_W" -> power_W).
std::string view_column_for(const std::string& dotted_key);

std::string utc_now();  // ISO 8601, millisecond resolution

}  // namespace lpbf::campaign
