// SqlStore: calib::storage::Store over a SQL connection (sql_connection.h), the one
// implementation of the contract for every engine: SQLite (sqlite_store.cc opens it) and
// PostgreSQL (postgres_store.cc). Internal: users get a Store from Store::Open /
// OpenSqliteStore (sqlite_store.h) / OpenPostgresStore (postgres_store.h).
//
// One connection, serialized by mu_; every write runs in Connection::Write (BEGIN ...
// COMMIT, ROLLBACK on any failure). The methods are defined one entity per file:
// sql_store.cc (schema version, testing hook), robots.cc, sessions.cc, captures.cc (with
// scan_files.h for SQLite's scans),
// jobs.cc (jobs and results), job_leases.cc (ClaimJob, RenewJobLease).
#ifndef CALIB_STORAGE_SRC_SQL_STORE_H_
#define CALIB_STORAGE_SRC_SQL_STORE_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "calib/storage/store.h"
#include "scan_files.h"
#include "sql_connection.h"

namespace calib::storage {

class SqlStore final : public Store {
 public:
  // `options.target_schema_version` is the SQLite schema whose columns the database has
  // (PostgreSQL's schema has all of kLatestSchemaVersion's).
  // `scan_files` (SQLite on a file, schema version 6 or later): new scans go to files
  // there (scan_files.h); null keeps them in the scans table (PostgreSQL, ":memory:",
  // older schemas). Scans stored either way are read either way.
  SqlStore(std::unique_ptr<Connection> db, const OpenOptions& options,
           std::unique_ptr<ScanFiles> scan_files = nullptr)
      : db_(std::move(db)), options_(options), scan_files_(std::move(scan_files)) {}

  using Store::CreateCapture;
  using Store::CreateSession;

  absl::StatusOr<int> SchemaVersion() override;

  absl::Status CreateRobot(const RobotRecord& robot) override;
  absl::StatusOr<RobotRecord> GetRobot(const std::string& name) override;
  absl::StatusOr<std::vector<RobotRecord>> ListRobots() override;

  absl::StatusOr<SessionRecord> CreateSession(const SessionRecord& session,
                                              int max_sessions) override;
  absl::StatusOr<SessionRecord> GetSession(const std::string& session_id) override;
  absl::StatusOr<Page<SessionRecord>> ListSessions(int page_size,
                                                   const std::string& page_token) override;
  absl::Status DeleteSession(const std::string& session_id) override;

  absl::StatusOr<CaptureRecord> CreateCapture(const CaptureRecord& capture,
                                              absl::string_view scan_xyz_f32) override;
  absl::StatusOr<CaptureRecord> CreateCapture(const CaptureRecord& capture,
                                              const EncodedScan& scan) override;
  absl::StatusOr<CaptureRecord> GetCapture(const std::string& session_id, int pose_id) override;
  absl::StatusOr<Page<CaptureRecord>> ListCaptures(const std::string& session_id, int page_size,
                                                   const std::string& page_token) override;
  absl::StatusOr<std::vector<CaptureRecord>> ListAcceptedCaptures(
      const std::string& session_id) override;
  absl::StatusOr<std::string> GetCaptureScan(const std::string& session_id, int pose_id) override;
  absl::Status DeleteCapture(const std::string& session_id, int pose_id) override;
  absl::StatusOr<CaptureRecord> UpdateCaptureFeature(const CaptureRecord& update) override;

  absl::StatusOr<JobRecord> CreateJob(const JobRecord& job) override;
  absl::StatusOr<JobRecord> GetJob(const std::string& job_id) override;
  absl::StatusOr<Page<JobRecord>> ListJobs(const std::string& session_id, int page_size,
                                           const std::string& page_token) override;
  absl::StatusOr<std::vector<JobRecord>> ListJobsInState(
      const std::vector<JobState>& states) override;
  absl::StatusOr<JobRecord> StartJob(const std::string& job_id) override;
  absl::Status UpdateJobProgress(const std::string& job_id, int iteration, int max_iterations,
                                 double rms_mm, const std::string& stage) override;
  absl::StatusOr<JobRecord> RequestCancel(const std::string& job_id) override;
  absl::StatusOr<JobRecord> FinishJob(const std::string& job_id, JobState state,
                                      const absl::Status& error,
                                      const std::optional<ResultRecord>& result) override;
  absl::Status RequeueJob(const std::string& job_id, const std::string& stage) override;
  absl::StatusOr<std::optional<JobRecord>> ClaimJob(const std::string& owner,
                                                    int64_t lease_ms) override;
  absl::Status RenewJobLease(const std::string& job_id, const std::string& owner,
                             int64_t lease_ms) override;
  absl::StatusOr<JobRecord> FinishClaimedJob(const std::string& job_id, const std::string& owner,
                                             JobState state, const absl::Status& error,
                                             const std::optional<ResultRecord>& result) override;
  absl::Status ReleaseJob(const std::string& job_id, const std::string& owner,
                          const std::string& stage) override;
  absl::StatusOr<ResultRecord> GetResult(const std::string& job_id) override;

  void FailNextWriteForTesting(int statement_index) override;

 private:
  // OK when the session exists, else NotFound.
  absl::Status RequireSession(const std::string& session_id) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // NotFound for an unknown job.
  absl::StatusOr<JobRecord> LoadJob(const std::string& job_id) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::StatusOr<CaptureRecord> LoadCapture(const std::string& session_id, int pose_id)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // The scan files of the scans rows `where` (an SQL condition on scans with `?` for
  // `session_id`, then `pose_id` when >= 0) selects: removed after the write deleting
  // those rows commits.
  absl::StatusOr<std::vector<std::string>> ScanFilesOf(const std::string& where,
                                                       const std::string& session_id,
                                                       int pose_id = -1)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // The one shape of every job transition: in one write, loads the job (NotFound),
  // lets `change` check its state and update it, then returns the job as stored.
  // FinishJob and FinishClaimedJob: `owner` empty ends the job whoever holds it.
  absl::StatusOr<JobRecord> EndJob(const std::string& job_id, const std::string& owner,
                                   JobState state, const absl::Status& error,
                                   const std::optional<ResultRecord>& result);
  // FailedPrecondition naming the job's state and holder: `owner` does not hold it.
  absl::Status NotHeldError(const char* call, const std::string& job_id, const std::string& owner)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::StatusOr<JobRecord> ChangeJob(const std::string& job_id,
                                      const std::function<absl::Status(const JobRecord&)>& change);

  // std::mutex, not absl::Mutex: Debian's libabsl is not TSan-instrumented, so only
  // pthread-based locks are seen by the TSan run (docs/engineering.md, "Sanitizers").
  std::mutex mu_;
  std::unique_ptr<Connection> db_ ABSL_GUARDED_BY(mu_);
  const OpenOptions options_;
  const std::unique_ptr<ScanFiles> scan_files_;
};

}  // namespace calib::storage

#endif  // CALIB_STORAGE_SRC_SQL_STORE_H_
