// calib::storage: the embedded SQLite store of calibd.
//
// One database file holds robot models, sessions, captures (joint angles, the measured
// apex, the serialized feature result, and the raw scan, compressed), calibration jobs and
// their results. The store knows the shape of each record but treats the feature result,
// the job request and the calibration result as opaque bytes (calibd stores serialized
// calib.v1 messages there), so this library does not depend on the API.
//
// Guarantees:
//   - The database runs in WAL mode with foreign keys on; its schema is versioned (table
//     schema_version) and Open() applies any missing migrations in order, each in its own
//     transaction. A database newer than this binary is refused (FailedPrecondition).
//   - Every write is one transaction: it happens whole or not at all (a failure rolls
//     back everything the call wrote).
//   - A Store is thread-safe: calls are serialized on one connection.
//   - No exception escapes; every error is an absl::Status whose message says what was
//     wrong: NotFound (no such session/capture/job), AlreadyExists (pose already
//     captured, robot name taken), FailedPrecondition (state forbids it, e.g. deleting a
//     session with an active job), ResourceExhausted (session limit), InvalidArgument (bad
//     record), Internal (SQLite failure, with SQLite's message), DataLoss (a corrupt scan).
//
// Times are Unix epoch milliseconds (UTC). Ids are assigned by the store: sessions
// "s-000001", jobs "j-000001" (never reused, also after deletes).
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

namespace calib::storage {

// The newest schema version this library writes.
inline constexpr int kLatestSchemaVersion = 2;

struct OpenOptions {
  // Migrate the database up to this version (tests use lower values to build old
  // databases); must be in [1, kLatestSchemaVersion].
  int target_schema_version = kLatestSchemaVersion;
  // How long a call waits for a lock held by another process, milliseconds.
  int busy_timeout_ms = 5000;
  // zlib level for raw scans (1..9). Scans are byte-shuffled, then Huffman-coded.
  int scan_compression_level = 1;

  absl::Status Validate() const;
};

struct RobotRecord {
  std::string name;
  std::string model_text;  // the model file text
  std::string description;
  int64_t create_time_ms = 0;
};

struct SessionRecord {
  std::string session_id;  // assigned by CreateSession
  std::string display_name;
  std::string robot_model;
  int joint_count = 0;
  double jig_leg_length_mm = 0;
  int64_t create_time_ms = 0;
  // Filled by reads.
  int capture_count = 0;
  int accepted_capture_count = 0;
};

// Mirrors calib.v1.CaptureSource / CaptureState numbering.
enum class CaptureSource : int { kScan = 1, kMeasured = 2 };
enum class CaptureState : int { kAccepted = 1, kRejected = 2 };

struct CaptureRecord {
  std::string session_id;
  int pose_id = 0;
  std::vector<double> joints_deg;
  CaptureSource source = CaptureSource::kScan;
  CaptureState state = CaptureState::kAccepted;
  std::string rejection_reason;
  double apex_mm[3] = {0, 0, 0};
  std::string feature_data;  // opaque (serialized calib.v1.FeatureResult)
  int64_t point_count = 0;
  int64_t create_time_ms = 0;
};

// Mirrors calib.v1.JobState numbering.
enum class JobState : int {
  kQueued = 1,
  kRunning = 2,
  kSucceeded = 3,
  kFailed = 4,
  kCancelled = 5
};
bool IsTerminal(JobState state);
const char* JobStateName(JobState state);

struct JobRecord {
  std::string job_id;  // assigned by CreateJob
  std::string session_id;
  std::string display_name;
  JobState state = JobState::kQueued;
  std::string request_data;  // opaque (serialized calib.v1.SubmitCalibrationRequest)
  int error_code = 0;        // absl::StatusCode numbering (same as google.rpc.Code)
  std::string error_message;
  int iteration = 0;
  int max_iterations = 0;
  double rms_mm = 0;
  std::string stage;
  int attempt = 0;
  int capture_count = 0;
  int64_t create_time_ms = 0;
  int64_t start_time_ms = 0;
  int64_t end_time_ms = 0;
  bool cancel_requested = false;
};

struct ResultRecord {
  std::string job_id;
  std::string result_data;  // opaque (serialized calib.v1.CalibrationResult)
  std::string result_json;  // the calibration library's JSON of the result
};

// A page of a listing: `next_page_token` is empty on the last page.
template <typename T>
struct Page {
  std::vector<T> items;
  std::string next_page_token;
};

class Store {
 public:
  // Opens (creating when missing) the database at `path` and migrates it. ":memory:" is a
  // private in-memory database (tests). Errors: InvalidArgument (options),
  // Internal (cannot open / not a database / migration failed, with SQLite's message),
  // FailedPrecondition (schema newer than kLatestSchemaVersion).
  static absl::StatusOr<std::unique_ptr<Store>> Open(const std::string& path,
                                                     const OpenOptions& options = {});
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // The schema version of the open database.
  absl::StatusOr<int> SchemaVersion();

  // --- Robot models (custom ones; presets live in calib::kinematics) ---------------
  // AlreadyExists when the name is taken.
  absl::Status CreateRobot(const RobotRecord& robot);
  absl::StatusOr<RobotRecord> GetRobot(const std::string& name);
  absl::StatusOr<std::vector<RobotRecord>> ListRobots();

  // --- Sessions ------------------------------------------------------------------
  // Assigns session_id and create_time_ms. ResourceExhausted when `max_sessions` (> 0)
  // sessions already exist.
  absl::StatusOr<SessionRecord> CreateSession(const SessionRecord& session, int max_sessions = 0);
  absl::StatusOr<SessionRecord> GetSession(const std::string& session_id);
  // Newest first. page_size in [1, 1000]; InvalidArgument for a malformed token.
  absl::StatusOr<Page<SessionRecord>> ListSessions(int page_size, const std::string& page_token);
  // Deletes the session with its captures, scans, jobs and results.
  // FailedPrecondition while one of its jobs is queued or running.
  absl::Status DeleteSession(const std::string& session_id);

  // --- Captures ------------------------------------------------------------------
  // Stores a capture and (when not empty) its raw scan, packed float32 xyz bytes, which
  // are compressed. NotFound (session), AlreadyExists (an accepted capture at this pose;
  // a rejected one is replaced), InvalidArgument (pose_id < 0).
  absl::StatusOr<CaptureRecord> CreateCapture(const CaptureRecord& capture,
                                              absl::string_view scan_xyz_f32 = {});
  absl::StatusOr<CaptureRecord> GetCapture(const std::string& session_id, int pose_id);
  // By pose_id ascending. NotFound for an unknown session.
  absl::StatusOr<Page<CaptureRecord>> ListCaptures(const std::string& session_id, int page_size,
                                                   const std::string& page_token);
  // All accepted captures of a session, by pose_id.
  absl::StatusOr<std::vector<CaptureRecord>> ListAcceptedCaptures(const std::string& session_id);
  // The raw scan, decompressed. NotFound when the capture has no scan.
  absl::StatusOr<std::string> GetCaptureScan(const std::string& session_id, int pose_id);
  absl::Status DeleteCapture(const std::string& session_id, int pose_id);
  // Replaces the estimation outcome of a capture (state, rejection_reason, apex_mm,
  // feature_data of `update`; the other fields are ignored). NotFound.
  absl::StatusOr<CaptureRecord> UpdateCaptureFeature(const CaptureRecord& update);

  // --- Jobs ----------------------------------------------------------------------
  // Assigns job_id and create_time_ms; stored QUEUED. NotFound (session).
  absl::StatusOr<JobRecord> CreateJob(const JobRecord& job);
  absl::StatusOr<JobRecord> GetJob(const std::string& job_id);
  // Newest first; `session_id` empty = all sessions.
  absl::StatusOr<Page<JobRecord>> ListJobs(const std::string& session_id, int page_size,
                                           const std::string& page_token);
  // Jobs in one of `states`, oldest first (recovery at startup, the runner's queue).
  absl::StatusOr<std::vector<JobRecord>> ListJobsInState(const std::vector<JobState>& states);
  // QUEUED -> RUNNING: sets start_time_ms, attempt += 1, clears progress.
  // FailedPrecondition when the job is not QUEUED (e.g. cancelled meanwhile).
  absl::StatusOr<JobRecord> StartJob(const std::string& job_id);
  // Progress of a RUNNING job (no-op, OK, for a job no longer running).
  absl::Status UpdateJobProgress(const std::string& job_id, int iteration, int max_iterations,
                                 double rms_mm, const std::string& stage);
  // Marks cancel_requested; a QUEUED job becomes CANCELLED at once. Returns the job.
  absl::StatusOr<JobRecord> RequestCancel(const std::string& job_id);
  // Ends a QUEUED or RUNNING job: state must be terminal; for kSucceeded `result` is
  // stored in the same transaction; otherwise `error` (not OK) is recorded.
  // FailedPrecondition when the job is already done.
  absl::StatusOr<JobRecord> FinishJob(const std::string& job_id, JobState state,
                                      const absl::Status& error,
                                      const std::optional<ResultRecord>& result);
  // RUNNING -> QUEUED (an interrupted job, at startup), keeping `attempt`.
  absl::Status RequeueJob(const std::string& job_id, const std::string& stage);
  // NotFound when the job has no result (not succeeded).
  absl::StatusOr<ResultRecord> GetResult(const std::string& job_id);

  // --- Testing -------------------------------------------------------------------
  // The next write transaction fails (Internal) just before its `statement_index`-th
  // statement (0-based) and rolls back: for tests that a failed write leaves nothing.
  void FailNextWriteForTesting(int statement_index);

 private:
  struct Impl;
  explicit Store(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Byte-shuffled zlib of a packed float buffer, and back (exposed for tests and tools).
absl::StatusOr<std::string> CompressScan(absl::string_view raw, int level);
// DataLoss when `compressed` is corrupt or does not expand to `raw_size` bytes.
absl::StatusOr<std::string> DecompressScan(const std::string& compressed, int64_t raw_size);

}  // namespace calib::storage

#endif  // CALIB_STORAGE_STORE_H_
