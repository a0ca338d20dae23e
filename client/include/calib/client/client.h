// calib::client: the thin C++ client of calibd, the calibration service.
//
// This is what a cell controller embeds to calibrate a robot over the network: connect,
// create a session, upload one scan (or one measured apex) per pose, submit a
// calibration job, wait for it and fetch the result.
//
//   absl::StatusOr<calib::client::Client> client =
//       calib::client::Client::Connect("127.0.0.1:50051");
//   if (!client.ok()) return client.status();
//   absl::StatusOr<calib::v1::Session> session = client->CreateSession("rb5-850");
//   for (const Pose& pose : poses) {
//     absl::StatusOr<calib::v1::Capture> capture = client->UploadCapture(
//         session->session_id(), pose.id, pose.joints_deg, pose.xyz_mm);
//     ...  // capture->state() says whether the scan was accepted
//   }
//   absl::StatusOr<calib::v1::Job> job = client->SubmitCalibration(session->session_id());
//   absl::StatusOr<calib::v1::Job> done = client->Wait(job->job_id());
//   // done->result() is the whole calibration result.
//
// Design (in the style of google-cloud-cpp):
//
//   * Client is a cheap value type: it holds a shared_ptr<Connection> and can be copied
//     and used from several threads at once.
//   * Connection is an interface with one virtual function per RPC. MakeConnection()
//     returns the gRPC implementation; tests can implement Connection to mock the server.
//   * The API's value types are the protobuf messages of package calib.v1 (their
//     headers, calib/v1/*.pb.h, come with this library). No gRPC type appears here.
//   * Every function returns absl::Status or absl::StatusOr<T>; nothing throws. A gRPC
//     error becomes an absl::Status with the same code and the server's message (e.g.
//     NOT_FOUND "session s-000001-ab12cd not found"). An unreachable server is
//     UNAVAILABLE, a call over its deadline DEADLINE_EXCEEDED.
//
// Units: millimetres and degrees, as in the field names.
#ifndef CALIB_CLIENT_CLIENT_H_
#define CALIB_CLIENT_CLIENT_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "absl/types/span.h"
#include "calib/v1/capture.pb.h"
#include "calib/v1/compensation.pb.h"
#include "calib/v1/job.pb.h"
#include "calib/v1/planning.pb.h"
#include "calib/v1/robot.pb.h"
#include "calib/v1/session.pb.h"

namespace calib::client {

// Options of a connection.
struct ConnectionOptions {
  // Deadline of each unary call.
  absl::Duration call_timeout = absl::Seconds(30);
  // Deadline of one whole scan upload (header, chunks and the server's estimate).
  absl::Duration upload_timeout = absl::Minutes(5);
  // How long Connect() waits for the channel to become ready before it reports
  // UNAVAILABLE. Zero: do not wait (the first call connects).
  absl::Duration connect_timeout = absl::Seconds(10);
  // Bytes of packed points per upload chunk. The server rejects chunks above its limit
  // (1 MiB by default) with RESOURCE_EXHAUSTED; must be in (0, 4 MiB). A point may
  // straddle two chunks.
  std::size_t chunk_bytes = 256 * 1024;

  // --- Security (docs/client.md "TLS and tokens") ----------------------------------
  // TLS: the channel uses TLS when `use_tls` is set or a CA is given, and checks the
  // server's certificate against the CA(s) of tls_ca_pem (PEM text), else of the file
  // tls_ca_file, else the system's roots. Without any of them: plaintext (as before).
  bool use_tls = false;
  std::string tls_ca_file;
  std::string tls_ca_pem;
  // Mutual TLS: the client's certificate (chain) and unencrypted private key, PEM files.
  // Both or neither; they imply TLS.
  std::string tls_client_cert_file;
  std::string tls_client_key_file;
  // The name checked against the server's certificate when it differs from the host of
  // the address (e.g. connecting by IP to a certificate issued for "calibd.factory").
  std::string tls_server_name;
  // Token authentication: sent as the metadata "authorization: Bearer TOKEN" on every
  // call (over plaintext too: use TLS on a network). Empty: no token.
  std::string token;
  // Keepalive: a ping after this long without traffic (also between calls), and the
  // connection is dropped when the ping is not answered within keepalive_timeout, so a
  // call on a half-open connection fails with UNAVAILABLE instead of hanging. calibd
  // accepts pings down to every 10 s.
  absl::Duration keepalive_time = absl::Seconds(30);
  absl::Duration keepalive_timeout = absl::Seconds(10);

  // Whether the channel uses TLS (use_tls, a CA or a client certificate).
  bool tls() const;

  // InvalidArgument naming the offending field.
  absl::Status Validate() const;
};

// Serving state of the server's grpc.health.v1 health service.
enum class HealthState { kUnknown, kServing, kNotServing, kServiceUnknown };
const char* HealthStateName(HealthState state);

// One function per RPC of the calib.v1 services. Implementations must be thread-safe.
// Streaming RPCs are presented as callbacks so that a mock needs no gRPC types.
class Connection {
 public:
  virtual ~Connection() = default;

  virtual absl::StatusOr<v1::ListRobotModelsResponse> ListRobotModels(
      const v1::ListRobotModelsRequest& request) = 0;
  virtual absl::StatusOr<v1::RobotModel> GetRobotModel(const v1::GetRobotModelRequest& request) = 0;
  virtual absl::StatusOr<v1::RobotModel> CreateRobotModel(
      const v1::CreateRobotModelRequest& request) = 0;

  virtual absl::StatusOr<v1::Session> CreateSession(const v1::CreateSessionRequest& request) = 0;
  virtual absl::StatusOr<v1::Session> GetSession(const v1::GetSessionRequest& request) = 0;
  virtual absl::StatusOr<v1::ListSessionsResponse> ListSessions(
      const v1::ListSessionsRequest& request) = 0;
  virtual absl::Status DeleteSession(const v1::DeleteSessionRequest& request) = 0;

  // The client-streaming upload: `next` is called repeatedly to fill the next message
  // (the header first, then chunks) and returns false when there is nothing more to send.
  virtual absl::StatusOr<v1::UploadCaptureResponse> UploadCapture(
      const std::function<bool(v1::UploadCaptureRequest& message)>& next) = 0;
  virtual absl::StatusOr<v1::Capture> AddMeasuredCapture(
      const v1::AddMeasuredCaptureRequest& request) = 0;
  virtual absl::StatusOr<v1::Capture> GetCapture(const v1::GetCaptureRequest& request) = 0;
  virtual absl::StatusOr<v1::ListCapturesResponse> ListCaptures(
      const v1::ListCapturesRequest& request) = 0;
  virtual absl::Status DeleteCapture(const v1::DeleteCaptureRequest& request) = 0;

  virtual absl::StatusOr<v1::Job> SubmitCalibration(
      const v1::SubmitCalibrationRequest& request) = 0;
  virtual absl::StatusOr<v1::Job> GetJob(const v1::GetJobRequest& request) = 0;
  virtual absl::StatusOr<v1::ListJobsResponse> ListJobs(const v1::ListJobsRequest& request) = 0;
  virtual absl::StatusOr<v1::Job> CancelJob(const v1::CancelJobRequest& request) = 0;
  // Calls `on_message` for each streamed message until the stream ends (OK status after
  // the done message) or `on_message` returns false (the call is cancelled; OK status).
  // The call ends with DEADLINE_EXCEEDED at `deadline` (absl::InfiniteFuture(): never),
  // also when no message comes at all.
  virtual absl::Status WatchJob(
      const v1::WatchJobRequest& request, absl::Time deadline,
      const std::function<bool(const v1::WatchJobResponse& message)>& on_message) = 0;
  virtual absl::StatusOr<v1::CalibrationResult> GetJobResult(
      const v1::GetJobResultRequest& request) = 0;
  virtual absl::StatusOr<v1::JobReport> GetJobReport(const v1::GetJobReportRequest& request) = 0;
  virtual absl::StatusOr<v1::CompensateResponse> Compensate(
      const v1::CompensateRequest& request) = 0;

  // grpc.health.v1.Health/Check of `service` ("" = the whole server).
  virtual absl::StatusOr<HealthState> CheckHealth(const std::string& service) = 0;

  // PlanningService. Not pure: a Connection that does not plan (a test's) answers
  // UNIMPLEMENTED.
  virtual absl::StatusOr<v1::PlanPosesResponse> PlanPoses(const v1::PlanPosesRequest& request) {
    (void)request;
    return absl::UnimplementedError("this connection does not implement PlanPoses");
  }
  // CalibrationService/Verify. Not pure, for the same reason (UNIMPLEMENTED).
  virtual absl::StatusOr<v1::VerifyResponse> Verify(const v1::VerifyRequest& request) {
    (void)request;
    return absl::UnimplementedError("this connection does not implement Verify");
  }
};

// The gRPC connection to calibd at `address` ("host:port"), plaintext or TLS as `options`
// say. Does not contact the server: use Client::Connect to wait for it. InvalidArgument
// for an empty address or bad options; NotFound when a TLS file cannot be read.
absl::StatusOr<std::shared_ptr<Connection>> MakeConnection(const std::string& address,
                                                           const ConnectionOptions& options = {});

// Options of Client::Wait.
struct WaitOptions {
  // Give up after this long (DEADLINE_EXCEEDED); the job keeps running on the server.
  absl::Duration timeout = absl::Hours(1);
  // When the watch stream breaks (server restart, network), reconnect and keep watching
  // until `timeout`, polling every `retry_interval`.
  absl::Duration retry_interval = absl::Milliseconds(500);
};

// The value-type client. All calls are synchronous; see the file comment.
class Client {
 public:
  // A client over any Connection (MakeConnection's, or a test's mock). Only
  // options.chunk_bytes matters here; the rest belong to the connection.
  explicit Client(std::shared_ptr<Connection> connection, ConnectionOptions options = {});

  // MakeConnection + wait up to options.connect_timeout for the server to answer.
  // UNAVAILABLE ("cannot reach calibd at 127.0.0.1:50051 within 10 s: is it running? ...",
  // with gRPC's last connection error, e.g. a TLS handshake failure, and what to check)
  // when it does not.
  static absl::StatusOr<Client> Connect(const std::string& address,
                                        const ConnectionOptions& options = {});

  // --- Health ---------------------------------------------------------------------
  // The health state of the calibration service (and of the server as a whole).
  absl::StatusOr<HealthState> CheckHealth(const std::string& service = "");

  // --- Robot models ---------------------------------------------------------------
  absl::StatusOr<std::vector<v1::RobotModel>> ListRobotModels();
  absl::StatusOr<v1::RobotModel> GetRobotModel(const std::string& name);
  // Registers a model from model file text; `name` empty = the name in the file.
  absl::StatusOr<v1::RobotModel> CreateRobotModel(const std::string& model_text,
                                                  const std::string& name = "");
  // Registers the serial chain base_link -> tip_link of a URDF document, converted to the
  // D-H + beta model by the server; `name` empty = the URDF's robot name.
  absl::StatusOr<v1::RobotModel> CreateRobotModelFromUrdf(const std::string& urdf_text,
                                                          const std::string& base_link,
                                                          const std::string& tip_link,
                                                          const std::string& name = "");

  // --- Pose planning --------------------------------------------------------------
  // The poses to drive for a calibration session (docs/planning.md).
  absl::StatusOr<v1::PlanPosesResponse> PlanPoses(const v1::PlanPosesRequest& request);

  // --- Sessions -------------------------------------------------------------------
  // A session for `robot_model` (e.g. "rb5-850"); leg_length_mm 0 = the server default.
  absl::StatusOr<v1::Session> CreateSession(const std::string& robot_model,
                                            const std::string& display_name = "",
                                            double jig_leg_length_mm = 0.0);
  absl::StatusOr<v1::Session> GetSession(const std::string& session_id);
  // Every session (follows the pages), newest first.
  absl::StatusOr<std::vector<v1::Session>> ListSessions();
  absl::Status DeleteSession(const std::string& session_id);

  // --- Captures -------------------------------------------------------------------
  // Uploads one scan: `xyz_mm` holds 3 floats a point (x, y, z in mm, scanner frame),
  // sent in chunks of options.chunk_bytes. The returned capture is ACCEPTED with its
  // feature result, or REJECTED with the estimator's reason (the call still succeeds).
  // InvalidArgument when xyz_mm.size() is not a multiple of 3 (nothing is sent).
  absl::StatusOr<v1::Capture> UploadCapture(const std::string& session_id, int pose_id,
                                            absl::Span<const double> joints_deg,
                                            absl::Span<const float> xyz_mm);
  // Same, from a scan file (PLY, PCD or XYZ; see calib::cloud::ReadScan). The file is
  // read and checked locally first: NotFound / InvalidArgument name the file.
  absl::StatusOr<v1::Capture> UploadCaptureFile(const std::string& session_id, int pose_id,
                                                absl::Span<const double> joints_deg,
                                                const std::string& scan_path);
  // Adds a capture whose apex was measured elsewhere, with the pose's other markers when
  // several were measured (v1::MarkerPoint: marker >= 1 and its position).
  absl::StatusOr<v1::Capture> AddMeasuredCapture(const std::string& session_id, int pose_id,
                                                 absl::Span<const double> joints_deg, double x_mm,
                                                 double y_mm, double z_mm,
                                                 absl::Span<const v1::MarkerPoint> markers = {});
  absl::StatusOr<v1::Capture> GetCapture(const std::string& session_id, int pose_id);
  // Every capture of the session (follows the pages), by pose id.
  absl::StatusOr<std::vector<v1::Capture>> ListCaptures(const std::string& session_id);
  absl::Status DeleteCapture(const std::string& session_id, int pose_id);

  // --- Calibration jobs -----------------------------------------------------------
  // Submits a job with default options (or `request` as given). Returns the QUEUED job
  // at once; errors while it runs are in the job (Wait / GetJob), not here.
  absl::StatusOr<v1::Job> SubmitCalibration(const std::string& session_id);
  absl::StatusOr<v1::Job> SubmitCalibration(const v1::SubmitCalibrationRequest& request);
  absl::StatusOr<v1::Job> GetJob(const std::string& job_id);
  // Every job (of one session when session_id is not empty), newest first.
  absl::StatusOr<std::vector<v1::Job>> ListJobs(const std::string& session_id = "");
  absl::StatusOr<v1::Job> CancelJob(const std::string& job_id);
  // Streams the job's progress to `on_progress` until it is done; returns the final job
  // (with its result or error). `on_progress` returning false stops watching early
  // (CANCELLED; the job keeps running). One stream, no deadline: a broken stream is an
  // error (see Wait for the resilient, bounded version).
  absl::StatusOr<v1::Job> Watch(const std::string& job_id,
                                const std::function<bool(const v1::JobProgress&)>& on_progress);
  // Like Watch, but survives server restarts: a broken stream is re-opened (every
  // options.retry_interval) until the job is done or options.timeout passes; the timeout
  // also ends a stream that stays silent (e.g. a job that never finishes). The final job's
  // state may be FAILED or CANCELLED: check job.state() / job.error(). DEADLINE_EXCEEDED
  // ("job J not done within T ...", with the last transport error) after the timeout;
  // application errors (NOT_FOUND, ...) at once, without retrying.
  absl::StatusOr<v1::Job> Wait(const std::string& job_id,
                               const std::function<bool(const v1::JobProgress&)>& on_progress = {},
                               const WaitOptions& options = {});
  // The result of a SUCCEEDED job (FAILED_PRECONDITION otherwise, with the job's error).
  absl::StatusOr<v1::CalibrationResult> GetResult(const std::string& job_id);
  // The job's HTML report (content, content_type, a suggested file_name) of a done job:
  // a SUCCEEDED job's with its charts, a FAILED or CANCELLED one's saying what happened.
  // FAILED_PRECONDITION while it is queued or running (Wait first), NOT_FOUND unknown.
  absl::StatusOr<v1::JobReport> GetReport(const std::string& job_id);
  // --- Compensation (docs/compensation.md) ----------------------------------------
  // Corrected joints for the request's targets, from a SUCCEEDED job's models or an inline
  // calibrated model. A target that cannot be met is flagged in its result, not an error.
  absl::StatusOr<v1::CompensateResponse> Compensate(const v1::CompensateRequest& request);
  // --- Verification (docs/verification.md) ----------------------------------------
  // A model against a session's accepted captures: distance errors, RP / AP of repeated
  // poses, pass/fail per threshold (a failed threshold is passed = false, not an error).
  absl::StatusOr<v1::VerifyResponse> Verify(const v1::VerifyRequest& request);

  Connection& connection() const { return *connection_; }

 private:
  // Watch with the stream ending at `deadline` (DEADLINE_EXCEEDED). `stopped` tells
  // whether on_progress ended the watch (CANCELLED, not to be retried).
  absl::StatusOr<v1::Job> WatchUntil(const std::string& job_id,
                                     const std::function<bool(const v1::JobProgress&)>& on_progress,
                                     absl::Time deadline, bool& stopped);

  std::shared_ptr<Connection> connection_;
  ConnectionOptions options_;
};

// Names of enum values without their prefix, lower case: "accepted", "succeeded", ...
std::string CaptureStateName(v1::CaptureState state);
std::string JobStateName(v1::JobState state);

}  // namespace calib::client

#endif  // CALIB_CLIENT_CLIENT_H_
