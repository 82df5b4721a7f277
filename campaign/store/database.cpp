#include "campaign/store/database.hpp"

#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <map>
#include <set>

#include <fmt/core.h>

#include "campaign/store/summary_columns.hpp"
#include "lpbf_schema_sql.hpp"
#include "solver/base/error.hpp"
#include "solver/io/scene_schema.hpp"

namespace lpbf::campaign {

namespace fs = std::filesystem;

int latest_schema_version() {
  int v = 0;
  for (const auto& m : kMigrations) {
    if (m.version != v + 1) throw Error(fmt::format("internal: migration {} out of sequence", m.name));
    v = m.version;
  }
  return v;
}

std::string utc_now() {
  const auto now = std::chrono::system_clock::now();
  const auto t = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return fmt::format("{}.{:03d}Z", buf, ms);
}

const std::vector<CaseAxis>& case_axes() {
  static const std::vector<CaseAxis> axes = {
      {"laser.power_W", "power_W"},
      {"laser.speed_m_per_s", "speed_m_per_s"},
      {"laser.spot_diameter_m", "spot_diameter_m"},
      {"material.absorptivity", "absorptivity"},
      {"powder.layer_thickness_m", "layer_thickness_m"},
      {"numerics.spacing_m", "spacing_m"},
      {"powder.seed", "powder_seed", true},
  };
  return axes;
}

namespace {

const std::map<std::string, std::string>& typed_axes() {
  static const std::map<std::string, std::string> m = [] {
    std::map<std::string, std::string> axes;
    for (const auto& a : case_axes()) axes.emplace(a.key, a.column);
    return axes;
  }();
  return m;
}

std::set<std::string> reserved_columns() {
  std::set<std::string> s = {"case_id", "status", "campaign", "point_index", "wall_s", "cpu_s", "max_rss_kB",
                             "solver_version", "host", "finished_utc", "attempt_no", "bed_id"};
  for (const auto& c : summary_columns()) s.insert(c.column);
  return s;
}

void check_version(Db& db, const std::string& path) {
  const auto version = db.scalar_int("PRAGMA user_version");
  const auto app = db.scalar_int("PRAGMA application_id");
  const auto tables = db.scalar_int("SELECT count(*) FROM sqlite_schema");
  if ((version > 0 || tables > 0) && app != kApplicationId)
    throw Error(fmt::format("{}: not an lpbf campaign database (application_id {:#x}, expected {:#x})", path, app, kApplicationId));
  if (version > latest_schema_version())
    throw Error(fmt::format("{}: database schema version {} is newer than this lpbf knows ({}): use a newer lpbf; "
                            "nothing was changed",
                            path, version, latest_schema_version()));
}

}  // namespace

std::string view_column_for(const std::string& key) {
  if (auto it = typed_axes().find(key); it != typed_axes().end() && key != "powder.seed") return it->second;
  const auto last = key.substr(key.find('.') + 1);
  int uses = 0;
  for (const auto& k : io::scene_schema()) uses += k.key.substr(k.key.find('.') + 1) == last;
  if (uses == 1 && !reserved_columns().count(last)) return last;
  return "\"" + key + "\"";
}

std::string results_view_sql() {
  std::string params;
  for (const auto& k : io::scene_schema()) {
    const auto col = view_column_for(k.key);
    const auto dot = k.key.find('.');
    const auto axis = typed_axes().find(k.key);
    const std::string expr = axis != typed_axes().end()
                                 ? "c." + axis->second
                                 : fmt::format("json_extract(c.key_json, '$.scene.{}.{}')", k.key.substr(0, dot), k.key.substr(dot + 1));
    params += fmt::format("  {} AS {},\n", expr, col);
  }
  std::string outputs;
  for (const auto& c : summary_columns()) outputs += fmt::format("  r.{},\n", c.column);
  return fmt::format(
      "DROP VIEW IF EXISTS campaign_results;\n"
      "DROP VIEW IF EXISTS results;\n"
      "-- One row per finished (status ok) case: its parameters, then the summary quantities.\n"
      "CREATE VIEW results AS SELECT\n  c.case_id AS case_id,\n{}{}"
      "  a.wall_s AS wall_s, a.cpu_user_s + a.cpu_sys_s AS cpu_s, a.max_rss_kB AS max_rss_kB,\n"
      "  a.solver_version AS solver_version, a.host AS host, a.finished_utc AS finished_utc, c.bed_id AS bed_id\n"
      "FROM result r JOIN case_ c ON c.case_id = r.case_id JOIN attempt a ON a.attempt_id = r.attempt_id\n"
      "WHERE r.status = 'ok';\n"
      "-- The same per campaign design point (a case serving two campaigns appears in both).\n"
      "CREATE VIEW campaign_results AS SELECT k.name AS campaign, p.point_index AS point_index, res.*\n"
      "FROM point p JOIN campaign k ON k.campaign_id = p.campaign_id JOIN results res ON res.case_id = p.case_id;\n",
      params, outputs);
}

namespace {

// SQLite puts the -wal and -shm beside the file a symlink names.
fs::path real_path(const std::string& path) {
  std::error_code ec;
  const auto real = fs::weakly_canonical(fs::absolute(path), ec);
  return ec ? fs::absolute(path) : real;
}

fs::path directory_of(const std::string& path) { return real_path(path).parent_path(); }

bool has_content(const fs::path& p) {
  std::error_code ec;
  const auto size = fs::file_size(p, ec);
  return !ec && size > 0;
}

// quick_check before the first write: a damaged file is left exactly as it was found.
void refuse_damaged(Db& db, const std::string& path) {
  std::string verdict;
  try {
    Stmt s(db, "PRAGMA quick_check(1)");
    verdict = s.step() ? s.text(0) : "no verdict";
  } catch (const Error&) {
    verdict = sqlite3_errmsg(db.raw());
  }
  if (verdict != "ok")
    throw Error(fmt::format("{}: the database is damaged ({}); nothing was changed. `lpbf db check --db {}` lists what "
                            "is wrong; restore it from a snapshot or a backup",
                            path, verdict, path));
}

// A WAL database needs its -shm beside it; where the directory cannot take one (read-only
// mount, no write permission), a cleanly closed database (no -wal with content) is read as
// immutable. With committed rows still in the -wal that view would miss them, so refuse.
std::unique_ptr<Db> open_readable(const std::string& path) {
  auto db = std::make_unique<Db>(path, Db::Mode::ReadOnly);
  try {
    db->scalar_int("SELECT count(*) FROM sqlite_schema");  // the file (and -shm) are opened here
    return db;
  } catch (const Error&) {
    const auto dir = directory_of(path);
    // EROFS shows as SQLITE_CANTOPEN, EACCES on the -shm as SQLITE_READONLY.
    const int code = db->error_code();
    if ((code != SQLITE_CANTOPEN && code != SQLITE_READONLY) || ::access(dir.c_str(), W_OK) == 0) throw;
    if (has_content(real_path(path).string() + "-wal"))
      throw Error(fmt::format("{}: cannot read: its directory {} is not writable and {}-wal holds changes not yet in the "
                              "database; open it once where the directory is writable",
                              path, dir.string(), path));
  }
  return std::make_unique<Db>(path, Db::Mode::Immutable);
}

}  // namespace

void require_writable_directory(const std::string& path) {
  // The nearest existing ancestor: a writer creates missing directories itself.
  auto dir = directory_of(path);
  while (!fs::exists(dir) && dir.has_parent_path() && dir.parent_path() != dir) dir = dir.parent_path();
  if (::access(dir.c_str(), W_OK) != 0)
    throw Error(fmt::format("{}: directory {} is not writable ({}); a writer needs it for the database and its -wal/-shm "
                            "files (readers work without)",
                            path, dir.string(), std::strerror(errno)));
}

bool is_new_database(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec) || fs::file_size(path, ec) == 0) return true;
  try {
    auto db = open_readable(path);
    return db->scalar_int("PRAGMA user_version") == 0 && db->scalar_int("SELECT count(*) FROM sqlite_schema") == 0;
  } catch (const Error&) {
    return false;  // not SQLite, or unreadable: the open that follows says why
  }
}

std::unique_ptr<Db> open_writer(const std::string& path) {
  if (path != kInMemory) require_writable_directory(path);
  auto db = std::make_unique<Db>(path, Db::Mode::ReadWrite);
  check_version(*db, path);  // before anything is written
  refuse_damaged(*db, path);
  db->exec("PRAGMA journal_mode = WAL");
  db->exec("PRAGMA synchronous = NORMAL");
  Transaction tx(*db);
  const auto version = db->scalar_int("PRAGMA user_version");
  for (const auto& m : kMigrations)
    if (m.version > version) {
      try {
        db->exec(m.sql);
      } catch (const Error& e) {
        throw Error(fmt::format("migration {} failed: {}", m.name, e.what()));
      }
    }
  db->exec(fmt::format("PRAGMA user_version = {}", latest_schema_version()));
  db->exec(fmt::format("PRAGMA application_id = {}", kApplicationId));
  db->exec(results_view_sql());
  tx.commit();
  return db;
}

std::unique_ptr<Db> open_reader(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw Error(fmt::format("{}: no such database", path));
  auto db = open_readable(path);
  check_version(*db, path);
  if (db->scalar_int("PRAGMA user_version") == 0) throw Error(fmt::format("{}: empty database (no campaign has run into it)", path));
  db->exec("PRAGMA query_only = 1");
  return db;
}

}  // namespace lpbf::campaign
