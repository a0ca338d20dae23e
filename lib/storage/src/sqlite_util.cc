#include "sqlite_util.h"

#include <sqlite3.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "absl/time/clock.h"
#include "calib/base/status_macros.h"

namespace calib::storage {

int64_t NowMs() { return absl::ToUnixMillis(absl::Now()); }

absl::Status SqlError(sqlite3* db, absl::string_view what) {
  return absl::InternalError(absl::StrCat("storage: ", what, ": ", sqlite3_errmsg(db)));
}

// --- Stmt --------------------------------------------------------------------------

Stmt::Stmt(Stmt&& o) noexcept
    : db_(o.db_), stmt_(std::exchange(o.stmt_, nullptr)), bind_rc_(o.bind_rc_) {}

Stmt& Stmt::operator=(Stmt&& o) noexcept {
  if (this != &o) {
    if (stmt_ != nullptr) sqlite3_finalize(stmt_);
    db_ = o.db_;
    stmt_ = std::exchange(o.stmt_, nullptr);
    bind_rc_ = o.bind_rc_;
  }
  return *this;
}

Stmt::~Stmt() {
  if (stmt_ != nullptr) sqlite3_finalize(stmt_);
}

Stmt& Stmt::Bind(int i, int64_t v) {
  Check(sqlite3_bind_int64(stmt_, i, v));
  return *this;
}

Stmt& Stmt::Bind(int i, double v) {
  Check(sqlite3_bind_double(stmt_, i, v));
  return *this;
}

Stmt& Stmt::Bind(int i, const std::string& v) {
  Check(sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  return *this;
}

Stmt& Stmt::BindBlob(int i, const std::string& v) {
  Check(sqlite3_bind_blob64(stmt_, i, v.data(), v.size(), SQLITE_TRANSIENT));
  return *this;
}

Stmt& Stmt::BindBlobNoCopy(int i, const std::string& v) {
  Check(sqlite3_bind_blob64(stmt_, i, v.data(), v.size(), SQLITE_STATIC));
  return *this;
}

absl::StatusOr<bool> Stmt::Step() {
  if (bind_rc_ != SQLITE_OK) return SqlError(db_, "bind");
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  if (rc == SQLITE_BUSY) {
    return absl::UnavailableError(
        absl::StrCat("storage: database is locked by another process: ", sqlite3_errmsg(db_)));
  }
  return SqlError(db_, "step");
}

namespace {

// The bytes of column `c` (TEXT or BLOB); `data` is sqlite3_column_text/blob's pointer.
std::string Bytes(sqlite3_stmt* stmt, int c, const void* data) {
  return data == nullptr ? std::string()
                         : std::string(static_cast<const char*>(data),
                                       static_cast<std::size_t>(sqlite3_column_bytes(stmt, c)));
}

}  // namespace

std::string Stmt::Text(int c) const { return Bytes(stmt_, c, sqlite3_column_text(stmt_, c)); }
std::string Stmt::Blob(int c) const { return Bytes(stmt_, c, sqlite3_column_blob(stmt_, c)); }

// --- Connection --------------------------------------------------------------------

absl::StatusOr<std::unique_ptr<Connection>> Connection::Open(const std::string& path,
                                                             int busy_timeout_ms) {
  sqlite3* db = nullptr;
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX;
  const int rc = sqlite3_open_v2(path.c_str(), &db, flags, nullptr);
  // The handle is owned from here on, also when the open failed.
  std::unique_ptr<Connection> conn(new Connection(db));
  if (rc != SQLITE_OK) {
    return absl::InternalError(
        absl::StrCat("storage: cannot open database '", path,
                     "': ", db != nullptr ? sqlite3_errmsg(db) : "out of memory",
                     " (check that the data directory exists and is writable)"));
  }
  sqlite3_busy_timeout(db, busy_timeout_ms);
  sqlite3_extended_result_codes(db, 1);
  for (const char* pragma :
       {"PRAGMA journal_mode=WAL", "PRAGMA synchronous=NORMAL", "PRAGMA foreign_keys=ON"}) {
    if (absl::Status s = conn->Exec(pragma); !s.ok()) {
      return absl::InternalError(absl::StrCat("storage: '", path, "': ", s.message()));
    }
  }
  return conn;
}

Connection::~Connection() {
  if (db_ != nullptr) sqlite3_close_v2(db_);
}

absl::StatusOr<Stmt> Connection::Prepare(absl::string_view sql) {
  if (in_write_ && fail_at_ >= 0 && statement_index_++ == fail_at_) {
    fail_at_ = -1;
    return absl::InternalError(
        absl::StrCat("storage: injected failure before statement: ", sql.substr(0, 40)));
  }
  sqlite3_stmt* stmt = nullptr;
  const int rc = sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &stmt, nullptr);
  if (rc != SQLITE_OK) return SqlError(db_, absl::StrCat("prepare '", sql, "'"));
  return Stmt(db_, stmt);
}

absl::Status Connection::Exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    absl::Status s =
        absl::InternalError(absl::StrCat("storage: ", err != nullptr ? err : sqlite3_errmsg(db_)));
    sqlite3_free(err);
    return s;
  }
  return absl::OkStatus();
}

absl::Status Connection::Write(const std::function<absl::Status()>& body) {
  if (absl::Status s = Exec("BEGIN IMMEDIATE"); !s.ok()) {
    fail_at_ = -1;
    return s;
  }
  in_write_ = true;
  statement_index_ = 0;
  absl::Status status = body();
  in_write_ = false;
  fail_at_ = -1;
  if (status.ok()) status = Exec("COMMIT");
  if (!status.ok()) Exec("ROLLBACK").IgnoreError();
  return status;
}

}  // namespace calib::storage
