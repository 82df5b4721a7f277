#include "campaign/store/user_query.hpp"

#include <sqlite3.h>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::campaign {

namespace {

// ATTACH would read (or, on a writable connection, create) another file. Writes need no rule
// here: sqlite3_stmt_readonly refuses them, and denying SQLITE_UPDATE would also break the
// table-valued functions (json_each, pragma_table_info), whose declaration reports one.
int deny_attach(void*, int action, const char*, const char*, const char*, const char*) {
  return action == SQLITE_ATTACH || action == SQLITE_DETACH ? SQLITE_DENY : SQLITE_OK;
}

// Does `rest` hold anything but whitespace, comments and empty statements (";")?
bool holds_another_statement(Db& db, std::string_view rest) {
  while (!rest.empty()) {
    sqlite3_stmt* next = nullptr;
    const char* tail = nullptr;
    const int rc = sqlite3_prepare_v2(db.raw(), rest.data(), static_cast<int>(rest.size()), &next, &tail);
    sqlite3_finalize(next);
    if (rc != SQLITE_OK || next != nullptr || tail == nullptr || tail == rest.data()) return true;
    rest.remove_prefix(static_cast<std::size_t>(tail - rest.data()));
  }
  return false;
}

constexpr const char* kReadOnlyHint =
    "query runs one read-only statement (SELECT, WITH, EXPLAIN or a PRAGMA that reads) on this database; "
    "`lpbf db snapshot` writes a copy";

}  // namespace

Stmt prepare_user_query(Db& db, std::string_view sql) {
  sqlite3_set_authorizer(db.raw(), deny_attach, nullptr);
  auto s = [&] {
    try {
      return Stmt(db, sql);
    } catch (const Error&) {
      if (db.error_code() != SQLITE_AUTH) throw;
      throw Error(fmt::format("query: '{}' is not allowed (nothing was run): {}", sql, kReadOnlyHint));
    }
  }();
  if (s.empty()) throw Error("query: the SQL text holds no statement");
  if (holds_another_statement(db, sql.substr(s.consumed())))
    throw Error(fmt::format("query: give one statement; more follows the first in '{}' (nothing was run)", sql));
  if (!s.read_only()) throw Error(fmt::format("query: '{}' is not read-only (nothing was run): {}", sql, kReadOnlyHint));
  return s;
}

}  // namespace lpbf::campaign
