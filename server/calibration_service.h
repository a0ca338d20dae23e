// calib.v1.CalibrationService: calibration jobs with long-running-operation semantics
// (submit returns the QUEUED job at once; the JobRunner runs it; watch, cancel, result).
#ifndef CALIB_SERVER_CALIBRATION_SERVICE_H_
#define CALIB_SERVER_CALIBRATION_SERVICE_H_

#include "calib/v1/job.grpc.pb.h"
#include "server/service_context.h"

namespace calib::server {

// Minimum accepted captures for SubmitCalibration (the library needs 4 training poses).
inline constexpr int kMinCapturesForCalibration = 4;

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
  // Progress messages whenever the job's progress changes, then one with done = true and
  // the whole job. UNAVAILABLE when the server shuts down, CANCELLED when the watcher left.
  grpc::Status WatchJob(grpc::ServerContext*, const calib::v1::WatchJobRequest*,
                        grpc::ServerWriter<calib::v1::WatchJobResponse>*) override;
  grpc::Status GetJobResult(grpc::ServerContext*, const calib::v1::GetJobResultRequest*,
                            calib::v1::CalibrationResult*) override;

 private:
  ServiceContext* ctx_;
};

}  // namespace calib::server

#endif  // CALIB_SERVER_CALIBRATION_SERVICE_H_
