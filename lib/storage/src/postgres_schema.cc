// The PostgreSQL schema of the store and its versioned migrations (the runner and the
// rules are in schema.h). Its history starts at version 1 with every table and column of
// the SQLite schema's version 4 (kLatestSchemaVersion then), in PostgreSQL types: BIGINT
// for times and counts, DOUBLE PRECISION for millimetres, BYTEA for opaque bytes and
// scans, BIGSERIAL for the never-reused seq of sessions and jobs.
#include <iterator>

#include "calib/storage/postgres_store.h"
#include "schema.h"

namespace calib::storage {
namespace {

// kPostgresMigrations[v - 1] brings the PostgreSQL schema from version v - 1 to v.
const char* const kPostgresMigrations[] = {
    // 1: the initial schema.
    R"sql(
CREATE TABLE robots (
  name TEXT PRIMARY KEY,
  model_text TEXT NOT NULL,
  description TEXT NOT NULL DEFAULT '',
  create_time_ms BIGINT NOT NULL
);
CREATE TABLE sessions (
  seq BIGSERIAL PRIMARY KEY,
  session_id TEXT NOT NULL UNIQUE,
  display_name TEXT NOT NULL DEFAULT '',
  robot_model TEXT NOT NULL,
  joint_count INTEGER NOT NULL,
  jig_leg_length_mm DOUBLE PRECISION NOT NULL,
  create_time_ms BIGINT NOT NULL,
  owner TEXT NOT NULL DEFAULT ''
);
CREATE TABLE captures (
  session_id TEXT NOT NULL REFERENCES sessions(session_id) ON DELETE CASCADE,
  pose_id INTEGER NOT NULL,
  joints_deg TEXT NOT NULL,
  source INTEGER NOT NULL,
  state INTEGER NOT NULL,
  rejection_reason TEXT NOT NULL DEFAULT '',
  apex_x_mm DOUBLE PRECISION NOT NULL,
  apex_y_mm DOUBLE PRECISION NOT NULL,
  apex_z_mm DOUBLE PRECISION NOT NULL,
  feature_data BYTEA,
  point_count BIGINT NOT NULL DEFAULT 0,
  create_time_ms BIGINT NOT NULL,
  PRIMARY KEY (session_id, pose_id)
);
CREATE TABLE scans (
  session_id TEXT NOT NULL,
  pose_id INTEGER NOT NULL,
  codec TEXT NOT NULL,
  raw_size BIGINT NOT NULL,
  data BYTEA NOT NULL,
  PRIMARY KEY (session_id, pose_id),
  FOREIGN KEY (session_id, pose_id) REFERENCES captures(session_id, pose_id)
    ON DELETE CASCADE
);
CREATE TABLE jobs (
  seq BIGSERIAL PRIMARY KEY,
  job_id TEXT NOT NULL UNIQUE,
  session_id TEXT NOT NULL REFERENCES sessions(session_id) ON DELETE CASCADE,
  display_name TEXT NOT NULL DEFAULT '',
  state INTEGER NOT NULL,
  request_data BYTEA,
  error_code INTEGER NOT NULL DEFAULT 0,
  error_message TEXT NOT NULL DEFAULT '',
  iteration INTEGER NOT NULL DEFAULT 0,
  max_iterations INTEGER NOT NULL DEFAULT 0,
  rms_mm DOUBLE PRECISION NOT NULL DEFAULT 0,
  stage TEXT NOT NULL DEFAULT '',
  attempt INTEGER NOT NULL DEFAULT 0,
  capture_count INTEGER NOT NULL DEFAULT 0,
  create_time_ms BIGINT NOT NULL,
  start_time_ms BIGINT NOT NULL DEFAULT 0,
  end_time_ms BIGINT NOT NULL DEFAULT 0,
  cancel_requested INTEGER NOT NULL DEFAULT 0
);
CREATE INDEX jobs_by_state ON jobs(state, seq);
CREATE INDEX jobs_by_session ON jobs(session_id, seq);
CREATE TABLE results (
  job_id TEXT PRIMARY KEY REFERENCES jobs(job_id) ON DELETE CASCADE,
  result_data BYTEA
);
)sql",
    // 2: job leases (Store::ClaimJob): who holds a RUNNING job and until when (0: no
    // lease, a job started by StartJob).
    R"sql(
ALTER TABLE jobs ADD COLUMN lease_owner TEXT NOT NULL DEFAULT '';
ALTER TABLE jobs ADD COLUMN lease_expires_ms BIGINT NOT NULL DEFAULT 0;
)sql",
    // 3: scans are zstd-compressed already (scan_codec.h): TOAST keeps them out of line
    // without compressing them again (pglz on 10 MB of incompressible bytes cost ~100 ms
    // a scan write).
    R"sql(
ALTER TABLE scans ALTER COLUMN data SET STORAGE EXTERNAL;
)sql",
    // 4: the column of SQLite's schema 6 (scans as files beside a SQLite database); always
    // NULL here: PostgreSQL keeps every scan in the table, where every replica reads it.
    R"sql(
ALTER TABLE scans ADD COLUMN file_name TEXT;
)sql",
    // 5: SQLite's schema 7, the other markers of a measured capture.
    R"sql(
ALTER TABLE captures ADD COLUMN markers TEXT NOT NULL DEFAULT '';
)sql",
};
static_assert(std::size(kPostgresMigrations) == kLatestPostgresSchemaVersion,
              "one migration per schema version");

}  // namespace

Migrations PostgresMigrations() { return kPostgresMigrations; }

}  // namespace calib::storage
