#pragma once
// Thin RAII over the SQLite C API: a connection, prepared statements with typed binds, and
// BEGIN IMMEDIATE transactions (campaign-notes §3.1: a deferred read-then-write transaction
// can fail with SQLITE_BUSY_SNAPSHOT, which busy_timeout does not cure).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

struct sqlite3;
struct sqlite3_stmt;

namespace lpbf::campaign {

class Db;

class Stmt {
 public:
  Stmt(Db& db, std::string_view sql);
  ~Stmt();
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  Stmt(Stmt&& o) noexcept;

  Stmt& bind(int i, std::int64_t v);
  Stmt& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Stmt& bind(int i, double v);
  Stmt& bind(int i, std::string_view v);
  Stmt& bind(int i, const char* v) { return bind(i, std::string_view(v)); }
  Stmt& bind(int i, const std::string& v) { return bind(i, std::string_view(v)); }
  Stmt& bind_null(int i);
  template <class T>
  Stmt& bind(int i, const std::optional<T>& v) {
    return v ? bind(i, *v) : bind_null(i);
  }

  bool empty() const { return s_ == nullptr; }  // the SQL held only whitespace and comments
  bool read_only() const;      // sqlite3_stmt_readonly: stepping it writes no database file
  std::size_t consumed() const { return consumed_; }  // bytes of the SQL text this statement used

  bool step();                 // true while a row is available
  void run();                  // step to completion, then reset (for INSERT/UPDATE)
  void reset();

  int columns() const;
  std::string name(int c) const;
  bool is_null(int c) const;
  int type(int c) const;       // SQLITE_INTEGER, SQLITE_FLOAT, SQLITE_TEXT, SQLITE_BLOB, SQLITE_NULL
  std::int64_t i64(int c) const;
  double f64(int c) const;
  std::string text(int c) const;

 private:
  Db* db_;
  sqlite3_stmt* s_ = nullptr;
  std::size_t consumed_ = 0;
};

class Db {
 public:
  // Immutable: read-only and promising SQLite the file cannot change, so it needs no -shm
  // (a cleanly closed database in a directory this process cannot write).
  enum class Mode { ReadOnly, ReadWrite, Immutable };
  Db(const std::string& path, Mode mode);
  ~Db();
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;

  void exec(std::string_view sql);
  std::int64_t scalar_int(std::string_view sql);
  std::int64_t last_insert_id() const;
  int error_code() const;      // primary result code of the last failed call (SQLITE_CANTOPEN, ...)
  sqlite3* raw() { return db_; }
  const std::string& path() const { return path_; }
  [[noreturn]] void fail(std::string_view what) const;

 private:
  std::string error_text(std::string_view sqlite_message) const;

  sqlite3* db_ = nullptr;
  std::string path_;
};

// BEGIN IMMEDIATE ... COMMIT; rolls back if destroyed uncommitted (an exception unwound it).
class Transaction {
 public:
  explicit Transaction(Db& db);
  ~Transaction();
  void commit();

 private:
  Db& db_;
  bool done_ = false;
};

}  // namespace lpbf::campaign
