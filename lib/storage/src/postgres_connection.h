// The PostgreSQL implementation of the store's SQL layer (sql_connection.h), on libpqxx
// (which stays in postgres_connection.cc). Internal: only lib/storage/src includes this
// header.
//
// Statements run with parameters in text format (`?` becomes `$1`, `$2`, ...); blobs are
// bytea, sent as hex text. Outside a write every statement is its own transaction. A
// lost connection is reopened (once per statement) outside a write; inside a write
// the write fails (Unavailable) and nothing of it is stored.
#ifndef CALIB_STORAGE_SRC_POSTGRES_CONNECTION_H_
#define CALIB_STORAGE_SRC_POSTGRES_CONNECTION_H_

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "sql_connection.h"

namespace calib::storage {

// `url` with its password (user:PASSWORD@ or password=...) replaced by "***", for messages.
std::string RedactPostgresUrl(absl::string_view url);

class PostgresConnection final : public Connection {
 public:
  // Connects to `url` (a libpq connection URI, postgresql://user@host:port/db?..., or
  // key=value string) with lock_timeout `lock_timeout_ms` (0: wait forever).
  // InvalidArgument for a malformed URL, Unavailable when the server cannot be reached or
  // refuses the login (the message names the redacted URL and libpq's reason).
  static absl::StatusOr<std::unique_ptr<PostgresConnection>> Open(const std::string& url,
                                                                  int lock_timeout_ms);
  ~PostgresConnection() override;

  absl::Status Exec(const std::string& sql) override;
  int Changes() const override;
  // The BIGSERIAL's sequence: nextval never returns a value twice (a rolled-back write
  // leaves a gap in the ids, never a reuse).
  const char* NextSeqSql() const override {
    return "SELECT nextval(pg_get_serial_sequence(?, 'seq'))";
  }

  const char* LockRowsSkipLockedSql() const override { return " FOR UPDATE SKIP LOCKED"; }

  struct State;  // the libpqxx connection and the write state (postgres_connection.cc)

 protected:
  absl::StatusOr<std::unique_ptr<StmtImpl>> PrepareImpl(absl::string_view sql) override;
  const char* BeginSql() const override { return "BEGIN"; }

 private:
  explicit PostgresConnection(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace calib::storage

#endif  // CALIB_STORAGE_SRC_POSTGRES_CONNECTION_H_
