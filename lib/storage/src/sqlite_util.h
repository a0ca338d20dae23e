// SQLite helpers of the storage backend: a prepared statement (RAII, chained binds, typed
// column reads), a connection (pragmas, one-shot failure injection for tests) and its
// write transaction guard. Internal: only lib/storage/src includes this header.
#ifndef CALIB_STORAGE_SRC_SQLITE_UTIL_H_
#define CALIB_STORAGE_SRC_SQLITE_UTIL_H_

#include <sqlite3.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "calib/base/status_macros.h"

namespace calib::storage {

// Now, Unix epoch milliseconds.
int64_t NowMs();

// Internal("storage: <what>: <SQLite's message>").
absl::Status SqlError(sqlite3* db, absl::string_view what);

// A prepared statement. Binds are 1-based and chain; a failed bind is reported by the
// next Step(). Column reads are 0-based and valid while Step() reports a row.
class Stmt {
 public:
  Stmt() = default;
  Stmt(sqlite3* db, sqlite3_stmt* stmt) : db_(db), stmt_(stmt) {}
  Stmt(Stmt&& o) noexcept;
  Stmt& operator=(Stmt&& o) noexcept;
  ~Stmt();

  Stmt& Bind(int i, int64_t v);
  Stmt& Bind(int i, int v) { return Bind(i, static_cast<int64_t>(v)); }
  Stmt& Bind(int i, double v);
  Stmt& Bind(int i, const std::string& v);  // TEXT
  Stmt& BindBlob(int i, const std::string& v);
  // Without SQLite's copy: `v` must stay alive and unchanged until the statement's last
  // Step (for a large blob, e.g. a compressed scan).
  Stmt& BindBlobNoCopy(int i, const std::string& v);

  // True when a row is available, false when done. Unavailable when another process
  // holds the lock past the busy timeout; Internal for any other failure.
  absl::StatusOr<bool> Step();
  // Steps once, ignoring any row (INSERT, UPDATE, DELETE).
  absl::Status Run() { return Step().status(); }

  int64_t Int(int c) const { return sqlite3_column_int64(stmt_, c); }
  double Double(int c) const { return sqlite3_column_double(stmt_, c); }
  std::string Text(int c) const;
  std::string Blob(int c) const;

 private:
  void Check(int rc) {
    if (rc != SQLITE_OK && bind_rc_ == SQLITE_OK) bind_rc_ = rc;
  }
  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
  int bind_rc_ = SQLITE_OK;
};

// Reads every remaining row of `s` with `read_row` (const Stmt& -> absl::StatusOr<R>).
template <typename R, typename ReadRow>
absl::StatusOr<std::vector<R>> ReadAll(Stmt& s, ReadRow read_row) {
  std::vector<R> out;
  while (true) {
    ASSIGN_OR_RETURN(const bool row, s.Step());
    if (!row) return out;
    ASSIGN_OR_RETURN(R record, read_row(s));
    out.push_back(std::move(record));
  }
}

// One SQLite connection. Not thread-safe: the owner serializes calls.
class Connection {
 public:
  // Opens (creating when missing) the database at `path` with the busy timeout, extended
  // result codes, WAL journal, synchronous=NORMAL and foreign keys on. Internal (with the
  // path and SQLite's message) when it cannot.
  static absl::StatusOr<std::unique_ptr<Connection>> Open(const std::string& path,
                                                          int busy_timeout_ms);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Prepares one statement. Inside Write() this is where an armed injected failure fires.
  absl::StatusOr<Stmt> Prepare(absl::string_view sql);
  // Runs `sql` (one or more statements, no results). Internal with SQLite's message.
  absl::Status Exec(const std::string& sql);
  // Runs `body` in one write transaction (BEGIN IMMEDIATE ... COMMIT); rolls back when
  // `body` or COMMIT fails and returns that error. Disarms FailBeforeStatement.
  absl::Status Write(const std::function<absl::Status()>& body);
  // Rows changed by the last INSERT, UPDATE or DELETE.
  int Changes() const { return sqlite3_changes(db_); }

  // The next Write() fails (Internal) just before its `statement_index`-th Prepare.
  void FailBeforeStatement(int statement_index) { fail_at_ = statement_index; }

 private:
  explicit Connection(sqlite3* db) : db_(db) {}
  sqlite3* db_;
  int fail_at_ = -1;
  int statement_index_ = 0;
  bool in_write_ = false;
};

}  // namespace calib::storage

#endif  // CALIB_STORAGE_SRC_SQLITE_UTIL_H_
