// The calib.v1 service implementations (synchronous gRPC API).
#ifndef CALIB_SERVER_SERVICES_H_
#define CALIB_SERVER_SERVICES_H_

#include <atomic>

#include "calib/storage/store.h"
#include "calib/v1/capture.grpc.pb.h"
#include "calib/v1/job.grpc.pb.h"
#include "calib/v1/robot.grpc.pb.h"
#include "calib/v1/session.grpc.pb.h"
#include "server/config.h"
#include "server/job_runner.h"
#include "server/robot_registry.h"

namespace calib::server {

// What every service needs.
struct ServiceContext {
  storage::Store* store = nullptr;
  RobotRegistry* robots = nullptr;
  JobRunner* runner = nullptr;
  ServerConfig config;
};

class RobotServiceImpl final : public calib::v1::RobotService::Service {
 public:
  explicit RobotServiceImpl(ServiceContext* ctx) : ctx_(ctx) {}
  grpc::Status ListRobotModels(grpc::ServerContext*, const calib::v1::ListRobotModelsRequest*,
                               calib::v1::ListRobotModelsResponse*) override;
  grpc::Status GetRobotModel(grpc::ServerContext*, const calib::v1::GetRobotModelRequest*,
                             calib::v1::RobotModel*) override;
  grpc::Status CreateRobotModel(grpc::ServerContext*, const calib::v1::CreateRobotModelRequest*,
                                calib::v1::RobotModel*) override;

 private:
  ServiceContext* ctx_;
};

class SessionServiceImpl final : public calib::v1::SessionService::Service {
 public:
  explicit SessionServiceImpl(ServiceContext* ctx) : ctx_(ctx) {}
  grpc::Status CreateSession(grpc::ServerContext*, const calib::v1::CreateSessionRequest*,
                             calib::v1::Session*) override;
  grpc::Status GetSession(grpc::ServerContext*, const calib::v1::GetSessionRequest*,
                          calib::v1::Session*) override;
  grpc::Status ListSessions(grpc::ServerContext*, const calib::v1::ListSessionsRequest*,
                            calib::v1::ListSessionsResponse*) override;
  grpc::Status DeleteSession(grpc::ServerContext*, const calib::v1::DeleteSessionRequest*,
                             calib::v1::DeleteSessionResponse*) override;

 private:
  ServiceContext* ctx_;
};

class CaptureServiceImpl final : public calib::v1::CaptureService::Service {
 public:
  explicit CaptureServiceImpl(ServiceContext* ctx) : ctx_(ctx) {}
  grpc::Status UploadCapture(grpc::ServerContext*,
                             grpc::ServerReader<calib::v1::UploadCaptureRequest>*,
                             calib::v1::UploadCaptureResponse*) override;
  grpc::Status AddMeasuredCapture(grpc::ServerContext*, const calib::v1::AddMeasuredCaptureRequest*,
                                  calib::v1::Capture*) override;
  grpc::Status GetCapture(grpc::ServerContext*, const calib::v1::GetCaptureRequest*,
                          calib::v1::Capture*) override;
  grpc::Status ListCaptures(grpc::ServerContext*, const calib::v1::ListCapturesRequest*,
                            calib::v1::ListCapturesResponse*) override;
  grpc::Status DeleteCapture(grpc::ServerContext*, const calib::v1::DeleteCaptureRequest*,
                             calib::v1::DeleteCaptureResponse*) override;
  grpc::Status ReprocessCapture(grpc::ServerContext*, const calib::v1::ReprocessCaptureRequest*,
                                calib::v1::Capture*) override;

 private:
  ServiceContext* ctx_;
};

class CalibrationServiceImpl final : public calib::v1::CalibrationService::Service {
 public:
  explicit CalibrationServiceImpl(ServiceContext* ctx) : ctx_(ctx) {}
  grpc::Status SubmitCalibration(grpc::ServerContext*, const calib::v1::SubmitCalibrationRequest*,
                                 calib::v1::Job*) override;
  grpc::Status GetJob(grpc::ServerContext*, const calib::v1::GetJobRequest*,
                      calib::v1::Job*) override;
  grpc::Status ListJobs(grpc::ServerContext*, const calib::v1::ListJobsRequest*,
                        calib::v1::ListJobsResponse*) override;
  grpc::Status CancelJob(grpc::ServerContext*, const calib::v1::CancelJobRequest*,
                         calib::v1::Job*) override;
  grpc::Status WatchJob(grpc::ServerContext*, const calib::v1::WatchJobRequest*,
                        grpc::ServerWriter<calib::v1::WatchJobResponse>*) override;
  grpc::Status GetJobResult(grpc::ServerContext*, const calib::v1::GetJobResultRequest*,
                            calib::v1::CalibrationResult*) override;

 private:
  ServiceContext* ctx_;
};

// Minimum accepted captures for SubmitCalibration (the library needs 4 training poses).
inline constexpr int kMinCapturesForCalibration = 4;

}  // namespace calib::server

#endif  // CALIB_SERVER_SERVICES_H_
