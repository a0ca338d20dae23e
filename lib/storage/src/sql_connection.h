// The SQL layer the store's entity code is written against, with one implementation per
// database engine (sqlite_util.h, postgres_connection.h): a prepared statement (chained
// binds, typed column reads), a connection (statements, write transactions, the next id
// of a numbered table, one-shot failure injection for tests). Internal: only
// lib/storage/src includes this header.
//
// SQL given to Prepare uses `?` placeholders (numbered 1, 2, ... by position) and only
// what SQLite and PostgreSQL both accept: no `?` inside string literals.
#ifndef CALIB_STORAGE_SRC_SQL_CONNECTION_H_
#define CALIB_STORAGE_SRC_SQL_CONNECTION_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "calib/base/status_macros.h"

namespace calib::storage {

// Now, Unix epoch milliseconds.
int64_t NowMs();

// What an engine implements for one prepared statement (see Stmt).
class StmtImpl {
 public:
  virtual ~StmtImpl() = default;
  virtual void BindInt(int i, int64_t v) = 0;
  virtual void BindDouble(int i, double v) = 0;
  virtual void BindText(int i, const std::string& v) = 0;
  virtual void BindBlob(int i, const std::string& v) = 0;
  // Without the engine's own copy where it can (SQLite); `v` must stay alive and unchanged
  // until the statement's last Step. Engines that must copy anyway keep this default.
  virtual void BindBlobNoCopy(int i, const std::string& v) { BindBlob(i, v); }
  virtual absl::StatusOr<bool> Step() = 0;
  virtual int64_t Int(int c) const = 0;
  virtual double Double(int c) const = 0;
  virtual std::string Text(int c) const = 0;
  virtual std::string Blob(int c) const = 0;
};

// A prepared statement. Binds are 1-based and chain; a failed bind is reported by the
// next Step(). Column reads are 0-based and valid while Step() reports a row; a NULL
// reads as 0 or empty.
class Stmt {
 public:
  Stmt() = default;
  explicit Stmt(std::unique_ptr<StmtImpl> impl) : impl_(std::move(impl)) {}

  Stmt& Bind(int i, int64_t v) {
    impl_->BindInt(i, v);
    return *this;
  }
  Stmt& Bind(int i, int v) { return Bind(i, static_cast<int64_t>(v)); }
  Stmt& Bind(int i, double v) {
    impl_->BindDouble(i, v);
    return *this;
  }
  Stmt& Bind(int i, const std::string& v) {  // TEXT
    impl_->BindText(i, v);
    return *this;
  }
  Stmt& BindBlob(int i, const std::string& v) {
    impl_->BindBlob(i, v);
    return *this;
  }
  // For a large blob (a compressed scan): see StmtImpl::BindBlobNoCopy.
  Stmt& BindBlobNoCopy(int i, const std::string& v) {
    impl_->BindBlobNoCopy(i, v);
    return *this;
  }

  // True when a row is available, false when done. Unavailable when the database cannot
  // be reached or is locked by another process past the timeout; InvalidArgument for a
  // value the database refuses; Internal for any other failure.
  absl::StatusOr<bool> Step() { return impl_->Step(); }
  // Steps once, ignoring any row (INSERT, UPDATE, DELETE).
  absl::Status Run() { return Step().status(); }

  int64_t Int(int c) const { return impl_->Int(c); }
  double Double(int c) const { return impl_->Double(c); }
  std::string Text(int c) const { return impl_->Text(c); }
  std::string Blob(int c) const { return impl_->Blob(c); }

 private:
  std::unique_ptr<StmtImpl> impl_;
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

// A row's first column as text, for ReadAll of a one-column query.
inline absl::StatusOr<std::string> FirstText(const Stmt& s) { return s.Text(0); }

// One database connection. Not thread-safe: the owner serializes calls.
class Connection {
 public:
  virtual ~Connection() = default;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Prepares one statement. Inside Write() this is where an armed injected failure fires.
  absl::StatusOr<Stmt> Prepare(absl::string_view sql);
  // Runs `sql` (one or more statements, no parameters, no results). Internal with the
  // database's message.
  virtual absl::Status Exec(const std::string& sql) = 0;
  // Runs `body` in one write transaction; rolls back when `body` or COMMIT fails and
  // returns that error. Disarms FailBeforeStatement.
  absl::Status Write(const std::function<absl::Status()>& body);
  // Rows changed by the last INSERT, UPDATE or DELETE.
  virtual int Changes() const = 0;
  // A query with one parameter, a table name, whose one row holds the next value of the
  // table's INTEGER `seq` column (never a value used before, also after deletes).
  virtual const char* NextSeqSql() const = 0;

  // Appended to a SELECT inside a write: locks the rows it returns for the rest of the
  // write and skips rows another write has locked (" FOR UPDATE SKIP LOCKED"); empty
  // where writes are serialized anyway (SQLite).
  virtual const char* LockRowsSkipLockedSql() const = 0;

  // The next Write() fails (Internal) just before its `statement_index`-th Prepare.
  void FailBeforeStatement(int statement_index) { fail_at_ = statement_index; }

 protected:
  Connection() = default;
  virtual absl::StatusOr<std::unique_ptr<StmtImpl>> PrepareImpl(absl::string_view sql) = 0;
  // The statement that opens a write transaction ("BEGIN IMMEDIATE" for SQLite).
  virtual const char* BeginSql() const = 0;

 private:
  int fail_at_ = -1;
  int statement_index_ = 0;
  bool in_write_ = false;
};

}  // namespace calib::storage

#endif  // CALIB_STORAGE_SRC_SQL_CONNECTION_H_
