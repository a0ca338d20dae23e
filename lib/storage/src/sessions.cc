// SqlStore: sessions (ids "s-000001" from the table's seq: Connection::NextSeqSql).
#include <cstdint>
#include <limits>
#include <mutex>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "calib/storage/records.h"
#include "row_codec.h"
#include "sql_connection.h"
#include "sql_store.h"

namespace calib::storage {
namespace {

absl::Status CheckSessionLimit(Connection& db, int max_sessions) {
  if (max_sessions <= 0) return absl::OkStatus();
  ASSIGN_OR_RETURN(Stmt c, db.Prepare("SELECT COUNT(*) FROM sessions"));
  RETURN_IF_ERROR(c.Step());
  if (c.Int(0) >= max_sessions) {
    return absl::ResourceExhaustedError(
        absl::StrFormat("the server holds %d sessions, its limit (max_sessions %d): delete old "
                        "sessions or raise the limit",
                        c.Int(0), max_sessions));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<SessionRecord> SqlStore::CreateSession(const SessionRecord& session,
                                                      int max_sessions) {
  if (session.robot_model.empty()) {
    return absl::InvalidArgumentError("session robot_model is empty");
  }
  if (session.joint_count <= 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("session joint_count %d must be positive", session.joint_count));
  }
  std::lock_guard<std::mutex> lock(mu_);
  SessionRecord out = session;
  out.capture_count = 0;
  out.accepted_capture_count = 0;
  const absl::Status written = db_->Write([&]() -> absl::Status {
    RETURN_IF_ERROR(CheckSessionLimit(*db_, max_sessions));
    RETURN_IF_ERROR(InsertNumbered(*db_, kSessionTable, "s-", &SessionRecord::session_id, out));
    // The owner (schema v4) is written only when there is one: a database opened at an
    // older schema version (tests) takes ownerless sessions.
    if (out.owner.empty()) return absl::OkStatus();
    ASSIGN_OR_RETURN(Stmt o, db_->Prepare("UPDATE sessions SET owner = ? WHERE session_id = ?"));
    o.Bind(1, out.owner).Bind(2, out.session_id);
    return o.Run();
  });
  RETURN_IF_ERROR(written);
  return out;
}

absl::StatusOr<SessionRecord> SqlStore::GetSession(const std::string& session_id) {
  std::lock_guard<std::mutex> lock(mu_);
  ASSIGN_OR_RETURN(Stmt s, db_->Prepare(absl::StrCat(SessionSelect(options_.target_schema_version),
                                                     " WHERE s.session_id = ?")));
  s.Bind(1, session_id);
  ASSIGN_OR_RETURN(const bool found, s.Step());
  if (!found) {
    return absl::NotFoundError(absl::StrCat("session '", session_id,
                                            "' not found (ListSessions shows the known sessions)"));
  }
  return ReadSessionRow(s);
}

absl::StatusOr<Page<SessionRecord>> SqlStore::ListSessions(int page_size,
                                                           const std::string& page_token) {
  ASSIGN_OR_RETURN(const int64_t before,
                   PageCursor(page_size, page_token, std::numeric_limits<int64_t>::max()));
  std::lock_guard<std::mutex> lock(mu_);
  ASSIGN_OR_RETURN(Stmt s,
                   db_->Prepare(absl::StrCat(SessionSelect(options_.target_schema_version),
                                             " WHERE s.seq < ? ORDER BY s.seq DESC LIMIT ?")));
  s.Bind(1, before).Bind(2, page_size + 1);
  return ReadPage<SessionRecord>(s, page_size, /*key_column=*/0, ReadSessionRow);
}

absl::Status SqlStore::DeleteSession(const std::string& session_id) {
  std::vector<std::string> files;
  std::lock_guard<std::mutex> lock(mu_);
  RETURN_IF_ERROR(db_->Write([&]() -> absl::Status {
    RETURN_IF_ERROR(RequireSession(session_id));
    ASSIGN_OR_RETURN(Stmt a, db_->Prepare("SELECT job_id FROM jobs WHERE session_id = ? AND "
                                          "state IN (1, 2) LIMIT 1"));
    a.Bind(1, session_id);
    ASSIGN_OR_RETURN(const bool active, a.Step());
    if (active) {
      return absl::FailedPreconditionError(
          absl::StrCat("session '", session_id, "' has an active job '", a.Text(0),
                       "': cancel it (CancelJob) and wait until it is done, then delete"));
    }
    ASSIGN_OR_RETURN(files, ScanFilesOf(" WHERE session_id = ?", session_id));
    ASSIGN_OR_RETURN(Stmt d, db_->Prepare("DELETE FROM sessions WHERE session_id = ?"));
    d.Bind(1, session_id);
    return d.Run();
  }));
  if (scan_files_ != nullptr) scan_files_->Remove(files);
  return absl::OkStatus();
}

}  // namespace calib::storage
