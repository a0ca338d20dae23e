// Opening the SQLite store, and the parts of SqliteStore shared by the entity files.
#include "calib/storage/sqlite_store.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "calib/base/status_macros.h"
#include "calib/storage/store.h"
#include "row_codec.h"
#include "schema.h"
#include "sqlite_store_impl.h"
#include "sqlite_util.h"

namespace calib::storage {

absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(const std::string& path,
                                                       const OpenOptions& options) {
  RETURN_IF_ERROR(options.Validate());
  ASSIGN_OR_RETURN(std::unique_ptr<Connection> db, Connection::Open(path, options.busy_timeout_ms));
  RETURN_IF_ERROR(MigrateSchema(*db, options.target_schema_version, path));
  return std::make_unique<SqliteStore>(std::move(db), options);
}

absl::StatusOr<std::unique_ptr<Store>> Store::Open(const std::string& path,
                                                   const OpenOptions& options) {
  return OpenSqliteStore(path, options);
}

absl::StatusOr<int> SqliteStore::SchemaVersion() {
  std::lock_guard<std::mutex> lock(mu_);
  return ReadSchemaVersion(*db_);
}

void SqliteStore::FailNextWriteForTesting(int statement_index) {
  std::lock_guard<std::mutex> lock(mu_);
  db_->FailBeforeStatement(statement_index);
}

absl::Status SqliteStore::RequireSession(const std::string& session_id) {
  ASSIGN_OR_RETURN(Stmt s, db_->Prepare("SELECT 1 FROM sessions WHERE session_id = ?"));
  s.Bind(1, session_id);
  ASSIGN_OR_RETURN(const bool exists, s.Step());
  if (!exists) return absl::NotFoundError(absl::StrCat("session '", session_id, "' not found"));
  return absl::OkStatus();
}

}  // namespace calib::storage
