-- A calibd database of schema version 2, as the code before schema version 3 created it
-- (migrations 1 and 2 verbatim) with a session, one capture, a SUCCEEDED job and its
-- result, the result also as the calibration library's JSON (results.result_json).
-- Used by sqlite_store_test.cc: the current Store must open, migrate and read it.
BEGIN;
CREATE TABLE schema_version (version INTEGER PRIMARY KEY, applied_time_ms INTEGER NOT NULL);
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
CREATE INDEX jobs_by_state ON jobs(state, seq);
CREATE INDEX jobs_by_session ON jobs(session_id, seq);
INSERT INTO schema_version VALUES(1, 1700000000000);
INSERT INTO schema_version VALUES(2, 1700000000001);
INSERT INTO sessions(seq, session_id, display_name, robot_model, joint_count, jig_leg_length_mm,
  create_time_ms) VALUES(1, 's-000001', 'old cell', 'rb5-850', 6, 50.0, 1700000001000);
INSERT INTO captures VALUES('s-000001', 3, '0.10000000000000001,-90.25,1.0000000000000001e-17,45,-0.33333333333333331,180',
  1, 1, '', 1.5, -2.25, 700.125, X'000102', 0, 1700000002000);
INSERT INTO jobs(seq, job_id, session_id, display_name, state, request_data, iteration,
  max_iterations, rms_mm, stage, attempt, capture_count, create_time_ms, start_time_ms,
  end_time_ms) VALUES(1, 'j-000001', 's-000001', 'first', 3, X'0a08732d303030303031', 12, 30,
  0.0421, 'done', 1, 1, 1700000003000, 1700000003100, 1700000004000);
INSERT INTO results VALUES('j-000001', X'0a036162630012ff', '{"parameters": [1, 2, 3]}');
COMMIT;
