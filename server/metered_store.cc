#include "server/metered_store.h"

#include <string_view>
#include <utility>

#include "absl/time/clock.h"
#include "absl/time/time.h"

namespace calib::server {
namespace {

absl::StatusCode CodeOf(const absl::Status& status) { return status.code(); }
template <typename T>
absl::StatusCode CodeOf(const absl::StatusOr<T>& status_or) {
  return status_or.status().code();
}

const char* OutcomeName(storage::JobState state) {
  switch (state) {
    case storage::JobState::kSucceeded:
      return "succeeded";
    case storage::JobState::kFailed:
      return "failed";
    case storage::JobState::kCancelled:
      return "cancelled";
    default:
      return "";
  }
}

int64_t NowMs() { return absl::ToUnixMillis(absl::Now()); }

}  // namespace

MeteredStore::MeteredStore(std::unique_ptr<storage::Store> inner, Metrics* metrics)
    : inner_(std::move(inner)), metrics_(metrics) {}

template <typename Call>
std::invoke_result_t<Call, storage::Store&> MeteredStore::Timed(absl::string_view operation,
                                                                Call call) {
  const absl::Time t0 = absl::Now();
  auto result = call(*inner_);
  metrics_->RecordStoreCall(std::string_view(operation.data(), operation.size()), absl::Now() - t0,
                            CodeOf(result));
  return result;
}

void MeteredStore::RecordEnded(const storage::JobRecord& job) {
  const char* outcome = OutcomeName(job.state);
  if (*outcome == '\0') return;
  if (job.start_time_ms > 0 && job.end_time_ms >= job.start_time_ms) {
    const absl::Duration run = absl::Milliseconds(job.end_time_ms - job.start_time_ms);
    metrics_->RecordJobFinished(outcome, &run);
  } else {
    metrics_->RecordJobFinished(outcome, nullptr);
  }
}

absl::StatusOr<int> MeteredStore::SchemaVersion() {
  return Timed("schema_version", [](storage::Store& s) { return s.SchemaVersion(); });
}

absl::Status MeteredStore::CreateRobot(const storage::RobotRecord& robot) {
  return Timed("create_robot", [&](storage::Store& s) { return s.CreateRobot(robot); });
}

absl::StatusOr<storage::RobotRecord> MeteredStore::GetRobot(const std::string& name) {
  return Timed("get_robot", [&](storage::Store& s) { return s.GetRobot(name); });
}

absl::StatusOr<std::vector<storage::RobotRecord>> MeteredStore::ListRobots() {
  return Timed("list_robots", [](storage::Store& s) { return s.ListRobots(); });
}

absl::StatusOr<storage::SessionRecord> MeteredStore::CreateSession(
    const storage::SessionRecord& session, int max_sessions) {
  return Timed("create_session",
               [&](storage::Store& s) { return s.CreateSession(session, max_sessions); });
}

absl::StatusOr<storage::SessionRecord> MeteredStore::GetSession(const std::string& session_id) {
  return Timed("get_session", [&](storage::Store& s) { return s.GetSession(session_id); });
}

absl::StatusOr<storage::Page<storage::SessionRecord>> MeteredStore::ListSessions(
    int page_size, const std::string& page_token) {
  return Timed("list_sessions",
               [&](storage::Store& s) { return s.ListSessions(page_size, page_token); });
}

absl::Status MeteredStore::DeleteSession(const std::string& session_id) {
  return Timed("delete_session", [&](storage::Store& s) { return s.DeleteSession(session_id); });
}

absl::StatusOr<storage::CaptureRecord> MeteredStore::CreateCapture(
    const storage::CaptureRecord& capture, absl::string_view scan_xyz_f32) {
  return Timed("create_capture",
               [&](storage::Store& s) { return s.CreateCapture(capture, scan_xyz_f32); });
}

absl::StatusOr<storage::CaptureRecord> MeteredStore::CreateCapture(
    const storage::CaptureRecord& capture, const storage::EncodedScan& scan) {
  return Timed("create_capture", [&](storage::Store& s) { return s.CreateCapture(capture, scan); });
}

absl::StatusOr<storage::CaptureRecord> MeteredStore::GetCapture(const std::string& session_id,
                                                                int pose_id) {
  return Timed("get_capture", [&](storage::Store& s) { return s.GetCapture(session_id, pose_id); });
}

absl::StatusOr<storage::Page<storage::CaptureRecord>> MeteredStore::ListCaptures(
    const std::string& session_id, int page_size, const std::string& page_token) {
  return Timed("list_captures", [&](storage::Store& s) {
    return s.ListCaptures(session_id, page_size, page_token);
  });
}

absl::StatusOr<std::vector<storage::CaptureRecord>> MeteredStore::ListAcceptedCaptures(
    const std::string& session_id) {
  return Timed("list_accepted_captures",
               [&](storage::Store& s) { return s.ListAcceptedCaptures(session_id); });
}

absl::StatusOr<std::string> MeteredStore::GetCaptureScan(const std::string& session_id,
                                                         int pose_id) {
  return Timed("get_capture_scan",
               [&](storage::Store& s) { return s.GetCaptureScan(session_id, pose_id); });
}

absl::Status MeteredStore::DeleteCapture(const std::string& session_id, int pose_id) {
  return Timed("delete_capture",
               [&](storage::Store& s) { return s.DeleteCapture(session_id, pose_id); });
}

absl::StatusOr<storage::CaptureRecord> MeteredStore::UpdateCaptureFeature(
    const storage::CaptureRecord& update) {
  return Timed("update_capture_feature",
               [&](storage::Store& s) { return s.UpdateCaptureFeature(update); });
}

absl::StatusOr<storage::JobRecord> MeteredStore::CreateJob(const storage::JobRecord& job) {
  return Timed("create_job", [&](storage::Store& s) { return s.CreateJob(job); });
}

absl::StatusOr<storage::JobRecord> MeteredStore::GetJob(const std::string& job_id) {
  return Timed("get_job", [&](storage::Store& s) { return s.GetJob(job_id); });
}

absl::StatusOr<storage::Page<storage::JobRecord>> MeteredStore::ListJobs(
    const std::string& session_id, int page_size, const std::string& page_token) {
  return Timed("list_jobs",
               [&](storage::Store& s) { return s.ListJobs(session_id, page_size, page_token); });
}

absl::StatusOr<std::vector<storage::JobRecord>> MeteredStore::ListJobsInState(
    const std::vector<storage::JobState>& states) {
  return Timed("list_jobs_in_state", [&](storage::Store& s) { return s.ListJobsInState(states); });
}

absl::StatusOr<storage::JobRecord> MeteredStore::StartJob(const std::string& job_id) {
  return Timed("start_job", [&](storage::Store& s) { return s.StartJob(job_id); });
}

absl::Status MeteredStore::UpdateJobProgress(const std::string& job_id, int iteration,
                                             int max_iterations, double rms_mm,
                                             const std::string& stage) {
  return Timed("update_job_progress", [&](storage::Store& s) {
    return s.UpdateJobProgress(job_id, iteration, max_iterations, rms_mm, stage);
  });
}

absl::StatusOr<storage::JobRecord> MeteredStore::RequestCancel(const std::string& job_id) {
  // A QUEUED job ends CANCELLED in this call: the store stamps its end time now, so a job
  // that ended before the call (a repeated cancel) is not counted again. Stamped with the
  // same clock (the store's NowMs is this process's), in whole milliseconds.
  const int64_t before_ms = NowMs();
  absl::StatusOr<storage::JobRecord> job =
      Timed("request_cancel", [&](storage::Store& s) { return s.RequestCancel(job_id); });
  if (job.ok() && job->state == storage::JobState::kCancelled && job->end_time_ms >= before_ms) {
    RecordEnded(*job);
  }
  return job;
}

absl::StatusOr<storage::JobRecord> MeteredStore::FinishJob(
    const std::string& job_id, storage::JobState state, const absl::Status& error,
    const std::optional<storage::ResultRecord>& result) {
  absl::StatusOr<storage::JobRecord> job = Timed(
      "finish_job", [&](storage::Store& s) { return s.FinishJob(job_id, state, error, result); });
  if (job.ok()) RecordEnded(*job);
  return job;
}

absl::Status MeteredStore::RequeueJob(const std::string& job_id, const std::string& stage) {
  return Timed("requeue_job", [&](storage::Store& s) { return s.RequeueJob(job_id, stage); });
}

absl::StatusOr<std::optional<storage::JobRecord>> MeteredStore::ClaimJob(const std::string& owner,
                                                                         int64_t lease_ms) {
  return Timed("claim_job", [&](storage::Store& s) { return s.ClaimJob(owner, lease_ms); });
}

absl::Status MeteredStore::RenewJobLease(const std::string& job_id, const std::string& owner,
                                         int64_t lease_ms) {
  return Timed("renew_job_lease",
               [&](storage::Store& s) { return s.RenewJobLease(job_id, owner, lease_ms); });
}

absl::StatusOr<storage::JobRecord> MeteredStore::FinishClaimedJob(
    const std::string& job_id, const std::string& owner, storage::JobState state,
    const absl::Status& error, const std::optional<storage::ResultRecord>& result) {
  absl::StatusOr<storage::JobRecord> job = Timed("finish_claimed_job", [&](storage::Store& s) {
    return s.FinishClaimedJob(job_id, owner, state, error, result);
  });
  if (job.ok()) RecordEnded(*job);
  return job;
}

absl::Status MeteredStore::ReleaseJob(const std::string& job_id, const std::string& owner,
                                      const std::string& stage) {
  return Timed("release_job",
               [&](storage::Store& s) { return s.ReleaseJob(job_id, owner, stage); });
}

absl::StatusOr<storage::ResultRecord> MeteredStore::GetResult(const std::string& job_id) {
  return Timed("get_result", [&](storage::Store& s) { return s.GetResult(job_id); });
}

void MeteredStore::FailNextWriteForTesting(int statement_index) {
  inner_->FailNextWriteForTesting(statement_index);
}

}  // namespace calib::server
