#include "campaign/store/db_check.hpp"

#include <sqlite3.h>

#include <filesystem>

#include <fmt/core.h>

#include "solver/base/sha256.hpp"
#include "campaign/store/database.hpp"
#include "solver/base/error.hpp"

namespace lpbf::campaign {

namespace fs = std::filesystem;

namespace {

// Files recorded with a size and checksum: every artifact of a case and every cached bed.
void check_files(Db& db, std::string_view sql, std::string_view kind, bool verify, CheckReport& r) {
  Stmt s(db, sql);
  while (s.step()) {
    const std::string owner = s.text(0), path = s.text(1);
    const auto bytes = s.is_null(2) ? -1 : s.i64(2);
    const std::string sha = s.is_null(3) ? "" : s.text(3);
    std::error_code ec;
    const auto size = fs::file_size(path, ec);
    if (ec) {
      r.findings.push_back({std::string(kind) + "_missing", fmt::format("{} {}: {} does not exist", kind, owner, path)});
    } else if (bytes >= 0 && static_cast<std::int64_t>(size) != bytes) {
      r.findings.push_back({std::string(kind) + "_size",
                            fmt::format("{} {}: {} has {} bytes, {} recorded", kind, owner, path, size, bytes)});
    } else if (verify && !sha.empty() && sha256_file(path) != sha) {
      r.findings.push_back({std::string(kind) + "_checksum",
                            fmt::format("{} {}: {} does not match its recorded SHA-256", kind, owner, path)});
    }
  }
}

// integrity_check lists what it found and then, on a badly damaged file, fails itself.
void check_integrity(Db& db, CheckReport& r) {
  try {
    Stmt s(db, "PRAGMA integrity_check");
    while (s.step())
      if (s.text(0) != "ok") r.findings.push_back({"integrity", s.text(0)});
  } catch (const Error&) {
    if (db.error_code() != SQLITE_CORRUPT) throw;
    r.findings.push_back({"integrity", "integrity_check stopped: the database disk image is malformed"});
  }
}

}  // namespace

CheckReport check_database(const std::string& path, bool verify_checksums) {
  auto handle = open_reader(path);
  Db& db = *handle;
  CheckReport r;
  r.schema_version = static_cast<int>(db.scalar_int("PRAGMA user_version"));
  check_integrity(db, r);
  if (!r.ok()) return r;  // reading the damaged tables would only fail with "malformed"
  {
    Stmt s(db, "PRAGMA foreign_key_check");
    while (s.step())
      r.findings.push_back({"foreign_key", fmt::format("table {} rowid {} references a missing row of {}", s.text(0),
                                                       s.is_null(1) ? std::string("?") : std::to_string(s.i64(1)),
                                                       s.text(2))});
  }
  r.cases = db.scalar_int("SELECT count(*) FROM case_");
  r.attempts = db.scalar_int("SELECT count(*) FROM attempt");
  r.results = db.scalar_int("SELECT count(*) FROM result");
  r.artifacts = db.scalar_int("SELECT count(*) FROM artifact");
  check_files(db, "SELECT case_id || '/' || kind, path, bytes, sha256 FROM artifact", "artifact", verify_checksums, r);
  check_files(db, "SELECT bed_id, path, bytes, sha256 FROM bed WHERE status = 'ok' AND path IS NOT NULL", "bed",
              verify_checksums, r);
  return r;
}

void snapshot_database(const std::string& path, const std::string& out_path) {
  open_reader(path);  // exists, is an lpbf database, schema not newer than this lpbf
  // VACUUM INTO only reads the source, but SQLite refuses it on a read-only/query_only handle.
  Db db(path, Db::Mode::ReadWrite);
  if (fs::exists(out_path)) throw Error(fmt::format("db snapshot: {} exists; choose a new file name", out_path));
  Stmt s(db, "VACUUM INTO ?1");
  s.bind(1, out_path);
  s.run();
}

}  // namespace lpbf::campaign
