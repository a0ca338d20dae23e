// MeteredStore: a storage::Store decorator that forwards every call to the store it wraps
// and records it in calibd's metrics (metrics.h): the call's time by operation, its error
// code when it failed, and, since every calibration job ends through the store, the end of
// each job (FinishJob, or RequestCancel of a queued job) by outcome with its run time.
// The backends stay unaware of metrics; calibd wraps whichever store it opened.
#ifndef CALIB_SERVER_METERED_STORE_H_
#define CALIB_SERVER_METERED_STORE_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "calib/storage/store.h"
#include "server/metrics.h"

namespace calib::server {

class MeteredStore final : public storage::Store {
 public:
  // `metrics` must outlive the store.
  MeteredStore(std::unique_ptr<storage::Store> inner, Metrics* metrics);

  absl::StatusOr<int> SchemaVersion() override;
  absl::Status CreateRobot(const storage::RobotRecord& robot) override;
  absl::StatusOr<storage::RobotRecord> GetRobot(const std::string& name) override;
  absl::StatusOr<std::vector<storage::RobotRecord>> ListRobots() override;
  using storage::Store::CreateSession;
  absl::StatusOr<storage::SessionRecord> CreateSession(const storage::SessionRecord& session,
                                                       int max_sessions) override;
  absl::StatusOr<storage::SessionRecord> GetSession(const std::string& session_id) override;
  absl::StatusOr<storage::Page<storage::SessionRecord>> ListSessions(
      int page_size, const std::string& page_token) override;
  absl::Status DeleteSession(const std::string& session_id) override;
  using storage::Store::CreateCapture;
  absl::StatusOr<storage::CaptureRecord> CreateCapture(const storage::CaptureRecord& capture,
                                                       absl::string_view scan_xyz_f32) override;
  absl::StatusOr<storage::CaptureRecord> CreateCapture(const storage::CaptureRecord& capture,
                                                       const storage::EncodedScan& scan) override;
  absl::StatusOr<storage::CaptureRecord> GetCapture(const std::string& session_id,
                                                    int pose_id) override;
  absl::StatusOr<storage::Page<storage::CaptureRecord>> ListCaptures(
      const std::string& session_id, int page_size, const std::string& page_token) override;
  absl::StatusOr<std::vector<storage::CaptureRecord>> ListAcceptedCaptures(
      const std::string& session_id) override;
  absl::StatusOr<std::string> GetCaptureScan(const std::string& session_id, int pose_id) override;
  absl::Status DeleteCapture(const std::string& session_id, int pose_id) override;
  absl::StatusOr<storage::CaptureRecord> UpdateCaptureFeature(
      const storage::CaptureRecord& update) override;
  absl::StatusOr<storage::JobRecord> CreateJob(const storage::JobRecord& job) override;
  absl::StatusOr<storage::JobRecord> GetJob(const std::string& job_id) override;
  absl::StatusOr<storage::Page<storage::JobRecord>> ListJobs(
      const std::string& session_id, int page_size, const std::string& page_token) override;
  absl::StatusOr<std::vector<storage::JobRecord>> ListJobsInState(
      const std::vector<storage::JobState>& states) override;
  absl::StatusOr<storage::JobRecord> StartJob(const std::string& job_id) override;
  absl::Status UpdateJobProgress(const std::string& job_id, int iteration, int max_iterations,
                                 double rms_mm, const std::string& stage) override;
  absl::StatusOr<storage::JobRecord> RequestCancel(const std::string& job_id) override;
  absl::StatusOr<storage::JobRecord> FinishJob(
      const std::string& job_id, storage::JobState state, const absl::Status& error,
      const std::optional<storage::ResultRecord>& result) override;
  absl::Status RequeueJob(const std::string& job_id, const std::string& stage) override;
  absl::StatusOr<std::optional<storage::JobRecord>> ClaimJob(const std::string& owner,
                                                             int64_t lease_ms) override;
  absl::Status RenewJobLease(const std::string& job_id, const std::string& owner,
                             int64_t lease_ms) override;
  absl::StatusOr<storage::JobRecord> FinishClaimedJob(
      const std::string& job_id, const std::string& owner, storage::JobState state,
      const absl::Status& error, const std::optional<storage::ResultRecord>& result) override;
  absl::Status ReleaseJob(const std::string& job_id, const std::string& owner,
                          const std::string& stage) override;
  absl::StatusOr<storage::ResultRecord> GetResult(const std::string& job_id) override;
  void FailNextWriteForTesting(int statement_index) override;

 private:
  // Runs `call` on the inner store, timed as `operation`.
  template <typename Call>
  std::invoke_result_t<Call, storage::Store&> Timed(absl::string_view operation, Call call);
  // A job that ended: its outcome and run time into the metrics.
  void RecordEnded(const storage::JobRecord& job);

  std::unique_ptr<storage::Store> inner_;
  Metrics* metrics_;
};

}  // namespace calib::server

#endif  // CALIB_SERVER_METERED_STORE_H_
