// The gRPC implementation of calib::client::Connection.
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "calib/client/client.h"
#include "calib/v1/capture.grpc.pb.h"
#include "calib/v1/job.grpc.pb.h"
#include "calib/v1/robot.grpc.pb.h"
#include "calib/v1/session.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace calib::client {
namespace {

absl::Status ToAbsl(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  // grpc::StatusCode and absl::StatusCode share the google.rpc.Code numbering.
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

std::chrono::system_clock::time_point DeadlineIn(absl::Duration d) {
  return std::chrono::system_clock::now() + absl::ToChronoNanoseconds(d);
}

class GrpcConnection final : public Connection {
 public:
  GrpcConnection(std::shared_ptr<grpc::Channel> channel, ConnectionOptions options)
      : channel_(std::move(channel)),
        options_(std::move(options)),
        robots_(v1::RobotService::NewStub(channel_)),
        sessions_(v1::SessionService::NewStub(channel_)),
        captures_(v1::CaptureService::NewStub(channel_)),
        jobs_(v1::CalibrationService::NewStub(channel_)),
        health_(grpc::health::v1::Health::NewStub(channel_)) {}

  std::shared_ptr<grpc::Channel> channel() const { return channel_; }

  absl::StatusOr<v1::ListRobotModelsResponse> ListRobotModels(
      const v1::ListRobotModelsRequest& request) override {
    return Unary(request, &v1::RobotService::Stub::ListRobotModels, *robots_,
                 v1::ListRobotModelsResponse{});
  }
  absl::StatusOr<v1::RobotModel> GetRobotModel(const v1::GetRobotModelRequest& request) override {
    return Unary(request, &v1::RobotService::Stub::GetRobotModel, *robots_, v1::RobotModel{});
  }
  absl::StatusOr<v1::RobotModel> CreateRobotModel(
      const v1::CreateRobotModelRequest& request) override {
    return Unary(request, &v1::RobotService::Stub::CreateRobotModel, *robots_, v1::RobotModel{});
  }

  absl::StatusOr<v1::Session> CreateSession(const v1::CreateSessionRequest& request) override {
    return Unary(request, &v1::SessionService::Stub::CreateSession, *sessions_, v1::Session{});
  }
  absl::StatusOr<v1::Session> GetSession(const v1::GetSessionRequest& request) override {
    return Unary(request, &v1::SessionService::Stub::GetSession, *sessions_, v1::Session{});
  }
  absl::StatusOr<v1::ListSessionsResponse> ListSessions(
      const v1::ListSessionsRequest& request) override {
    return Unary(request, &v1::SessionService::Stub::ListSessions, *sessions_,
                 v1::ListSessionsResponse{});
  }
  absl::Status DeleteSession(const v1::DeleteSessionRequest& request) override {
    return Unary(request, &v1::SessionService::Stub::DeleteSession, *sessions_,
                 v1::DeleteSessionResponse{})
        .status();
  }

  absl::StatusOr<v1::UploadCaptureResponse> UploadCapture(
      const std::function<bool(v1::UploadCaptureRequest& message)>& next) override {
    grpc::ClientContext context;
    context.set_deadline(DeadlineIn(options_.upload_timeout));
    v1::UploadCaptureResponse response;
    std::unique_ptr<grpc::ClientWriter<v1::UploadCaptureRequest>> writer =
        captures_->UploadCapture(&context, &response);
    v1::UploadCaptureRequest message;
    while (true) {
      message.Clear();
      if (!next(message)) break;
      // A failed write means the server already ended the call (e.g. it rejected the
      // header); Finish() below reports why.
      if (!writer->Write(message)) break;
    }
    writer->WritesDone();
    absl::Status status = ToAbsl(writer->Finish());
    if (!status.ok()) return status;
    return response;
  }
  absl::StatusOr<v1::Capture> AddMeasuredCapture(
      const v1::AddMeasuredCaptureRequest& request) override {
    return Unary(request, &v1::CaptureService::Stub::AddMeasuredCapture, *captures_, v1::Capture{});
  }
  absl::StatusOr<v1::Capture> GetCapture(const v1::GetCaptureRequest& request) override {
    return Unary(request, &v1::CaptureService::Stub::GetCapture, *captures_, v1::Capture{});
  }
  absl::StatusOr<v1::ListCapturesResponse> ListCaptures(
      const v1::ListCapturesRequest& request) override {
    return Unary(request, &v1::CaptureService::Stub::ListCaptures, *captures_,
                 v1::ListCapturesResponse{});
  }
  absl::Status DeleteCapture(const v1::DeleteCaptureRequest& request) override {
    return Unary(request, &v1::CaptureService::Stub::DeleteCapture, *captures_,
                 v1::DeleteCaptureResponse{})
        .status();
  }

  absl::StatusOr<v1::Job> SubmitCalibration(const v1::SubmitCalibrationRequest& request) override {
    return Unary(request, &v1::CalibrationService::Stub::SubmitCalibration, *jobs_, v1::Job{});
  }
  absl::StatusOr<v1::Job> GetJob(const v1::GetJobRequest& request) override {
    return Unary(request, &v1::CalibrationService::Stub::GetJob, *jobs_, v1::Job{});
  }
  absl::StatusOr<v1::ListJobsResponse> ListJobs(const v1::ListJobsRequest& request) override {
    return Unary(request, &v1::CalibrationService::Stub::ListJobs, *jobs_, v1::ListJobsResponse{});
  }
  absl::StatusOr<v1::Job> CancelJob(const v1::CancelJobRequest& request) override {
    return Unary(request, &v1::CalibrationService::Stub::CancelJob, *jobs_, v1::Job{});
  }
  absl::Status WatchJob(
      const v1::WatchJobRequest& request,
      const std::function<bool(const v1::WatchJobResponse& message)>& on_message) override {
    grpc::ClientContext context;  // no deadline: a job may run for long; Wait() bounds it
    std::unique_ptr<grpc::ClientReader<v1::WatchJobResponse>> reader =
        jobs_->WatchJob(&context, request);
    v1::WatchJobResponse message;
    bool stopped = false;
    while (reader->Read(&message)) {
      if (!on_message(message)) {
        stopped = true;
        context.TryCancel();
        break;
      }
    }
    const grpc::Status status = reader->Finish();
    if (stopped) return absl::OkStatus();
    return ToAbsl(status);
  }
  absl::StatusOr<v1::CalibrationResult> GetJobResult(
      const v1::GetJobResultRequest& request) override {
    return Unary(request, &v1::CalibrationService::Stub::GetJobResult, *jobs_,
                 v1::CalibrationResult{});
  }

  absl::StatusOr<HealthState> CheckHealth(const std::string& service) override {
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(service);
    grpc::health::v1::HealthCheckResponse response;
    grpc::ClientContext context;
    context.set_deadline(DeadlineIn(options_.call_timeout));
    const grpc::Status status = health_->Check(&context, request, &response);
    if (status.error_code() == grpc::StatusCode::NOT_FOUND) return HealthState::kServiceUnknown;
    if (!status.ok()) return ToAbsl(status);
    switch (response.status()) {
      case grpc::health::v1::HealthCheckResponse::SERVING:
        return HealthState::kServing;
      case grpc::health::v1::HealthCheckResponse::NOT_SERVING:
        return HealthState::kNotServing;
      case grpc::health::v1::HealthCheckResponse::SERVICE_UNKNOWN:
        return HealthState::kServiceUnknown;
      default:
        return HealthState::kUnknown;
    }
  }

 private:
  template <typename Request, typename Response, typename Stub>
  absl::StatusOr<Response> Unary(const Request& request,
                                 grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&,
                                                              Response*),
                                 Stub& stub, Response response) {
    grpc::ClientContext context;
    context.set_deadline(DeadlineIn(options_.call_timeout));
    absl::Status status = ToAbsl((stub.*method)(&context, request, &response));
    if (!status.ok()) return status;
    return response;
  }

  std::shared_ptr<grpc::Channel> channel_;
  ConnectionOptions options_;
  std::unique_ptr<v1::RobotService::Stub> robots_;
  std::unique_ptr<v1::SessionService::Stub> sessions_;
  std::unique_ptr<v1::CaptureService::Stub> captures_;
  std::unique_ptr<v1::CalibrationService::Stub> jobs_;
  std::unique_ptr<grpc::health::v1::Health::Stub> health_;
};

}  // namespace

absl::StatusOr<std::shared_ptr<Connection>> MakeConnection(const std::string& address,
                                                           const ConnectionOptions& options) {
  if (address.empty()) {
    return absl::InvalidArgumentError(
        "server address is empty: give HOST:PORT, e.g. 127.0.0.1:50051");
  }
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  grpc::ChannelArguments args;
  // Uploads send chunks well below this; results can be large.
  args.SetMaxReceiveMessageSize(64 * 1024 * 1024);
  args.SetMaxSendMessageSize(8 * 1024 * 1024);
  // Reconnect quickly after a server restart (the default backoff grows to 2 minutes).
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 1000);
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 100);
  std::shared_ptr<grpc::Channel> channel =
      grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
  if (!channel) return absl::InvalidArgumentError(absl::StrCat("bad address '", address, "'"));
  return std::shared_ptr<Connection>(std::make_shared<GrpcConnection>(channel, options));
}

// Used by Client::Connect to wait for the channel (only for GrpcConnection).
absl::Status WaitForConnected(Connection& connection, absl::Duration timeout,
                              const std::string& address) {
  auto* grpc_connection = dynamic_cast<GrpcConnection*>(&connection);
  if (grpc_connection == nullptr || timeout <= absl::ZeroDuration()) return absl::OkStatus();
  if (grpc_connection->channel()->WaitForConnected(DeadlineIn(timeout))) {
    return absl::OkStatus();
  }
  return absl::UnavailableError(
      absl::StrCat("cannot reach calibd at ", address, " within ", absl::FormatDuration(timeout),
                   ": is it running? Start it with `calibd --port N` or set --server / "
                   "CALIB_SERVER to its HOST:PORT"));
}

}  // namespace calib::client
