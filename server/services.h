// The calib.v1 services, one implementation file each: robot_service.cc,
// session_service.cc, capture_service.cc (over the ingest core, server/ingest/),
// calibration_service.cc (over the JobRunner). Each method is one Serve (handler.h: the
// request's limits, the caller, the allocation guard), then checks its request, calls the
// store / registry / core, and turns the absl::Status into the grpc::Status it returns
// (calib::base::ToGrpcStatus: same code, same message). CalibServer owns the context and
// registers the services.
#ifndef CALIB_SERVER_SERVICES_H_
#define CALIB_SERVER_SERVICES_H_

#include <grpcpp/impl/service_type.h>

#include <memory>

#include "server/service_context.h"

namespace calib::server {

// Minimum accepted captures for SubmitCalibration (the library needs 4 training poses).
inline constexpr int kMinCapturesForCalibration = 4;

// `ctx` must outlive the services.
std::unique_ptr<grpc::Service> NewRobotService(ServiceContext* ctx);
std::unique_ptr<grpc::Service> NewSessionService(ServiceContext* ctx);
std::unique_ptr<grpc::Service> NewCaptureService(ServiceContext* ctx);
std::unique_ptr<grpc::Service> NewCalibrationService(ServiceContext* ctx);
// planning_service.cc: PlanPoses (read-only, calib::planning).
std::unique_ptr<grpc::Service> NewPlanningService(ServiceContext* ctx);
std::unique_ptr<grpc::Service> NewCompensationService(ServiceContext* ctx);

}  // namespace calib::server

#endif  // CALIB_SERVER_SERVICES_H_
