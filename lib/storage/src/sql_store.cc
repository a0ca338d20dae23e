// The parts of SqlStore shared by the entity files.
#include "sql_store.h"

#include <mutex>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "calib/base/status_macros.h"
#include "schema.h"
#include "sql_connection.h"

namespace calib::storage {

absl::StatusOr<int> SqlStore::SchemaVersion() {
  std::lock_guard<std::mutex> lock(mu_);
  return ReadSchemaVersion(*db_);
}

void SqlStore::FailNextWriteForTesting(int statement_index) {
  std::lock_guard<std::mutex> lock(mu_);
  db_->FailBeforeStatement(statement_index);
}

absl::Status SqlStore::RequireSession(const std::string& session_id) {
  ASSIGN_OR_RETURN(Stmt s, db_->Prepare("SELECT 1 FROM sessions WHERE session_id = ?"));
  s.Bind(1, session_id);
  ASSIGN_OR_RETURN(const bool exists, s.Step());
  if (!exists) return absl::NotFoundError(absl::StrCat("session '", session_id, "' not found"));
  return absl::OkStatus();
}

}  // namespace calib::storage
