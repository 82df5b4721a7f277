#include "campaign/store/sqlite.hpp"

#include <sqlite3.h>

#include <cctype>
#include <cstring>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::campaign {

namespace {

// "file:" URI of a path with immutable=1 (RFC 3986 escapes, so '?', '#' and '%' in names survive).
std::string immutable_uri(const std::string& path) {
  std::string uri = "file:";
  for (const unsigned char c : path) {
    if (std::isalnum(c) || std::strchr("/-._~", c)) uri += static_cast<char>(c);
    else uri += fmt::format("%{:02X}", c);
  }
  return uri + "?immutable=1";
}

}  // namespace

Db::Db(const std::string& path, Mode mode) : path_(path) {
  const int flags = mode == Mode::ReadWrite  ? (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE)
                    : mode == Mode::ReadOnly ? SQLITE_OPEN_READONLY
                                             : (SQLITE_OPEN_READONLY | SQLITE_OPEN_URI);
  const std::string name = mode == Mode::Immutable ? immutable_uri(path) : path;
  if (sqlite3_open_v2(name.c_str(), &db_, flags | SQLITE_OPEN_NOMUTEX, nullptr) != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw Error(fmt::format("{}: cannot open database: {}", path, msg));
  }
  // Every connection, reader or writer: wait for a lock instead of failing at once.
  sqlite3_busy_timeout(db_, 10000);
  exec("PRAGMA foreign_keys = ON");
}

Db::~Db() { sqlite3_close_v2(db_); }

int Db::error_code() const { return sqlite3_errcode(db_) & 0xff; }

// A damaged file gets the command that says how badly, whichever statement ran into it.
std::string Db::error_text(std::string_view sqlite_message) const {
  if (error_code() != SQLITE_CORRUPT) return std::string(sqlite_message);
  return fmt::format("{} (the database is damaged: `lpbf db check --db {}` lists what is wrong)", sqlite_message, path_);
}

void Db::fail(std::string_view what) const {
  throw Error(fmt::format("{}: {}: {}", path_, what, error_text(sqlite3_errmsg(db_))));
}

void Db::exec(std::string_view sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, std::string(sql).c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "?";
    sqlite3_free(err);
    throw Error(fmt::format("{}: {}", path_, error_text(msg)));
  }
}

std::int64_t Db::scalar_int(std::string_view sql) {
  Stmt s(*this, sql);
  return s.step() ? s.i64(0) : 0;
}

std::int64_t Db::last_insert_id() const { return sqlite3_last_insert_rowid(db_); }

Stmt::Stmt(Db& db, std::string_view sql) : db_(&db) {
  const char* tail = nullptr;
  if (sqlite3_prepare_v2(db.raw(), sql.data(), static_cast<int>(sql.size()), &s_, &tail) != SQLITE_OK)
    db.fail(fmt::format("SQL error in '{}'", sql));
  consumed_ = tail ? static_cast<std::size_t>(tail - sql.data()) : sql.size();
}

Stmt::Stmt(Stmt&& o) noexcept : db_(o.db_), s_(o.s_), consumed_(o.consumed_) { o.s_ = nullptr; }

bool Stmt::read_only() const { return sqlite3_stmt_readonly(s_) != 0; }

Stmt::~Stmt() { sqlite3_finalize(s_); }

Stmt& Stmt::bind(int i, std::int64_t v) {
  sqlite3_bind_int64(s_, i, v);
  return *this;
}
Stmt& Stmt::bind(int i, double v) {
  sqlite3_bind_double(s_, i, v);
  return *this;
}
Stmt& Stmt::bind(int i, std::string_view v) {
  sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  return *this;
}
Stmt& Stmt::bind_null(int i) {
  sqlite3_bind_null(s_, i);
  return *this;
}

bool Stmt::step() {
  const int rc = sqlite3_step(s_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  db_->fail("statement failed");
}

void Stmt::run() {
  while (step()) {
  }
  reset();
}

void Stmt::reset() {
  sqlite3_reset(s_);
  sqlite3_clear_bindings(s_);
}

int Stmt::columns() const { return sqlite3_column_count(s_); }
std::string Stmt::name(int c) const { return sqlite3_column_name(s_, c); }
bool Stmt::is_null(int c) const { return sqlite3_column_type(s_, c) == SQLITE_NULL; }
int Stmt::type(int c) const { return sqlite3_column_type(s_, c); }
std::int64_t Stmt::i64(int c) const { return sqlite3_column_int64(s_, c); }
double Stmt::f64(int c) const { return sqlite3_column_double(s_, c); }
std::string Stmt::text(int c) const {
  const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(s_, c));
  return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(s_, c))) : std::string{};
}

Transaction::Transaction(Db& db) : db_(db) { db_.exec("BEGIN IMMEDIATE"); }

Transaction::~Transaction() {
  if (!done_) sqlite3_exec(db_.raw(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::commit() {
  db_.exec("COMMIT");
  done_ = true;
}

}  // namespace lpbf::campaign
