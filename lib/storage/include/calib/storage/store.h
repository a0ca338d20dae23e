// calib::storage::Store: the persistence contract of calibd, and the one way to open it.
//
// A Store holds robot models, sessions, captures (joint angles, the measured apex, the
// serialized feature result, and the raw scan, compressed), calibration jobs and their
// results (records.h). Store is an interface with two backends: SQLite (sqlite_store.h;
// Store::Open opens it; the default) and PostgreSQL (postgres_store.h). Every backend
// meets the contract written on each method below, and tests/storage/store_contract_test.cc
// checks it against each backend's factory.
//
// Guarantees of every backend:
//   - Every write is one transaction: it happens whole or not at all (a failure rolls
//     back everything the call wrote, e.g. a capture and its scan land together).
//   - A Store is thread-safe.
//   - No exception escapes; every error is an absl::Status whose message says what was
//     wrong and what to do: NotFound (no such robot/session/capture/job/result),
//     AlreadyExists (pose already captured, robot name taken), FailedPrecondition (state
//     forbids it, e.g. deleting a session with an active job), ResourceExhausted (session
//     limit), InvalidArgument (bad record, page size or token, or a value the database
//     cannot store), Unavailable (the database is locked by another process past the
//     timeout, or cannot be reached: retry), Internal (a database failure, with its message),
//     DataLoss (corrupt stored data).
//   - The schema is versioned, per backend (SQLite: kLatestSchemaVersion, PostgreSQL:
//     kLatestPostgresSchemaVersion); opening migrates an older database and refuses a
//     newer one (FailedPrecondition).
//   - Ids are assigned by the store: sessions "s-000001", jobs "j-000001", never reused
//     (also after deletes; a write that failed may leave a gap). Times are Unix epoch milliseconds
//     (UTC).
#ifndef CALIB_STORAGE_STORE_H_
#define CALIB_STORAGE_STORE_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "calib/storage/records.h"
#include "calib/storage/scan_codec.h"

namespace calib::storage {

// The newest SQLite schema version this library writes. Version history: 1 the initial
// tables, 2 job indexes, 3 results without the second (JSON) copy of the result, 4 the
// session owner, 5 job leases (ClaimJob), 6 scans as files beside the database, 7 the
// markers of measured captures.
inline constexpr int kLatestSchemaVersion = 7;
// The SQLite schema version from which new scans are files beside the database
// (`<database>-scans/`, see docs/server.md "Storage"); older versions keep them inside.
inline constexpr int kScanFilesSchemaVersion = 6;
// The SQLite schema version from which captures store their markers (CaptureRecord::markers).
inline constexpr int kMarkersSchemaVersion = 7;

// How to open a store.
struct OpenOptions {
  // SQLite: migrate the database up to this version (tests use lower values to build old
  // databases); must be in [1, kLatestSchemaVersion].
  int target_schema_version = kLatestSchemaVersion;
  // How long a call waits for a lock held by another process (PostgreSQL: lock_timeout),
  // milliseconds; >= 0.
  int busy_timeout_ms = 5000;
  // zstd level for raw scans given as bytes, in [kMinScanCompressionLevel, 9]
  // (scan_codec.h: byte-shuffled, then zstd).
  int scan_compression_level = kDefaultScanCompressionLevel;

  // InvalidArgument naming the field that is out of range.
  absl::Status Validate() const;
};

class Store {
 public:
  // Opens the SQLite store at `path` (the same as OpenSqliteStore in sqlite_store.h):
  // creates the file when missing and migrates it to options.target_schema_version.
  // ":memory:" is a private in-memory database (tests). Errors: InvalidArgument (options),
  // Internal (cannot open / not a database / migration failed, with SQLite's message),
  // FailedPrecondition (schema newer than kLatestSchemaVersion).
  static absl::StatusOr<std::unique_ptr<Store>> Open(const std::string& path,
                                                     const OpenOptions& options = {});

  virtual ~Store() = default;
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // The schema version of the open database in its backend's history (SQLite:
  // kLatestSchemaVersion unless opened with a lower OpenOptions::target_schema_version).
  // Internal on a database failure.
  virtual absl::StatusOr<int> SchemaVersion() = 0;

  // --- Robot models (custom ones; presets live in calib::kinematics) -----------------

  // Stores `robot`; create_time_ms 0 means now. InvalidArgument (empty name),
  // AlreadyExists (the name is taken; the stored model is unchanged).
  virtual absl::Status CreateRobot(const RobotRecord& robot) = 0;
  // NotFound when no custom model has this name.
  virtual absl::StatusOr<RobotRecord> GetRobot(const std::string& name) = 0;
  // All custom models, by name ascending (empty when there are none).
  virtual absl::StatusOr<std::vector<RobotRecord>> ListRobots() = 0;

  // --- Sessions ----------------------------------------------------------------------

  // Stores a new session and returns it with session_id and create_time_ms assigned and
  // zero capture counts. InvalidArgument (empty robot_model, joint_count <= 0),
  // ResourceExhausted when max_sessions > 0 and that many sessions already exist
  // (max_sessions <= 0: no limit).
  virtual absl::StatusOr<SessionRecord> CreateSession(const SessionRecord& session,
                                                      int max_sessions) = 0;
  // CreateSession without a session limit.
  absl::StatusOr<SessionRecord> CreateSession(const SessionRecord& session) {
    return CreateSession(session, /*max_sessions=*/0);
  }
  // The session with its capture counts. NotFound.
  virtual absl::StatusOr<SessionRecord> GetSession(const std::string& session_id) = 0;
  // Sessions newest first, page_size in [1, 1000] (else InvalidArgument); `page_token`
  // empty for the first page, else a next_page_token of this listing (InvalidArgument for
  // a malformed one).
  virtual absl::StatusOr<Page<SessionRecord>> ListSessions(int page_size,
                                                           const std::string& page_token) = 0;
  // Deletes the session with its captures, scans, jobs and results. NotFound;
  // FailedPrecondition while one of its jobs is QUEUED or RUNNING (nothing deleted).
  virtual absl::Status DeleteSession(const std::string& session_id) = 0;

  // --- Captures ----------------------------------------------------------------------

  // Stores a capture (create_time_ms assigned) and, when `scan_xyz_f32` is not empty, its
  // raw scan (packed float32 xyz bytes, stored compressed); returns the stored record.
  // InvalidArgument (pose_id < 0), NotFound (session), AlreadyExists when an accepted
  // capture is at this pose (nothing changes; a rejected one is replaced, scan included).
  virtual absl::StatusOr<CaptureRecord> CreateCapture(const CaptureRecord& capture,
                                                      absl::string_view scan_xyz_f32) = 0;
  // CreateCapture with a scan the caller already encoded (EncodeScan, scan_codec.h: e.g.
  // on another thread while it estimated the apex); an empty `scan` stores none. The same
  // errors, and InvalidArgument for a scan of an unknown codec.
  virtual absl::StatusOr<CaptureRecord> CreateCapture(const CaptureRecord& capture,
                                                      const EncodedScan& scan) = 0;
  // CreateCapture without a raw scan (a measured apex).
  absl::StatusOr<CaptureRecord> CreateCapture(const CaptureRecord& capture) {
    return CreateCapture(capture, absl::string_view());
  }
  // NotFound (session, or no capture at this pose).
  virtual absl::StatusOr<CaptureRecord> GetCapture(const std::string& session_id, int pose_id) = 0;
  // Captures by pose_id ascending, paged like ListSessions. NotFound (session).
  virtual absl::StatusOr<Page<CaptureRecord>> ListCaptures(const std::string& session_id,
                                                           int page_size,
                                                           const std::string& page_token) = 0;
  // All accepted captures of a session, by pose_id ascending. NotFound (session).
  virtual absl::StatusOr<std::vector<CaptureRecord>> ListAcceptedCaptures(
      const std::string& session_id) = 0;
  // The raw scan bytes as given to CreateCapture. NotFound when the capture (or its scan:
  // a measured apex has none) does not exist; DataLoss when the stored scan is corrupt.
  virtual absl::StatusOr<std::string> GetCaptureScan(const std::string& session_id,
                                                     int pose_id) = 0;
  // Deletes a capture and its scan. NotFound.
  virtual absl::Status DeleteCapture(const std::string& session_id, int pose_id) = 0;
  // Replaces the estimation outcome of a capture (state, rejection_reason, apex_mm,
  // feature_data of `update`; the other fields and the scan are kept) and returns the
  // stored record. NotFound.
  virtual absl::StatusOr<CaptureRecord> UpdateCaptureFeature(const CaptureRecord& update) = 0;

  // --- Jobs --------------------------------------------------------------------------

  // Stores a QUEUED job (job_id and create_time_ms assigned; attempt, times, error and
  // cancel flag cleared) and returns it. NotFound (session).
  virtual absl::StatusOr<JobRecord> CreateJob(const JobRecord& job) = 0;
  // NotFound.
  virtual absl::StatusOr<JobRecord> GetJob(const std::string& job_id) = 0;
  // Jobs newest first, paged like ListSessions; `session_id` empty = all sessions.
  // NotFound (a non-empty unknown session).
  virtual absl::StatusOr<Page<JobRecord>> ListJobs(const std::string& session_id, int page_size,
                                                   const std::string& page_token) = 0;
  // Jobs in one of `states`, oldest first (recovery at startup, the runner's queue);
  // empty for empty `states`.
  virtual absl::StatusOr<std::vector<JobRecord>> ListJobsInState(
      const std::vector<JobState>& states) = 0;
  // QUEUED -> RUNNING: sets start_time_ms, attempt += 1, clears the progress (stage
  // "starting"); returns the job. NotFound; FailedPrecondition when it is not QUEUED
  // (e.g. cancelled meanwhile).
  virtual absl::StatusOr<JobRecord> StartJob(const std::string& job_id) = 0;
  // Records the progress of a RUNNING job; OK and no change for a job that is not (or no
  // longer) running, or unknown.
  virtual absl::Status UpdateJobProgress(const std::string& job_id, int iteration,
                                         int max_iterations, double rms_mm,
                                         const std::string& stage) = 0;
  // Sets cancel_requested; a QUEUED job becomes CANCELLED at once (error Cancelled); a
  // finished job is unchanged. Returns the job. NotFound.
  virtual absl::StatusOr<JobRecord> RequestCancel(const std::string& job_id) = 0;
  // Ends a QUEUED or RUNNING job in terminal `state` and returns it: for kSucceeded
  // `result` is stored in the same transaction; otherwise `error` (not OK) is recorded.
  // InvalidArgument (state not terminal, SUCCEEDED without result, FAILED/CANCELLED with
  // an OK error), NotFound, FailedPrecondition when the job is already done.
  virtual absl::StatusOr<JobRecord> FinishJob(const std::string& job_id, JobState state,
                                              const absl::Status& error,
                                              const std::optional<ResultRecord>& result) = 0;
  // RUNNING -> QUEUED (a job interrupted by a restart) with `stage`, keeping `attempt`
  // and clearing the progress. NotFound; FailedPrecondition when it is not RUNNING.
  virtual absl::Status RequeueJob(const std::string& job_id, const std::string& stage) = 0;
  // Job leases, for several processes sharing one database: each claims jobs for itself
  // and holds a lease it renews; a job whose holder died is claimed again once its lease
  // has expired. (A job started with StartJob has no lease and is never claimed.)
  //
  // Claims the oldest job that is QUEUED, or RUNNING with a lease that expired before now,
  // for `owner`: it becomes RUNNING under owner's lease until now + lease_ms, with
  // start_time_ms, attempt += 1 and the progress cleared (stage "starting"), and is
  // returned; nullopt when there is none. Concurrent claimers, in this process or others,
  // never get the same job (PostgreSQL: SELECT ... FOR UPDATE SKIP LOCKED; SQLite: writes
  // are serialized). InvalidArgument (empty owner, lease_ms <= 0).
  virtual absl::StatusOr<std::optional<JobRecord>> ClaimJob(const std::string& owner,
                                                            int64_t lease_ms) = 0;
  // Extends the lease of a RUNNING job that `owner` holds to now + lease_ms. NotFound;
  // FailedPrecondition when owner does not hold it (never did, its lease expired and
  // another claimed it, or the job ended); InvalidArgument (lease_ms <= 0).
  virtual absl::Status RenewJobLease(const std::string& job_id, const std::string& owner,
                                     int64_t lease_ms) = 0;
  // FinishJob for a job held under a lease: ends it only while `owner` holds it (RUNNING
  // under owner's lease, expired or not, and not claimed by another since), in the same
  // transaction as the check, so a holder that lost its job never stores a second end or
  // result. Errors as FinishJob; FailedPrecondition when owner does not hold the job
  // (nothing is written).
  virtual absl::StatusOr<JobRecord> FinishClaimedJob(const std::string& job_id,
                                                     const std::string& owner, JobState state,
                                                     const absl::Status& error,
                                                     const std::optional<ResultRecord>& result) = 0;
  // Gives a held job back (its holder is shutting down): RUNNING -> QUEUED with `stage`,
  // the lease cleared and attempt -= 1 (a start its holder ended itself is not an
  // attempt), so another claims it at once. NotFound; FailedPrecondition when owner does
  // not hold it (nothing changes).
  virtual absl::Status ReleaseJob(const std::string& job_id, const std::string& owner,
                                  const std::string& stage) = 0;

  // The result of a SUCCEEDED job. NotFound when the job has none.
  virtual absl::StatusOr<ResultRecord> GetResult(const std::string& job_id) = 0;

  // --- Testing -----------------------------------------------------------------------

  // Makes the next write call fail (Internal) just before its `statement_index`-th
  // statement to the database (0-based, in the order this backend issues them) and roll
  // back, for tests that a failed write leaves nothing. One-shot: the next write call
  // disarms it, also when it has fewer statements and succeeds.
  virtual void FailNextWriteForTesting(int statement_index) = 0;

 protected:
  Store() = default;
};

}  // namespace calib::storage

#endif  // CALIB_STORAGE_STORE_H_
