#include "calib/client/client.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <iterator>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "calib/cloud/scan_io.h"

namespace calib::client {

absl::Status WaitForConnected(Connection& connection, absl::Duration timeout,
                              const std::string& address);  // grpc_connection.cc

namespace {

constexpr std::size_t kMaxChunkBytes = 4 * 1024 * 1024;
// Items asked for per page of a List call; the server may return fewer.
constexpr int kListPageSize = 1000;

std::string Lower(const std::string& enum_name, std::string_view prefix) {
  std::string s = enum_name;
  if (s.rfind(prefix, 0) == 0) s = s.substr(prefix.size());
  return absl::AsciiStrToLower(s);
}

// A request of type R for the session (R::set_session_id) or job (R::set_job_id) given.
template <typename R>
R ForSession(const std::string& session_id) {
  R request;
  request.set_session_id(session_id);
  return request;
}
template <typename R>
R ForPose(const std::string& session_id, int pose_id) {
  R request = ForSession<R>(session_id);
  request.set_pose_id(pose_id);
  return request;
}
template <typename R>
R ForJob(const std::string& job_id) {
  R request;
  request.set_job_id(job_id);
  return request;
}

// Every item of a paged List RPC: calls `list` with `request` (its filter fields set by the
// caller) page after page, following next_page_token until it is empty. The first error
// of any page is returned as is.
template <typename Item, typename Request, typename Response>
absl::StatusOr<std::vector<Item>> ListAllPages(
    Connection& connection, absl::StatusOr<Response> (Connection::*list)(const Request&),
    const google::protobuf::RepeatedPtrField<Item>& (Response::*items)() const, Request request) {
  std::vector<Item> all;
  request.set_page_size(kListPageSize);
  do {
    ASSIGN_OR_RETURN(const Response page, (connection.*list)(request));
    const google::protobuf::RepeatedPtrField<Item>& got = (page.*items)();
    all.insert(all.end(), got.begin(), got.end());
    request.set_page_token(page.next_page_token());
  } while (!request.page_token().empty());
  return all;
}

}  // namespace

absl::Status ConnectionOptions::Validate() const {
  if (call_timeout <= absl::ZeroDuration() || call_timeout > absl::Hours(24)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "call_timeout is ", absl::FormatDuration(call_timeout), ", must be in (0, 24h]"));
  }
  if (upload_timeout <= absl::ZeroDuration() || upload_timeout > absl::Hours(24)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "upload_timeout is ", absl::FormatDuration(upload_timeout), ", must be in (0, 24h]"));
  }
  if (connect_timeout < absl::ZeroDuration() || connect_timeout > absl::Hours(24)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "connect_timeout is ", absl::FormatDuration(connect_timeout), ", must be in [0, 24h]"));
  }
  if (keepalive_time < absl::Seconds(10) || keepalive_time > absl::Hours(24)) {
    return absl::InvalidArgumentError(
        absl::StrCat("keepalive_time is ", absl::FormatDuration(keepalive_time),
                     ", must be in [10s, 24h] (calibd refuses more frequent pings)"));
  }
  if (keepalive_timeout <= absl::ZeroDuration() || keepalive_timeout > absl::Hours(1)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "keepalive_timeout is ", absl::FormatDuration(keepalive_timeout), ", must be in (0, 1h]"));
  }
  if (tls_client_cert_file.empty() != tls_client_key_file.empty()) {
    return absl::InvalidArgumentError(
        "tls_client_cert_file and tls_client_key_file go together: give both or neither");
  }
  // Metadata values are visible ASCII (RFC 7230 field content); a newline would end the
  // header.
  for (const char c : token) {
    if (c < 0x21 || c > 0x7e) {
      return absl::InvalidArgumentError(
          "token has a space, control or non-ASCII character: a token is printable ASCII "
          "without spaces (e.g. openssl rand -hex 32)");
    }
  }
  if (chunk_bytes == 0 || chunk_bytes >= kMaxChunkBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("chunk_bytes is ", chunk_bytes,
                     ", must be in (0, 4 MiB) (the gRPC message limit); the server's chunk "
                     "limit is 1 MiB by default, e.g. use 262144"));
  }
  return absl::OkStatus();
}

bool ConnectionOptions::tls() const {
  return use_tls || !tls_ca_file.empty() || !tls_ca_pem.empty() || !tls_client_cert_file.empty();
}

const char* HealthStateName(HealthState state) {
  // In the order of the enumerators.
  static constexpr const char* kNames[] = {"UNKNOWN", "SERVING", "NOT_SERVING", "SERVICE_UNKNOWN"};
  const auto i = static_cast<std::size_t>(state);
  return i < std::size(kNames) ? kNames[i] : kNames[0];
}

std::string CaptureStateName(v1::CaptureState state) {
  return Lower(v1::CaptureState_Name(state), "CAPTURE_STATE_");
}

std::string JobStateName(v1::JobState state) {
  return Lower(v1::JobState_Name(state), "JOB_STATE_");
}

Client::Client(std::shared_ptr<Connection> connection, ConnectionOptions options)
    : connection_(std::move(connection)), options_(std::move(options)) {}

absl::StatusOr<Client> Client::Connect(const std::string& address,
                                       const ConnectionOptions& options) {
  ASSIGN_OR_RETURN(std::shared_ptr<Connection> connection, MakeConnection(address, options));
  RETURN_IF_ERROR(WaitForConnected(*connection, options.connect_timeout, address));
  return Client(std::move(connection), options);
}

absl::StatusOr<HealthState> Client::CheckHealth(const std::string& service) {
  return connection_->CheckHealth(service);
}

// --- Robot models -------------------------------------------------------------------

absl::StatusOr<std::vector<v1::RobotModel>> Client::ListRobotModels() {
  ASSIGN_OR_RETURN(const v1::ListRobotModelsResponse r, connection_->ListRobotModels({}));
  return std::vector<v1::RobotModel>(r.robot_models().begin(), r.robot_models().end());
}

absl::StatusOr<v1::RobotModel> Client::GetRobotModel(const std::string& name) {
  v1::GetRobotModelRequest request;
  request.set_name(name);
  return connection_->GetRobotModel(request);
}

absl::StatusOr<v1::PlanPosesResponse> Client::PlanPoses(const v1::PlanPosesRequest& request) {
  return connection_->PlanPoses(request);
}

absl::StatusOr<v1::RobotModel> Client::CreateRobotModel(const std::string& model_text,
                                                        const std::string& name) {
  v1::CreateRobotModelRequest request;
  request.set_name(name);
  request.set_model_text(model_text);
  return connection_->CreateRobotModel(request);
}

absl::StatusOr<v1::RobotModel> Client::CreateRobotModelFromUrdf(const std::string& urdf_text,
                                                                const std::string& base_link,
                                                                const std::string& tip_link,
                                                                const std::string& name) {
  v1::CreateRobotModelRequest request;
  request.set_name(name);
  request.set_urdf_text(urdf_text);
  request.set_base_link(base_link);
  request.set_tip_link(tip_link);
  return connection_->CreateRobotModel(request);
}

// --- Sessions -----------------------------------------------------------------------

absl::StatusOr<v1::Session> Client::CreateSession(const std::string& robot_model,
                                                  const std::string& display_name,
                                                  double jig_leg_length_mm) {
  v1::CreateSessionRequest request;
  request.set_robot_model(robot_model);
  request.set_display_name(display_name);
  request.mutable_jig()->set_leg_length_mm(jig_leg_length_mm);
  return connection_->CreateSession(request);
}

absl::StatusOr<v1::Session> Client::GetSession(const std::string& session_id) {
  return connection_->GetSession(ForSession<v1::GetSessionRequest>(session_id));
}

absl::StatusOr<std::vector<v1::Session>> Client::ListSessions() {
  return ListAllPages(*connection_, &Connection::ListSessions, &v1::ListSessionsResponse::sessions,
                      v1::ListSessionsRequest{});
}

absl::Status Client::DeleteSession(const std::string& session_id) {
  return connection_->DeleteSession(ForSession<v1::DeleteSessionRequest>(session_id));
}

// --- Captures -----------------------------------------------------------------------

absl::StatusOr<v1::Capture> Client::UploadCapture(const std::string& session_id, int pose_id,
                                                  absl::Span<const double> joints_deg,
                                                  absl::Span<const float> xyz_mm) {
  if (xyz_mm.size() % 3 != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "point buffer has ", xyz_mm.size(), " floats, not a multiple of 3 (x, y, z per point)"));
  }
  RETURN_IF_ERROR(options_.Validate());
  const std::size_t total_bytes = xyz_mm.size() * sizeof(float);
  const char* bytes = reinterpret_cast<const char*>(xyz_mm.data());
  const std::size_t chunk = options_.chunk_bytes;
  bool header_sent = false;
  std::size_t offset = 0;
  // The points go out as they are in memory: the wire format is little-endian float32,
  // which is the host format on every platform we build for.
  static_assert(std::endian::native == std::endian::little, "big-endian host: byte-swap here");
  auto next = [&](v1::UploadCaptureRequest& message) {
    if (!header_sent) {
      header_sent = true;
      v1::UploadCaptureHeader* h = message.mutable_header();
      h->set_session_id(session_id);
      h->set_pose_id(pose_id);
      h->mutable_joints_deg()->Add(joints_deg.begin(), joints_deg.end());
      h->set_point_format(v1::POINT_FORMAT_XYZ_F32_LE);
      h->set_point_count(static_cast<std::int64_t>(xyz_mm.size() / 3));
      return true;
    }
    if (offset >= total_bytes) return false;
    const std::size_t n = std::min(chunk, total_bytes - offset);
    message.set_chunk(bytes + offset, n);
    offset += n;
    return true;
  };
  ASSIGN_OR_RETURN(v1::UploadCaptureResponse response, connection_->UploadCapture(next));
  return std::move(*response.mutable_capture());
}

absl::StatusOr<v1::Capture> Client::UploadCaptureFile(const std::string& session_id, int pose_id,
                                                      absl::Span<const double> joints_deg,
                                                      const std::string& scan_path) {
  ASSIGN_OR_RETURN(const cloud::PointCloud cloud, cloud::ReadScan(scan_path));
  const float* data = cloud.points.empty() ? nullptr : cloud.points.front().data();
  return UploadCapture(session_id, pose_id, joints_deg,
                       absl::Span<const float>(data, 3 * cloud.points.size()));
}

absl::StatusOr<v1::Capture> Client::AddMeasuredCapture(const std::string& session_id, int pose_id,
                                                       absl::Span<const double> joints_deg,
                                                       double x_mm, double y_mm, double z_mm,
                                                       absl::Span<const v1::MarkerPoint> markers) {
  auto request = ForPose<v1::AddMeasuredCaptureRequest>(session_id, pose_id);
  request.mutable_joints_deg()->Add(joints_deg.begin(), joints_deg.end());
  request.mutable_apex_mm()->set_x(x_mm);
  request.mutable_apex_mm()->set_y(y_mm);
  request.mutable_apex_mm()->set_z(z_mm);
  for (const v1::MarkerPoint& m : markers) *request.add_markers() = m;
  return connection_->AddMeasuredCapture(request);
}

absl::StatusOr<v1::Capture> Client::GetCapture(const std::string& session_id, int pose_id) {
  return connection_->GetCapture(ForPose<v1::GetCaptureRequest>(session_id, pose_id));
}

absl::StatusOr<std::vector<v1::Capture>> Client::ListCaptures(const std::string& session_id) {
  return ListAllPages(*connection_, &Connection::ListCaptures, &v1::ListCapturesResponse::captures,
                      ForSession<v1::ListCapturesRequest>(session_id));
}

absl::Status Client::DeleteCapture(const std::string& session_id, int pose_id) {
  return connection_->DeleteCapture(ForPose<v1::DeleteCaptureRequest>(session_id, pose_id));
}

// --- Jobs ---------------------------------------------------------------------------

absl::StatusOr<v1::Job> Client::SubmitCalibration(const std::string& session_id) {
  return SubmitCalibration(ForSession<v1::SubmitCalibrationRequest>(session_id));
}

absl::StatusOr<v1::Job> Client::SubmitCalibration(const v1::SubmitCalibrationRequest& request) {
  return connection_->SubmitCalibration(request);
}

absl::StatusOr<v1::Job> Client::GetJob(const std::string& job_id) {
  return connection_->GetJob(ForJob<v1::GetJobRequest>(job_id));
}

absl::StatusOr<std::vector<v1::Job>> Client::ListJobs(const std::string& session_id) {
  return ListAllPages(*connection_, &Connection::ListJobs, &v1::ListJobsResponse::jobs,
                      ForSession<v1::ListJobsRequest>(session_id));
}

absl::StatusOr<v1::Job> Client::CancelJob(const std::string& job_id) {
  return connection_->CancelJob(ForJob<v1::CancelJobRequest>(job_id));
}

absl::StatusOr<v1::Job> Client::Watch(
    const std::string& job_id, const std::function<bool(const v1::JobProgress&)>& on_progress) {
  bool stopped = false;
  return WatchUntil(job_id, on_progress, absl::InfiniteFuture(), stopped);
}

absl::StatusOr<v1::Job> Client::WatchUntil(
    const std::string& job_id, const std::function<bool(const v1::JobProgress&)>& on_progress,
    absl::Time deadline, bool& stopped) {
  const auto request = ForJob<v1::WatchJobRequest>(job_id);
  bool have_final = false;
  stopped = false;
  v1::Job final_job;
  const absl::Status status =
      connection_->WatchJob(request, deadline, [&](const v1::WatchJobResponse& message) {
        if (message.done()) {
          have_final = true;
          final_job = message.job();
          if (on_progress) on_progress(message.job().progress());
          return false;
        }
        if (on_progress && !on_progress(message.progress())) {
          stopped = true;
          return false;
        }
        return true;
      });
  if (have_final) return final_job;
  RETURN_IF_ERROR(status);
  if (stopped) {
    return absl::CancelledError(
        absl::StrCat("stopped watching job ", job_id, " (it keeps running on the server)"));
  }
  return absl::UnavailableError(absl::StrCat("the watch stream of job ", job_id,
                                             " ended before the job was done; watch again"));
}

namespace {

// Transport trouble that Wait retries, by code only: a server restart (UNAVAILABLE), a
// stream the server dropped while draining (UNAVAILABLE / CANCELLED / ABORTED), a broken
// call. (A caller that stopped watching is told apart by WatchUntil, not by a message.)
bool IsTransient(absl::StatusCode code) {
  switch (code) {
    case absl::StatusCode::kUnavailable:
    case absl::StatusCode::kAborted:
    case absl::StatusCode::kInternal:
    case absl::StatusCode::kUnknown:
    case absl::StatusCode::kCancelled:
      return true;
    default:
      return false;
  }
}

}  // namespace

absl::StatusOr<v1::Job> Client::Wait(const std::string& job_id,
                                     const std::function<bool(const v1::JobProgress&)>& on_progress,
                                     const WaitOptions& options) {
  const absl::Time deadline = absl::Now() + options.timeout;
  absl::Status last = absl::OkStatus();  // the last transient error
  while (true) {
    bool stopped = false;
    absl::StatusOr<v1::Job> job = WatchUntil(job_id, on_progress, deadline, stopped);
    if (job.ok() || stopped) return job;
    // The stream outlived the whole wait: give up below.
    if (job.status().code() == absl::StatusCode::kDeadlineExceeded && absl::Now() >= deadline) {
      break;
    }
    if (!IsTransient(job.status().code())) return job.status();
    last = job.status();
    if (absl::Now() + options.retry_interval > deadline) break;
    absl::SleepFor(options.retry_interval);
  }
  return absl::DeadlineExceededError(
      absl::StrCat("job ", job_id, " not done within ", absl::FormatDuration(options.timeout),
                   last.ok() ? "" : absl::StrCat(" (last error: ", last.ToString(), ")"),
                   "; it may still be running: `calibctl jobs get ", job_id, "`"));
}

absl::StatusOr<v1::CalibrationResult> Client::GetResult(const std::string& job_id) {
  return connection_->GetJobResult(ForJob<v1::GetJobResultRequest>(job_id));
}

absl::StatusOr<v1::JobReport> Client::GetReport(const std::string& job_id) {
  return connection_->GetJobReport(ForJob<v1::GetJobReportRequest>(job_id));
}

absl::StatusOr<v1::CompensateResponse> Client::Compensate(const v1::CompensateRequest& request) {
  return connection_->Compensate(request);
}

absl::StatusOr<v1::VerifyResponse> Client::Verify(const v1::VerifyRequest& request) {
  return connection_->Verify(request);
}

}  // namespace calib::client
