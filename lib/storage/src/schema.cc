#include "schema.h"

#include <algorithm>
#include <iterator>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "calib/storage/store.h"
#include "sql_connection.h"

namespace calib::storage {
namespace {

// kSqliteMigrations[v - 1] brings the SQLite schema from version v - 1 to v.
const char* const kSqliteMigrations[] = {
    // 1: the initial schema.
    R"sql(
CREATE TABLE robots (
  name TEXT PRIMARY KEY,
  model_text TEXT NOT NULL,
  description TEXT NOT NULL DEFAULT '',
  create_time_ms INTEGER NOT NULL
);
CREATE TABLE sessions (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  session_id TEXT NOT NULL UNIQUE,
  display_name TEXT NOT NULL DEFAULT '',
  robot_model TEXT NOT NULL,
  joint_count INTEGER NOT NULL,
  jig_leg_length_mm REAL NOT NULL,
  create_time_ms INTEGER NOT NULL
);
CREATE TABLE captures (
  session_id TEXT NOT NULL REFERENCES sessions(session_id) ON DELETE CASCADE,
  pose_id INTEGER NOT NULL,
  joints_deg TEXT NOT NULL,
  source INTEGER NOT NULL,
  state INTEGER NOT NULL,
  rejection_reason TEXT NOT NULL DEFAULT '',
  apex_x_mm REAL NOT NULL,
  apex_y_mm REAL NOT NULL,
  apex_z_mm REAL NOT NULL,
  feature_data BLOB,
  point_count INTEGER NOT NULL DEFAULT 0,
  create_time_ms INTEGER NOT NULL,
  PRIMARY KEY (session_id, pose_id)
);
CREATE TABLE scans (
  session_id TEXT NOT NULL,
  pose_id INTEGER NOT NULL,
  codec TEXT NOT NULL,
  raw_size INTEGER NOT NULL,
  data BLOB NOT NULL,
  PRIMARY KEY (session_id, pose_id),
  FOREIGN KEY (session_id, pose_id) REFERENCES captures(session_id, pose_id)
    ON DELETE CASCADE
);
CREATE TABLE jobs (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  job_id TEXT NOT NULL UNIQUE,
  session_id TEXT NOT NULL REFERENCES sessions(session_id) ON DELETE CASCADE,
  display_name TEXT NOT NULL DEFAULT '',
  state INTEGER NOT NULL,
  request_data BLOB,
  error_code INTEGER NOT NULL DEFAULT 0,
  error_message TEXT NOT NULL DEFAULT '',
  iteration INTEGER NOT NULL DEFAULT 0,
  max_iterations INTEGER NOT NULL DEFAULT 0,
  rms_mm REAL NOT NULL DEFAULT 0,
  stage TEXT NOT NULL DEFAULT '',
  attempt INTEGER NOT NULL DEFAULT 0,
  capture_count INTEGER NOT NULL DEFAULT 0,
  create_time_ms INTEGER NOT NULL,
  start_time_ms INTEGER NOT NULL DEFAULT 0,
  end_time_ms INTEGER NOT NULL DEFAULT 0,
  cancel_requested INTEGER NOT NULL DEFAULT 0
);
CREATE TABLE results (
  job_id TEXT PRIMARY KEY REFERENCES jobs(job_id) ON DELETE CASCADE,
  result_data BLOB,
  result_json TEXT NOT NULL DEFAULT ''
);
)sql",
    // 2: indexes for the job runner's state queries and per-session job listings.
    R"sql(
CREATE INDEX jobs_by_state ON jobs(state, seq);
CREATE INDEX jobs_by_session ON jobs(session_id, seq);
)sql",
    // 3: one copy of a result: result_data (the serialized calib.v1.CalibrationResult)
    // stays; the calibration library's JSON beside it goes.
    R"sql(
ALTER TABLE results DROP COLUMN result_json;
)sql",
    // 4: the name of the token that created a session (calibd --auth-tokens; '' without
    // authentication): a `cell` token may use only its own sessions.
    R"sql(
ALTER TABLE sessions ADD COLUMN owner TEXT NOT NULL DEFAULT '';
)sql",
    // 5: job leases (Store::ClaimJob): who holds a RUNNING job and until when (0: no
    // lease, a job started by StartJob).
    R"sql(
ALTER TABLE jobs ADD COLUMN lease_owner TEXT NOT NULL DEFAULT '';
ALTER TABLE jobs ADD COLUMN lease_expires_ms INTEGER NOT NULL DEFAULT 0;
)sql",
    // 6: a scan may be a file beside the database (scan_files.h) that this column names
    // (its data then empty); NULL: the scan is the data, as before.
    R"sql(
ALTER TABLE scans ADD COLUMN file_name TEXT;
)sql",
    // 7: the other markers of a measured capture (CaptureRecord::markers), as exact text.
    R"sql(
ALTER TABLE captures ADD COLUMN markers TEXT NOT NULL DEFAULT '';
)sql",
};
static_assert(std::size(kSqliteMigrations) == kLatestSchemaVersion,
              "one migration per schema version");

}  // namespace

Migrations SqliteMigrations() { return kSqliteMigrations; }

absl::StatusOr<int> ReadSchemaVersion(Connection& db) {
  ASSIGN_OR_RETURN(Stmt s, db.Prepare("SELECT MAX(version) FROM schema_version"));
  ASSIGN_OR_RETURN(const bool row, s.Step());
  return row ? static_cast<int>(s.Int(0)) : 0;
}

absl::Status MigrateSchema(Connection& db, Migrations migrations, int target_version,
                           const std::string& where) {
  const std::string& path = where;
  if (absl::Status s =
          db.Exec("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER PRIMARY KEY, "
                  "applied_time_ms BIGINT NOT NULL)");
      !s.ok()) {
    return absl::InternalError(absl::StrCat("storage: '", path, "': ", s.message()));
  }
  ASSIGN_OR_RETURN(const int version, ReadSchemaVersion(db));
  const int latest = static_cast<int>(migrations.size());
  if (version > latest) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "database '%s' has schema version %d, newer than this build supports (%d): run "
        "a newer calibd or point it at another database (--data-dir, --database-url)",
        path, version, latest));
  }
  for (int v = version + 1; v <= std::min(target_version, latest); ++v) {
    absl::Status s = db.Write([&]() -> absl::Status {
      RETURN_IF_ERROR(db.Exec(migrations[v - 1]));
      ASSIGN_OR_RETURN(Stmt ins, db.Prepare("INSERT INTO schema_version(version, applied_time_ms) "
                                            "VALUES(?, ?)"));
      ins.Bind(1, v).Bind(2, NowMs());
      return ins.Run();
    });
    if (!s.ok()) {
      return absl::InternalError(absl::StrFormat(
          "storage: migration to schema version %d of '%s' failed: %s", v, path, s.message()));
    }
  }
  return absl::OkStatus();
}

}  // namespace calib::storage
